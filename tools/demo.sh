#!/usr/bin/env bash
# The demo, the whole job on a simulated GY-87 board (an HMC5883L behind an MPU6050's I2C
# bypass), about half a minute after the build. Installs nothing; everything lives in a temp
# folder and a private D-Bus, stopped and removed at the end. Builds build/magcald if needed.
#  1. magcald calibrate --yes --device sim:gy87: the six-face calibration of both chips, the
#     simulated brick turned by the program itself, its clock 10 times faster (seconds, not the
#     minutes a person takes);
#  2. magcald run on a private bus, uncalibrated: its heading beside the simulated truth, level
#     and tilted;
#  3. the calibration installed (SIGHUP reloads it): the same poses, the error gone;
#  4. magcald status, then magcald watch --json | jq while the board turns.
# Usage: tools/demo.sh
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
build=${MAGCALD_BUILD_DIR:-$top/build}
magcald=$build/magcald
if [ ! -x "$magcald" ]; then
    echo "== building $magcald"
    # shellcheck source=tools/build-env.sh
    . "$top/tools/build-env.sh"
    cmake -S "$top" -B "$build" -DMAGCALD_BUILD_TESTS=OFF -DMAGCALD_BUILD_BENCH=OFF "${compiler_cache_args[@]}" >/dev/null
    cmake --build "$build" -j"$(nproc 2>/dev/null || echo 2)" --target magcald
fi

. "$top/tools/lib/private-bus.sh"
start_private_bus
bctl() { busctl --address="$address" "$@"; }

# The daemon's config: its calibration in $work. The gyroscope's filter is off here: the poses
# below jump from one to the next, which no gyroscope can follow (it sees no turn, and takes the
# new field for a disturbance); a real board turns, and the filter follows it.
printf '[Service]\nCalibrationPath=%s/calibration.conf\n[Gyroscope]\nEnabled=no\n' "$work" >"$work/magcald.conf"
: >"$work/control"

echo "== 1. calibrate: \$ magcald calibrate --yes --device sim:gy87 --method six-face --samples 20 --output new.conf"
echo "   (--yes: the program turns the simulated brick itself; MAGCALD_SIM_SPEED=10: its clock runs 10 times faster)"
# --bus: the private bus, where no daemon runs yet, so calibrate reads the chips itself (a
# daemon on this machine's system bus would otherwise be asked). The brick drawings are left out.
MAGCALD_SIM_SPEED=10 "$magcald" calibrate --yes --device sim:gy87 --method six-face --samples 20 \
    --output "$work/new.conf" --bus "$address" --config "$work/magcald.conf" 2>&1 |
    awk '/^All faces done/ { report = 1 } report || /^Step |^  ok |^Reading |^Accelerometer: |^Gyroscope: / { print "   " $0 }'

export MAGCALD_SIM_CONTROL="$work/control"
start_daemon "$magcald" "$work/magcald.conf" sim:gy87
wait_until_running

# The board put in a pose (the simulator's control file), then the daemon's heading: the
# circular mean of 8 samples (the sensor's noise is about half a degree a reading) once the
# tilt has settled.
heading_mean() {
    local samples=() last= usec heading
    for _ in $(seq 100); do  # 5 s at most
        { read -r _ usec; read -r _ heading; } < <(bctl get-property $object TimestampUSec Heading)
        if [ "$usec" != "$last" ]; then  # a new sample
            samples+=("$heading")
            last=$usec
        fi
        [ "${#samples[@]}" -ge 8 ] && break
        sleep 0.05
    done
    printf '%s\n' "${samples[@]}" | awk '{ s += sin($1 * 3.14159265358979 / 180); c += cos($1 * 3.14159265358979 / 180) }
        END { h = atan2(s, c) * 180 / 3.14159265358979; if (h < 0) h += 360; printf "%.2f\n", h }'
}
poses() {
    printf '   %-38s %8s %9s %7s\n' "simulated board (the truth)" "truth" "Heading" "error"
    local pose truth words heading
    while IFS='|' read -r pose truth words; do
        echo "$pose" >>"$work/control"
        # Until TiltState is steady again (the pose's jump looks like an acceleration) and a sample has passed.
        for _ in $(seq 50); do
            sleep 0.1
            [ "$(bctl get-property $object TiltState)" = 's "steady"' ] && break
        done
        sleep 0.4
        heading=$(heading_mean)
        printf '   %-38s %8s %9s %7s\n' "$words" "$truth" "$heading" \
            "$(awk -v h="$heading" -v t="$truth" 'BEGIN { d = h - t; while (d > 180) d -= 360; while (d <= -180) d += 360; printf "%+.2f", d }')"
    done <<'EOF'
heading 30|30.00|level, facing 30
heading 120|120.00|level, facing 120
heading 210|210.00|level, facing 210
heading 300|300.00|level, facing 300
orient 20 -15 120|120.00|20 deg right down, nose 15 down, 120
EOF
}

echo
echo "== 2. the daemon, not calibrated yet (\$ magcald run --device sim:gy87 --bus \$ADDRESS, no calibration file):"
echo "   its Heading (busctl get-property ... Heading, 8 samples averaged) beside the simulated board's:"
poses

echo
echo "== 3. the calibration installed: \$ cp new.conf calibration.conf; kill -HUP \$(pidof magcald) (it reloads)"
cp "$work/new.conf" "$work/calibration.conf"
kill -HUP "$daemon_pid"
for _ in $(seq 50); do
    [ "$(bctl get-property $object Calibrated)" = "b true" ] && break
    sleep 0.1
done
poses

echo
echo "== 4. \$ magcald status"
"$magcald" status --bus "$address" | sed 's/^/   /'

echo
# Two decimals for the eye (watch itself prints every digit); a change without Heading is left out.
filter='def r: if . == null then null else . * 100 | round / 100 end;
        select(has("Heading")) | {time, Heading: (.Heading | r), Pitch: (.Pitch | r), Roll: (.Roll | r)}'
echo "== 5. \$ magcald watch --json | jq -c '{time, Heading, Pitch, Roll}', 2 s while the board turns at 20 deg/s"
echo "spin 20" >>"$work/control"
timeout 2 "$magcald" watch --json --bus "$address" | jq -c --unbuffered "$filter" | sed 's/^/   /' || true
echo
echo "== the daemon's log"
sed 's/^/   /' "$work/magcald.log"
