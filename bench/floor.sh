#!/usr/bin/env bash
# The cost at the floor (a benchmark, not a test): prints a summary of
#  1. the per-sample path, stage by stage, in ns (Google Benchmark);
#  2. instructions per sample under valgrind --tool=callgrind (machine-independent), amd64;
#  3. the daemon's CPU time per sample at RATE Hz beside a bare sd-event timer loop on the
#     same private bus at the same rate, in the same run, and the peak RSS of both;
#  4. syscalls per sample of both (strace -c), and I2C transactions per sample (ltrace on
#     libi2c) of the daemon on the LD_PRELOAD emulation of /dev/i2c-N.
# Usage: bench/floor.sh [SECONDS=20] [BUILD_DIR=build-release]   (env RATE=75)
# The build is Release, as packaged; it is configured with the benchmarks when they are missing.
# Needs valgrind, strace and ltrace (apt-get install valgrind strace ltrace); what is missing
# is said and skipped.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-20}
rate=${RATE:-75}
build=${2:-$top/build-release}
targets=(magcald magcald_bare_loop magcald_bare_loop_cxx magcald_sample_path_benchmark magcald_i2c_sim_preload)
cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=Release -DMAGCALD_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j"${JOBS:-$(nproc 2>/dev/null || echo 2)}" --target "${targets[@]}" >/dev/null
bench=$build/bench
preload=$(ls "$build"/tools/i2c-sim-preload/libmagcald_i2c_sim_preload.so)

echo "== 1. per-sample path (Google Benchmark, ns per call)"
"$bench/magcald_sample_path_benchmark" --benchmark_min_time=0.5 --benchmark_format=csv 2>/dev/null |
    awk -F, 'NR > 1 { gsub(/"/, "", $1); printf "  %-16s %8.1f ns\n", $1, $3 }'

echo "== 2. instructions per sample (callgrind, amd64)"
if command -v valgrind >/dev/null; then
    instructions() {  # N: instructions of a whole run of N samples
        valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bench/magcald_sample_path_benchmark" --repeat "$1" 2>&1 >/dev/null |
            sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
    }
    few=$(instructions 1000); many=$(instructions 11000)
    echo "  $(( (many - few) / 10000 )) instructions per sample (read + compute_sample; (I(11000) - I(1000)) / 10000)"
else
    echo "  valgrind not installed: not measured"
fi

. "$top/tools/lib/private-bus.sh"
start_private_bus
printf '[Sensor]\nSampleRate=%s\n[Service]\nCalibrationPath=%s/calibration.conf\n' "$rate" "$work" >"$work/magcald.conf"
start_daemon "$build/magcald" "$work/magcald.conf"
"$bench/magcald_bare_loop" "$address" "$rate" >"$work/bare.out" 2>"$work/bare.log" &
bare_pid=$!
"$bench/magcald_bare_loop_cxx" "$address" "$rate" >"$work/bare_cxx.out" 2>"$work/bare_cxx.log" &
cxx_pid=$!
trap 'kill $bare_pid $cxx_pid 2>/dev/null; stop_private_bus' EXIT
wait_until_running
for loop in bare bare_cxx; do
    for _ in $(seq 100); do grep -qx ready "$work/$loop.out" && break; sleep 0.1; done
    grep -qx ready "$work/$loop.out" || { echo "the $loop loop did not start:" >&2; cat "$work/$loop.log" >&2; exit 1; }
done

