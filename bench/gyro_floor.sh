#!/usr/bin/env bash
# The gyroscope's cost at the floor (a benchmark, not a test; bench/floor.sh's sibling): the
# daemon on a simulated GY-87 with the gyroscope fused (the MPU6050's FIFO at 100 Hz) beside the
# bare sd-event timer loop (bench/bare_loop.cpp) at 100 Hz on the same private bus, measured over
# the same windows: CPU time from /proc/PID/schedstat (ns, not clock ticks), per tick and per IMU
# sample, and the ratio daemon / bare loop per window. Four daemons, one after the other in
# each round (so the machine's drift spreads over all three):
#   gyro-100   SampleRate=100, [Gyroscope] Rate=100: one FIFO frame a tick, per IMU sample at 100 Hz
#   gyro-15    SampleRate=15 (the default), Rate=100: ~6.7 frames batched a tick
#   nogyro-100 SampleRate=100, [Gyroscope] Enabled=no: the accelerometer-only tilt path at 100 Hz
#   fused-100  as gyro-100, with a calibration that carries a gyroscope bias: the simulated board
#              turns slowly (the demo's turn), so without one the rest detector never finds rest
#              and the filter stays "initialising" (its view not published); with one it runs
#              (FilterState "running" after its 3 s ramp: the whole fused path every tick)
# The board is the simulated GY-87 (`--device sim:gy87`'s) carrying a QMC5883L behind the MPU's
# bypass, as many GY-87 clones do (the HMC5883L stops at 75 Hz). It is reached through the
# LD_PRELOAD emulation of /dev/i2c-N (MAGCALD_SIM_BOARD=gy87 MAGCALD_SIM_CHIP=qmc5883l), so the
# daemon runs its real Linux I2C backend, and without a control file: `--device sim:gy87` with a
# control file's `chip qmc5883l` would poll that file (one read(2)) before every transaction,
# a cost of the simulator alone. The simulated chips still run inside the daemon's process:
# magcald_sim_tick_cost --paced (bench/sim_tick_cost.cpp) times the simulator's share of each
# tick on the same config and board at the same rate (caches as cold as the daemon's: back to
# back it costs a tenth), and the ratio is also given with that share taken out (what a real
# chip would leave, less the kernel's time in its ioctls, which the emulation skips).
# Usage: bench/gyro_floor.sh [SECONDS=20] [REPEATS=5] [BUILD_DIR=build-release]   (env WARMUP=10)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-20}
repeats=${2:-5}
build=${3:-$top/build-release}
warmup=${WARMUP:-10}
rate=100
targets=(magcald magcald_bare_loop magcald_sim_tick_cost magcald_i2c_sim_preload)
cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=Release -DMAGCALD_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j"${JOBS:-$(nproc 2>/dev/null || echo 2)}" --target "${targets[@]}" >/dev/null
preload=$(ls "$build"/tools/i2c-sim-preload/libmagcald_i2c_sim_preload.so)
i2c_bus=77

. "$top/tools/lib/private-bus.sh"
start_private_bus
cases=(gyro-100 gyro-15 nogyro-100 fused-100)
config_of() {  # CASE: the config file's text
    local sample_rate=100 enabled=auto calibration=calibration.conf
    [ "$1" = gyro-15 ] && sample_rate=15
    [ "$1" = nogyro-100 ] && enabled=no
    [ "$1" = fused-100 ] && calibration=gyro-calibration.conf
    printf '[Sensor]\nDevice=/dev/i2c-%s\nChip=qmc5883l\nSampleRate=%s\n[Gyroscope]\nEnabled=%s\nRate=%s\n[Service]\nCalibrationPath=%s/%s\n' \
        "$i2c_bus" "$sample_rate" "$enabled" "$rate" "$work" "$calibration"
}
printf '[Calibration]\nMethod=six-face\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\nGain=12000\nChip=QMC5883L\nGyroChip=MPU6050\nGyroBias=0 0 0\nGyroBiasTemperatureC=25\n' \
    >"$work/gyro-calibration.conf"
ticks_of() { [ "$1" = gyro-15 ] && echo 15 || echo "$rate"; }  # the daemon's ticks a second
for c in "${cases[@]}"; do config_of "$c" >"$work/$c.conf"; done
unset MAGCALD_SIM_CONTROL
export MAGCALD_SIM_BOARD=gy87 MAGCALD_SIM_CHIP=qmc5883l

"$build/bench/magcald_bare_loop" "$address" "$rate" >"$work/bare.out" 2>"$work/bare.log" &
bare_pid=$!
trap 'kill $bare_pid 2>/dev/null; stop_private_bus' EXIT
for _ in $(seq 100); do grep -qx ready "$work/bare.out" && break; sleep 0.1; done
grep -qx ready "$work/bare.out" || { echo "the bare loop did not start:" >&2; cat "$work/bare.log" >&2; exit 1; }

