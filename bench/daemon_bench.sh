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

. "$top/tools/lib/private-bus.sh"
start_private_bus
printf '[Sensor]\nSampleRate=%s\n[Service]\nCalibrationPath=%s/calibration.conf\n' "$rate" "$work" >"$work/magcald.conf"
start_daemon "$build/magcald" "$work/magcald.conf"
wait_until_running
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
