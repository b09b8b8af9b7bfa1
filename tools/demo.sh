#!/usr/bin/env bash
# The demo: magcald on a simulated GY-87 board (an HMC5883L behind an MPU6050's I2C bypass),
# served on a private D-Bus, read with busctl. Installs nothing. Builds build/magcald if
# needed, starts a private dbus-daemon, runs
#   magcald run --device sim:gy87 --bus ADDRESS
# shows the live heading, pitch and roll a few times with busctl, tilts the simulated board
# (its control file) and shows them again, then stops everything.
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
: >"$work/control"
export MAGCALD_SIM_CONTROL="$work/control"
start_daemon "$magcald" "$work/magcald.conf" sim:gy87
wait_until_running
bctl() { busctl --address="$address" "$@"; }

echo "== busctl --address=\$ADDRESS introspect org.magcald.Magnetometer1 /org/magcald/Magnetometer1"
bctl introspect org.magcald.Magnetometer1 /org/magcald/Magnetometer1 org.magcald.Magnetometer1
show() {
    echo "\$ busctl get-property $object Heading Pitch Roll TiltState FilterState State"
    bctl get-property $object Heading Pitch Roll TiltState FilterState State
}
echo "== the simulated board lies flat and turns at 6 degrees a second; once a second:"
for _ in $(seq "$reads"); do
    show
    sleep 1
done
echo "== tilted: 20 degrees right side down, nose 15 degrees down, facing 120 (the control file:"
echo "   orient 20 -15 120); the heading is tilt-compensated by the MPU6050 (uncalibrated here:"
echo "   magcald calibrate --device sim:gy87 calibrates both chips on the same faces)"
echo "orient 20 -15 120" >>"$work/control"
sleep 1.5
show
echo "== held still: after 2 s at rest the gyroscope's bias is known, and after its 3 s start-up"
echo "   the attitude filter (the MPU6050's gyroscope fused in) gives the heading"
sleep 7
show
echo "\$ busctl get-property $object Attitude RateOfTurn FilterDetail"
bctl get-property $object Attitude RateOfTurn FilterDetail
echo "\$ busctl call $object GetSample"
bctl call $object GetSample
echo "== the daemon's log"
cat "$work/magcald.log"
