#!/usr/bin/env bash
# How long a TCP client of the NMEA output that stops reading keeps its place, and whether the
# samples keep their rate meanwhile (issue #21). The real daemon on the simulated GY-87
# (SampleRate=75, [Nmea] Rate=10, the default sentences, Declination known), on a private bus:
# one client reads everything, STUCK clients (default 3) connect and never read, with a receive
# buffer of RCVBUF bytes (default 0: the kernel's default, what a hung program has; the drop
# can only come once that buffer is full, since until then the client's kernel takes and
# acknowledges every byte). Prints the time from connection to each drop, the reader's longest
# gap, and the samples over the run against the configured 75 Hz (the floor: the sensor's own
# rate), from the daemon's TimestampUSec and SampleRate.
# Usage: bench/nmea_stuck_client.sh [STUCK [RCVBUF [MAX_SECONDS]]]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
stuck=${1:-3}
rcvbuf=${2:-0}
max_seconds=${3:-150}
magcald=${MAGCALD_BUILD_DIR:-$top/build}/magcald
. "$top/tools/lib/private-bus.sh"
start_private_bus
printf '[Sensor]\nSampleRate=75\n[Compass]\nDeclination=2\n[Nmea]\nTcp=127.0.0.1:0\n[Service]\nCalibrationPath=%s/cal.conf\n' \
    "$work" >"$work/magcald.conf"
start_daemon "$magcald" "$work/magcald.conf" sim:gy87
wait_until_running
port=$(sed -n 's/.*serving TCP clients on 127.0.0.1:\([0-9]*\).*/\1/p' "$work/magcald.log")
python3 - "$port" "$stuck" "$rcvbuf" "$max_seconds" "$work/magcald.log" "$address" <<'EOF'
import re, select, socket, subprocess, sys, time
port, stuck, rcvbuf, max_seconds, log, address = (int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]),
                                                  float(sys.argv[4]), sys.argv[5], sys.argv[6])
def prop(name):
    out = subprocess.run(["busctl", f"--address={address}", "get-property", "org.magcald.Magnetometer1",
                          "/org/magcald/Magnetometer1", "org.magcald.Magnetometer1", name],
                         capture_output=True, text=True, check=True).stdout
    return float(out.split()[1])
def stuck_client():
    s = socket.socket()
    if rcvbuf > 0:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.connect(("127.0.0.1", port))
    return s
first_ts = prop("TimestampUSec")
start = time.monotonic()
reader = socket.create_connection(("127.0.0.1", port))
stuck_socks = [stuck_client() for _ in range(stuck)]
last, longest, dropped_at = time.monotonic(), 0.0, {}
while len(dropped_at) < stuck and time.monotonic() - start < max_seconds:
    if select.select([reader], [], [], 1.0)[0]:
        if not reader.recv(65536):
            sys.exit("the reading client was dropped")
        now = time.monotonic()
        longest, last = max(longest, now - last), now
    for line in open(log):
        m = re.search(r"TCP client (\S+) dropped: (.*)", line)
        if m and m.group(1) not in dropped_at:
            dropped_at[m.group(1)] = (time.monotonic() - start, m.group(2))
elapsed = time.monotonic() - start
span = (prop("TimestampUSec") - first_ts) / 1e6
print(f"stuck clients: {stuck} (SO_RCVBUF {rcvbuf or 'default'}), dropped: {len(dropped_at)} in {elapsed:.1f} s")
for peer, (t, why) in sorted(dropped_at.items(), key=lambda kv: kv[1][0]):
    print(f"  dropped after {t:.1f} s: {why}")
print(f"the reading client's longest gap: {longest * 1000:.0f} ms (sentences every 100 ms)")
print(f"samples: the newest {span:.1f} s after the run's first ({elapsed:.1f} s run); "
      f"SampleRate {prop('SampleRate'):.1f} Hz against the configured 75")
EOF
