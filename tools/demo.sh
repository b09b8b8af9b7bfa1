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

. "$top/tools/lib/private-bus.sh"
start_private_bus
echo "== private bus: $address"

# No config file and no calibration: the daemon's defaults, its calibration path in $work.
printf '[Service]\nCalibrationPath=%s/calibration.conf\n' "$work" >"$work/magcald.conf"
start_daemon "$magcald" "$work/magcald.conf"
wait_until_running
bctl() { busctl --address="$address" "$@"; }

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