echo "== 3. CPU per sample at $rate Hz over ${seconds} s, the daemon (--device sim) beside the bare loop"
cpu_ns() { awk '{ print $1 }' "/proc/$1/schedstat"; }  # time on a CPU, ns (exact, unlike stat's ticks)
d0=$(cpu_ns "$daemon_pid"); b0=$(cpu_ns "$bare_pid"); c0=$(cpu_ns "$cxx_pid"); w0=$(date +%s%N)
sleep "$seconds"
d1=$(cpu_ns "$daemon_pid"); b1=$(cpu_ns "$bare_pid"); c1=$(cpu_ns "$cxx_pid"); w1=$(date +%s%N)
hwm() { awk '/VmHWM/ { printf "%.2f MiB", $2 / 1024 }' "/proc/$1/status"; }
awk -v d="$((d1 - d0))" -v b="$((b1 - b0))" -v wall="$((w1 - w0))" -v rate="$rate" \
    -v drss="$(hwm "$daemon_pid")" -v brss="$(hwm "$bare_pid")" -v c="$((c1 - c0))" -v crss="$(hwm "$cxx_pid")" 'BEGIN {
    n = wall / 1e9 * rate
    printf "  daemon     %7.1f us per sample (%.2f %% of a core), peak RSS %s\n", d / n / 1e3, 100 * d / wall, drss
    printf "  bare loop  %7.1f us per wake-up (%.2f %% of a core), peak RSS %s\n", b / n / 1e3, 100 * b / wall, brss
    printf "  ratio      %7.2f (target <= 1.3)\n", d / b
    printf "  the bare loop as a C++ program with <iostream>: %.1f us per wake-up, peak RSS %s\n", c / n / 1e3, crss }'
kill "$bare_pid" "$cxx_pid"; wait "$bare_pid" "$cxx_pid" 2>/dev/null || true
kill "$daemon_pid"; wait "$daemon_pid" 2>/dev/null || true
daemon_pid=

echo "== 4. syscalls and I2C transactions per sample (LD_PRELOAD emulation of /dev/i2c-77)"
strace_window=$(( seconds < 10 ? seconds : 10 ))
bus=77
printf '[Sensor]\nDevice=/dev/i2c-%s\nSampleRate=%s\n[Service]\nCalibrationPath=%s/calibration.conf\n' \
    "$bus" "$rate" "$work" >"$work/preload.conf"
LD_PRELOAD=$preload MAGCALD_PRELOAD_I2C_BUS=$bus "$build/magcald" run --bus "$address" --config "$work/preload.conf" \
    2>"$work/magcald.log" &
daemon_pid=$!
wait_until_running
"$bench/magcald_bare_loop" "$address" "$rate" >"$work/bare.out" 2>"$work/bare.log" &
bare_pid=$!
for _ in $(seq 100); do grep -qx ready "$work/bare.out" && break; sleep 0.1; done
per_sample() {  # PID LABEL: strace -c attached for the window; syscalls per sample
    strace -f -c -p "$1" -o "$work/strace.$1" 2>/dev/null &
    local tracer=$!
    sleep "$strace_window"
    kill -INT "$tracer"; wait "$tracer" 2>/dev/null || true
    awk -v n="$((strace_window * rate))" -v label="$2" '
        $1 ~ /^[0-9.]+$/ && NF >= 5 { name = $NF; calls = $4; if (name != "total") per[name] = calls / n }
        $NF == "total" { total = $4 }
        END {
            printf "  %-10s %5.2f syscalls per sample:", label, total / n
            for (s in per) if (per[s] >= 0.05) printf " %s %.2f", s, per[s]
            printf "\n" }' "$work/strace.$1"
}
if command -v strace >/dev/null; then
    per_sample "$daemon_pid" daemon
    per_sample "$bare_pid" "bare loop"
else
    echo "  strace not installed: syscalls not counted"
fi
if command -v ltrace >/dev/null; then
    ltrace -c -f -p "$daemon_pid" -e 'i2c_smbus_*' -o "$work/ltrace" 2>/dev/null &
    tracer=$!
    sleep "$strace_window"
    kill -INT "$tracer"; wait "$tracer" 2>/dev/null || true
    awk -v n="$((strace_window * rate))" '
        $1 ~ /^[0-9.]+$/ && NF >= 5 { printf "  %s: %.2f per sample\n", $NF, $4 / n; total += $4 }
        END { printf "  I2C transactions per sample: %.2f (target 1)\n", total / n }' "$work/ltrace"
else
    echo "  ltrace not installed: I2C transactions not counted"
fi
