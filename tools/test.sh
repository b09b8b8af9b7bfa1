#!/usr/bin/env bash
# Builds magcald and runs the whole test suite twice: a normal build, then an
# AddressSanitizer + UndefinedBehaviorSanitizer build. Also checks the systemd unit's
# hardening score. Usage: tools/test.sh [--no-sanitize]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
jobs=$(nproc 2>/dev/null || echo 2)
sanitize=1
[ "${1:-}" = "--no-sanitize" ] && sanitize=0
# shellcheck source=tools/compiler-cache.sh
. "$top/tools/compiler-cache.sh"

run_suite() {  # build-dir extra-cmake-args...
    local dir=$1; shift
    # The options the suite needs are forced, whatever an earlier configure (tools/demo.sh
    # configures build/ without tests) left in the cache; warnings are errors for us.
    cmake -S "$top" -B "$dir" -DMAGCALD_BUILD_TESTS=ON -DMAGCALD_WERROR=ON "${compiler_cache_args[@]}" "$@" >/dev/null
    cmake --build "$dir" -j"$jobs"
    # --no-tests=error: a run that found no test is a failure, never a green one. Four tests
    # per core: most of them wait on the simulated sensor's real-time rate (one per core used
    # about a tenth of the CPU), so this cuts the pass's time by two thirds.
    ctest --test-dir "$dir" --output-on-failure --no-tests=error -j"$((4 * jobs))" --timeout 300
}

SECONDS=0
# Built as the package is (Release, -O3, for /usr; no debugger symbols, which the tests do not
# need and which cost a third of the compile): the warnings a user's Release build would meet
# are ours first, and tools/package.sh can package this very build (CI does).
echo "== normal build (Release, as packaged)"
run_suite "$top/build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O3 -DNDEBUG" -DCMAKE_INSTALL_PREFIX=/usr

if [ -x "$top/tools/check-unit-security.sh" ]; then
    echo "== systemd unit hardening"
    "$top/tools/check-unit-security.sh"
fi

if [ "$sanitize" = 1 ]; then
    echo "== AddressSanitizer + UndefinedBehaviorSanitizer build"
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
        run_suite "$top/build-sanitize" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGCALD_SANITIZE=ON -DMAGCALD_BUILD_BENCH=OFF \
            -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1"  # the sanitizers' usual level; g1 keeps stack traces
fi
echo "== all tests passed (${SECONDS} s)"
