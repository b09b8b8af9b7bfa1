#!/usr/bin/env bash
# Line and branch coverage per layer (gcovr, from Debian's gcovr package). Builds
# build-coverage/ with gcc --coverage and runs the unit tests (the figure is what the unit
# tests alone prove), or with --all every test ctest knows (the CLI, pty and D-Bus tests run
# the real magcald binary, whose coverage counts too: the service and cli layers are reached
# only that way); prints one row per layer. The HTML report is build-coverage/coverage/index.html.
# Usage: tools/coverage.sh [--all]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
build=$top/build-coverage
jobs=${COVERAGE_JOBS:-$(nproc 2>/dev/null || echo 2)}
if ! command -v gcovr >/dev/null; then
    echo "== installing gcovr"
    if [ "$(id -u)" -eq 0 ]; then apt-get install -y --no-install-recommends gcovr >/dev/null
    else sudo apt-get install -y --no-install-recommends gcovr >/dev/null; fi
fi
cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DMAGCALD_BUILD_BENCH=OFF -DMAGCALD_BUILD_TESTS=ON \
    -DCMAKE_CXX_FLAGS="--coverage -O0" -DCMAKE_EXE_LINKER_FLAGS="--coverage" >/dev/null
all=0
[ "${1:-}" = "--all" ] && all=1
if [ "$all" = 1 ]; then cmake --build "$build" -j"$jobs"; else cmake --build "$build" -j"$jobs" --target magcald_unit_tests; fi
find "$build" -name '*.gcda' -delete
if [ "$all" = 1 ]; then
    # The D-Bus tests start their own private bus; a failing test still leaves its coverage.
    ctest --test-dir "$build" -j"$((2 * jobs))" --timeout 600 >"$build/ctest.log" 2>&1 ||
        echo "== some tests failed under the coverage build (see $build/ctest.log)"
else
    (cd "$build" && ./tests/magcald_unit_tests --gtest_brief=1 >/dev/null)
fi
mkdir -p "$build/coverage"
# Each layer's table goes to a file of its own: gcovr replaces its output file, and as root
# "--txt /dev/null" turned /dev/null into a regular file for the whole machine.
printf '%-10s %8s %8s\n' layer lines branches
for layer in core sys chip sim io service cli; do
    summary=$(gcovr --root "$top" --object-directory "$build" --filter "$top/src/$layer/" \
        --exclude-throw-branches --exclude-unreachable-branches --print-summary \
        --txt "$build/coverage/$layer.txt" 2>/dev/null)
    lines=$(printf '%s\n' "$summary" | sed -n 's/^lines: *\([0-9.]*%\).*/\1/p')
    branches=$(printf '%s\n' "$summary" | sed -n 's/^branches: *\([0-9.]*%\).*/\1/p')
    printf '%-10s %8s %8s\n' "$layer" "$lines" "$branches"
done
gcovr --root "$top" --object-directory "$build" --filter "$top/src/" --exclude-throw-branches \
    --exclude-unreachable-branches --html-details "$build/coverage/index.html" >/dev/null 2>&1
echo "HTML report: $build/coverage/index.html"
