#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/) with clang 14 under AddressSanitizer and
# UndefinedBehaviorSanitizer in build-fuzz/, and runs each for a bounded time from its seed
# corpus (tests/fuzz/<target>/), printing executions and coverage per target. Fails if any
# target finds a crash, a sanitizer report, a leak, a timeout or a broken invariant; the input
# is kept in build-fuzz/findings/<target>/ (add it to tests/fuzz/<target>/ with the fix, and a
# unit test naming the bug).
# Usage: tools/fuzz.sh [SECONDS_PER_TARGET (default 20)] [TARGET...]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-20}
[ $# -gt 0 ] && shift
case $seconds in
    '' | *[!0-9]*) echo "tools/fuzz.sh: SECONDS_PER_TARGET must be a whole number, got '$seconds'" >&2; exit 2 ;;
esac
all_targets=(sample_csv calibration_file config dbus_arguments wmm utf8_text)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all_targets[@]}")
for t in "${targets[@]}"; do
    if [ ! -d "$top/tests/fuzz/$t" ]; then
        echo "tools/fuzz.sh: no fuzz target '$t' (known: ${all_targets[*]})" >&2
        exit 2
    fi
done
if ! command -v clang++-14 >/dev/null || ! compgen -G "/usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a" >/dev/null; then
    echo "tools/fuzz.sh: needs clang-14 and libclang-rt-14-dev (tools/deps.sh --ci installs them)" >&2
    exit 1
fi
jobs=$(nproc 2>/dev/null || echo 2)
build=$top/build-fuzz
# shellcheck source=tools/build-env.sh
. "$top/tools/build-env.sh"

echo "== building the fuzz targets (clang 14, ASan + UBSan + libFuzzer) in build-fuzz/"
cmake -S "$top" -B "$build" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" -DMAGCALD_FUZZ=ON -DMAGCALD_BUILD_TESTS=OFF \
    -DMAGCALD_BUILD_BENCH=OFF -DMAGCALD_WERROR=ON "${compiler_cache_args[@]}" >/dev/null
cmake --build "$build" -j"$jobs" --target "${targets[@]/#/magcald_fuzz_}"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
results=$build/results
rm -rf "$results"
mkdir -p "$results"

fuzz_one() {  # TARGET: runs it, leaves its summary line (and a mark if it failed) in $results
    local t=$1 corpus=$build/corpus/$1 findings=$build/findings/$1/ log=$build/fuzz-$1.log status=0
    mkdir -p "$corpus" "$findings"    # the corpus grows across runs; the seeds stay untouched
    # -max_len: the biggest seed is the 4.5 kB WMM file; 16 kB lets inputs grow past the
    # parsers' line limit (4096) without slowing every run. -timeout: a parser that spends a
    # second on 16 kB is a finding too.
    "$build/tests/fuzz/magcald_fuzz_$t" -max_total_time="$seconds" -max_len=16384 -timeout=5 \
        -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$findings" \
        "$corpus" "$top/tests/fuzz/$t" >"$log" 2>&1 || status=$?
    local runs rate cov ft units
    # A crashed run may lack some of these lines: "?" then, not an abort.
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n1)
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2 || true)
    ft=$(grep -o 'ft: [0-9]*' "$log" | tail -n1 | cut -d' ' -f2 || true)
    units=$(find "$corpus" -type f | wc -l)
    printf '%-17s %6s s %12s runs %8s/s  cov %6s  ft %6s  corpus %5s\n' \
        "$t" "$seconds" "${runs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$units" >"$results/$t"
    if [ "$status" -ne 0 ]; then
        touch "$results/$t.failed"
        { echo "!! $t failed (exit $status); the last lines of $log:"; tail -n 40 "$log"
          echo "!! the input is in $findings"; } >&2
    fi
}

# One target per core at a time: each fuzzer is a single process.
echo "== fuzzing ${targets[*]} for $seconds s each, $jobs at a time"
running=0
for t in "${targets[@]}"; do
    if [ "$running" -ge "$jobs" ]; then
        wait -n
        running=$((running - 1))
    fi
    fuzz_one "$t" &
    running=$((running + 1))
done
wait
summary=()
failed=()
for t in "${targets[@]}"; do
    summary+=("$(cat "$results/$t")")
    [ -e "$results/$t.failed" ] && failed+=("$t")
done
echo "== fuzzing summary (cov: instrumented edges reached; ft: libFuzzer's features)"
printf '%s\n' "${summary[@]}"
if [ ${#failed[@]} -gt 0 ]; then
    echo "== FINDINGS in: ${failed[*]}" >&2
    exit 1
fi
echo "== no findings"
