#!/usr/bin/env bash
# The demo: magcald on the simulated HMC5883L, served on a private D-Bus, read with busctl.
# Installs nothing. Builds build/magcald if needed, starts a private dbus-daemon, runs
#   magcald run --device sim --bus ADDRESS
# shows the live heading a few times with busctl, then stops everything.
# Usage: tools/demo.sh [READS]   (default 5, one a second)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
reads=${1:-5}
build=${MAGCALD_BUILD_DIR:-$top/build}
magcald=$build/magcald
if [ ! -x "$magcald" ]; then
    echo "== building $magcald"
    cmake -S "$top" -B "$build" -DMAGCALD_BUILD_TESTS=OFF -DMAGCALD_BUILD_BENCH=OFF >/dev/null
    cmake --build "$build" -j"$(nproc 2>/dev/null || echo 2)" --target magcald
fi

work=$(mktemp -d /tmp/magcald-demo-XXXXXX)
bus_pid= daemon_pid=
cleanup() {
    [ -n "$daemon_pid" ] && kill "$daemon_pid" 2>/dev/null && wait "$daemon_pid" 2>/dev/null || true
    [ -n "$bus_pid" ] && kill "$bus_pid" 2>/dev/null && wait "$bus_pid" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT INT TERM

# A private session-type bus; its address is the first line it prints.
dbus-daemon --session --nofork --print-address=3 3>"$work/address" 2>"$work/dbus.log" &
bus_pid=$!
for _ in $(seq 50); do [ -s "$work/address" ] && break; sleep 0.1; done
address=$(head -n1 "$work/address")
[ -n "$address" ] || { echo "demo: dbus-daemon gave no address" >&2; cat "$work/dbus.log" >&2; exit 1; }
echo "== private bus: $address"

# No config file and no calibration: the daemon's defaults, its calibration path in $work.
printf '[Service]\nCalibrationPath=%s/calibration.conf\n' "$work" >"$work/magcald.conf"
"$magcald" run --device sim --bus "$address" --config "$work/magcald.conf" 2>"$work/magcald.log" &
daemon_pid=$!

bctl() { busctl --address="$address" "$@"; }
object="org.magcald.Magnetometer1 /org/magcald/Magnetometer1 org.magcald.Magnetometer1"
for _ in $(seq 100); do
    [ "$(bctl get-property $object State 2>/dev/null)" = 's "running"' ] && break
    sleep 0.1
done

echo "== busctl --address=\$ADDRESS introspect org.magcald.Magnetometer1 /org/magcald/Magnetometer1"
bctl introspect org.magcald.Magnetometer1 /org/magcald/Magnetometer1 org.magcald.Magnetometer1
echo "== the simulated sensor turns at 6 degrees a second; Heading once a second:"
for _ in $(seq "$reads"); do
    echo "\$ busctl get-property $object Heading State"
    bctl get-property $object Heading State
    sleep 1
done
echo "\$ busctl call $object GetSample"
bctl call $object GetSample
echo "== the daemon's log"
cat "$work/magcald.log"
