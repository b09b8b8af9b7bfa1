#!/usr/bin/env bash
# Runs the whole test suite N times in a row while stress-ng keeps both cores busy, to show the
# tests do not depend on a quiet machine (no fixed sleeps, no wall-clock windows). Prints one
# line per run and "K of N runs passed"; exits 1 if any run failed (its failed tests are listed
# and its full output kept in BUILD/stress-check/run-I.log).
# Usage: tools/stress-check.sh [N (default 10)] [BUILD_DIR (default build, already built)]
# Environment: STRESS_CPU  stress-ng CPU workers (default 2); 0 runs without load.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
runs=${1:-10}
build=${2:-$top/build}
workers=${STRESS_CPU:-2}
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "tools/stress-check.sh: N must be a positive whole number, got '$runs'" >&2; exit 2; }
[ -f "$build/CTestTestfile.cmake" ] || { echo "tools/stress-check.sh: $build is not a configured build with tests (build it first)" >&2; exit 2; }
jobs=$(nproc 2>/dev/null || echo 2)

stress_pid=
stop_stress() { if [ -n "$stress_pid" ]; then kill "$stress_pid" 2>/dev/null || true; wait "$stress_pid" 2>/dev/null || true; fi; }
trap stop_stress EXIT
if [ "$workers" -gt 0 ]; then
    if ! command -v stress-ng >/dev/null; then
        echo "== installing stress-ng"
        if [ "$(id -u)" -eq 0 ]; then apt-get install -y --no-install-recommends stress-ng >/dev/null
        else sudo apt-get install -y --no-install-recommends stress-ng >/dev/null; fi
    fi
    stress-ng --cpu "$workers" --timeout 0 --quiet &
    stress_pid=$!
    echo "== stress-ng --cpu $workers running (pid $stress_pid)"
fi

logs=$build/stress-check
mkdir -p "$logs"
passed=0
for ((i = 1; i <= runs; i++)); do
    SECONDS=0
    # --output-on-failure: a flaky failure is seen once, and its output is all there is of it.
    if ctest --test-dir "$build" --no-tests=error --output-on-failure -j"$jobs" --timeout 300 > "$logs/run-$i.log" 2>&1; then
        passed=$((passed + 1))
        echo "run $i of $runs: passed (${SECONDS} s, load $(cut -d' ' -f1 /proc/loadavg))"
    else
        echo "run $i of $runs: FAILED (${SECONDS} s): $(grep -E '^\s+[0-9]+ - ' "$logs/run-$i.log" | sed 's/^ *//' | paste -sd';')"
    fi
done
echo "$passed of $runs runs passed"
[ "$passed" -eq "$runs" ]
