#!/usr/bin/env bash
# Measures the daemon (a benchmark, not a test): CPU time per sample and peak RSS of
# `magcald run --device sim` at 75 Hz, and GetSample round-trip latency (median, p99)
# through sd-bus (bench/getsample_latency.cpp) and through busctl, on a private bus.
# Usage: bench/daemon_bench.sh [SECONDS=20] [BUILD_DIR=build]   (env RATE=75: SampleRate in Hz)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-20}
rate=${RATE:-75}
build=${2:-${MAGCALD_BUILD_DIR:-$top/build}}
if [ ! -x "$build/magcald" ] || [ ! -x "$build/bench/magcald_getsample_latency" ]; then
    cmake -S "$top" -B "$build" -DMAGCALD_BUILD_BENCH=ON >/dev/null
    cmake --build "$build" -j"$(nproc 2>/dev/null || echo 2)" --target magcald magcald_getsample_latency
fi

work=$(mktemp -d /tmp/magcald-bench-XXXXXX)
bus_pid= daemon_pid=
cleanup() {
    [ -n "$daemon_pid" ] && kill "$daemon_pid" 2>/dev/null && wait "$daemon_pid" 2>/dev/null || true
    [ -n "$bus_pid" ] && kill "$bus_pid" 2>/dev/null && wait "$bus_pid" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT INT TERM

dbus-daemon --session --nofork --print-address=3 3>"$work/address" 2>"$work/dbus.log" &
bus_pid=$!
for _ in $(seq 50); do [ -s "$work/address" ] && break; sleep 0.1; done
address=$(head -n1 "$work/address")
printf '[Sensor]\nSampleRate=%s\n[Service]\nCalibrationPath=%s/calibration.conf\n' "$rate" "$work" >"$work/magcald.conf"
"$build/magcald" run --device sim --bus "$address" --config "$work/magcald.conf" 2>"$work/magcald.log" &
daemon_pid=$!
object="org.magcald.Magnetometer1 /org/magcald/Magnetometer1 org.magcald.Magnetometer1"
for _ in $(seq 100); do
    [ "$(busctl --address="$address" get-property $object State 2>/dev/null)" = 's "running"' ] && break
    sleep 0.1
done
sleep 1

clk=$(getconf CLK_TCK)
cpu_ticks() { awk '{ print $14 + $15 }' "/proc/$daemon_pid/stat"; }
stamp() { busctl --address="$address" get-property $object TimestampUSec | awk '{ print $2 }'; }
t0=$(cpu_ticks); s0=$(stamp); w0=$(date +%s.%N)
sleep "$seconds"
t1=$(cpu_ticks); s1=$(stamp); w1=$(date +%s.%N)
awk -v t0="$t0" -v t1="$t1" -v clk="$clk" -v w0="$w0" -v w1="$w1" -v rate="$rate" 'BEGIN {
    wall = w1 - w0; samples = wall * rate; cpu = (t1 - t0) / clk;
    printf "idle serving at %d Hz for %.1f s: CPU %.3f s (%.2f%% of a core), %.1f us per sample (%d samples)\n",
        rate, wall, cpu, 100 * cpu / wall, 1e6 * cpu / samples, samples }'
awk -v s0="$s0" -v s1="$s1" -v w0="$w0" -v w1="$w1" 'BEGIN {
    printf "sample clock: %.2f s of samples in %.2f s of wall time\n", (s1 - s0) / 1e6, w1 - w0 }'

"$build/bench/magcald_getsample_latency" "$address" 2000

# busctl: one process per call, so this is mostly busctl's own start-up.
n=200
for _ in $(seq $n); do
    s=$(date +%s%N)
    busctl --address="$address" call $object GetSample >/dev/null
    e=$(date +%s%N)
    echo $(( (e - s) / 1000 ))
done | sort -n | awk -v n=$n '{ v[NR] = $1 } END {
    printf "busctl call GetSample over %d calls: median %d us, p99 %d us\n", n, v[int(n * 0.5)], v[int(n * 0.99)] }'

echo "peak RSS of the daemon: $(awk '/VmHWM/ { print $2, $3 }' /proc/$daemon_pid/status)"
echo "daemon CPU including the calls above: $(awk -v clk="$clk" '{ printf "%.3f s", ($14 + $15) / clk }' /proc/$daemon_pid/stat)"