cpu_ns() { awk '{ print $1 }' "/proc/$1/schedstat"; }  # time on a CPU, ns (exact, unlike stat's ticks)
filter_state() { busctl --address="$address" get-property $object FilterState 2>/dev/null | awk '{ print $2 }'; }
echo "== CPU at $rate Hz, ${repeats} rounds of ${seconds} s windows (after ${warmup} s of warm-up), the daemon on the simulated GY-87 (QMC5883L) beside the bare loop"
: >"$work/windows"
for round in $(seq "$repeats"); do
    for c in "${cases[@]}"; do
        LD_PRELOAD=$preload MAGCALD_PRELOAD_I2C_BUS=$i2c_bus "$build/magcald" run --bus "$address" \
            --config "$work/$c.conf" 2>"$work/magcald.log" &
        daemon_pid=$!
        wait_until_running
        sleep "$warmup"
        # The filter's ramp and its first field checks: running before the window opens.
        [ "$c" = fused-100 ] && for _ in $(seq 100); do [ "$(filter_state)" = '"running"' ] && break; sleep 0.2; done
        d0=$(cpu_ns "$daemon_pid"); b0=$(cpu_ns "$bare_pid"); w0=$(date +%s%N)
        sleep "$seconds"
        d1=$(cpu_ns "$daemon_pid"); b1=$(cpu_ns "$bare_pid"); w1=$(date +%s%N)
        state=$(filter_state)
        kill "$daemon_pid"; wait "$daemon_pid" 2>/dev/null || true
        daemon_pid=
        echo "$c $round $((d1 - d0)) $((b1 - b0)) $((w1 - w0)) $state" >>"$work/windows"
        awk -v c="$c" -v r="$round" -v d="$((d1 - d0))" -v b="$((b1 - b0))" -v wall="$((w1 - w0))" -v rate="$rate" \
            -v ticks="$(ticks_of "$c")" -v state="$state" 'BEGIN {
            printf "  round %d %-10s daemon %6.1f us a tick, bare %5.1f us a wake-up, ratio per IMU sample %.2f (FilterState %s)\n",
                r, c, d / (wall / 1e9 * ticks) / 1e3, b / (wall / 1e9 * rate) / 1e3, d / b, state }'
    done
done

echo "== the simulator's share (magcald_sim_tick_cost --paced: the same config and board, the supervisors' ticks at the same rate)"
for c in "${cases[@]}"; do
    "$build/bench/magcald_sim_tick_cost" --paced "$work/$c.conf" 10 5 >"$work/$c.sim"
    echo "  $c: $(cat "$work/$c.sim")"
    "$build/bench/magcald_sim_tick_cost" "$work/$c.conf" 30 15 >"$work/$c.hot"
    echo "  $c back to back (warm caches): $(cat "$work/$c.hot")"
done

echo "== summary (median of the rounds, [min, max]); per IMU sample = per 1/$rate s (the FIFO's rate; nogyro-100: the accelerometer's sample a tick)"
printf '  %-10s %-26s %-22s %-22s %-10s %-22s\n' case "daemon us per IMU sample" "bare us per wake-up" "ratio daemon/bare" "sim us" "ratio without the sim"
for c in "${cases[@]}"; do
    sim_tick=$(awk '{ print $2 }' "$work/$c.sim")
    awk -v c="$c" -v rate="$rate" -v ticks="$(ticks_of "$c")" -v sim_tick="$sim_tick" '
        $1 == c { n++; wall = $5 / 1e9; d[n] = $3 / (wall * rate) / 1e3; b[n] = $4 / (wall * rate) / 1e3
                  ratio[n] = $3 / $4; sim_us = sim_tick * ticks / rate / 1e3; bare_ratio[n] = (d[n] - sim_us) / b[n] }
        function sort(a, k,   i, j, t) { for (i = 2; i <= k; i++) for (j = i; j > 1 && a[j - 1] > a[j]; j--) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t } }
        function med(a, k) { return k % 2 ? a[(k + 1) / 2] : (a[k / 2] + a[k / 2 + 1]) / 2 }
        function cell(a, k, f) { sort(a, k); return sprintf("%s [%s, %s]", sprintf(f, med(a, k)), sprintf(f, a[1]), sprintf(f, a[k])) }
        END {
            sim_us = sim_tick * ticks / rate / 1e3
            printf "  %-10s %-26s %-22s %-22s %-10.1f %-22s\n", c, cell(d, n, "%.1f"), cell(b, n, "%.1f"), cell(ratio, n, "%.2f"),
                sim_us, cell(bare_ratio, n, "%.2f") }' "$work/windows"
done
echo "  (target: the daemon with the gyroscope at 100 Hz within 1.5 times the bare loop per sample)"
