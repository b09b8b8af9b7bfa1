#!/usr/bin/env bash
# The soak: magcald at its highest rate (75 Hz) on the simulator, a private bus, injected chip
# faults (bus errors, unplug/replug, saturation) and clients hammering GetSample, property
# reads and ReadRaw, some leaving mid-call (bench/soak_client.cpp). At the end: the daemon is
# still running, and its resident memory and open descriptors are where they started.
# Exit status 1 when they grew (or the daemon died). Short in CI (.ci/run), longer by hand.
# Usage: bench/soak.sh [SECONDS=60] [BUILD_DIR=build]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
build=${2:-${MAGCALD_BUILD_DIR:-$top/build}}
client=$build/bench/magcald_soak_client
for program in "$build/magcald" "$client"; do
    [ -x "$program" ] || { echo "soak: $program is missing (build the bench targets: cmake --build build --target magcald_benchmarks)" >&2; exit 2; }
done

. "$top/tools/lib/private-bus.sh"
start_private_bus
control=$work/control
: >"$control"
printf '[Sensor]\nSampleRate=75\n[Service]\nCalibrationPath=%s/calibration.conf\n' "$work" >"$work/magcald.conf"
MAGCALD_SIM_CONTROL=$control start_daemon "$build/magcald" "$work/magcald.conf"
wait_until_running
sleep 2  # past start-up allocations

fds() { ls "/proc/$daemon_pid/fd" | wc -l; }
rss() { awk '/VmRSS/ { print $2 }' "/proc/$daemon_pid/status"; }
fds0=$(fds); rss0=$(rss)

# Faults, one every few seconds, while the clients run.
(
    end=$((SECONDS + seconds))
    while [ $SECONDS -lt $end ]; do
        for fault in "fault eio 3" "unplug" "replug" "saturate on" "saturate off" "fault etimedout 2"; do
            echo "$fault" >>"$control"
            sleep 2
            [ $SECONDS -lt $end ] || break
        done
    done
    echo replug >>"$control"
    echo "saturate off" >>"$control"
) &
faults=$!
"$client" "$address" "$seconds" 8
wait $faults
sleep 3  # the last ReadRaw calls time out or complete; the sensor recovers

state=$(busctl --address="$address" get-property $object State)
fds1=$(fds); rss1=$(rss)
echo "soak: ${seconds} s at 75 Hz with faults; daemon $state"
echo "soak: open descriptors ${fds0} -> ${fds1}; resident memory ${rss0} kB -> ${rss1} kB"
status=0
kill -0 "$daemon_pid" || { echo "soak: the daemon died" >&2; status=1; }
[ "$fds1" -le "$fds0" ] || { echo "soak: descriptors grew" >&2; status=1; }
# Allocator noise is a few hundred kB; a leak over a minute of load would be far more.
[ "$rss1" -le $((rss0 + 1024)) ] || { echo "soak: resident memory grew by more than 1 MiB" >&2; status=1; }
[ "$state" = 's "running"' ] || { echo "soak: the daemon did not recover (State $state)" >&2; status=1; }
grep -c "" "$work/magcald.log" | xargs echo "soak: daemon log lines:"
exit $status
