#!/usr/bin/env bash
# Builds magcald and runs the whole test suite twice: a normal build, then an
# AddressSanitizer + UndefinedBehaviorSanitizer build. Also checks the systemd unit's
# hardening score. Usage: tools/test.sh [--no-sanitize]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
jobs=$(nproc 2>/dev/null || echo 2)
sanitize=1
[ "${1:-}" = "--no-sanitize" ] && sanitize=0
# shellcheck source=tools/build-env.sh
. "$top/tools/build-env.sh"

build() {  # build-dir extra-cmake-args...
    local dir=$1; shift
    # The options the suite needs are forced, whatever an earlier configure (tools/demo.sh
    # configures build/ without tests) left in the cache; warnings are errors for us.
    cmake -S "$top" -B "$dir" -DMAGCALD_BUILD_TESTS=ON -DMAGCALD_WERROR=ON "${compiler_cache_args[@]}" "$@" >/dev/null
    cmake --build "$dir" -j"$jobs"
}
# Some cases act as other users (nobody; geoclue for the real monitor-sensor), which only root
# can. From a user the builds stay the user's and only ctest runs through sudo (tools/deps.sh
# needed it already), its credentials kept fresh for the whole run so no prompt comes halfway.
as_root=()
if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
        echo "tools/test.sh: some tests act as other users and need root: run it as root, or install sudo" >&2
        exit 1
    fi
    sudo -v
    ( while sudo -n -v 2>/dev/null; do sleep 60; done ) </dev/null >/dev/null 2>&1 &  # no pipe of the caller held open
    keep_sudo_pid=$!
    trap 'kill "$keep_sudo_pid" 2>/dev/null || true' EXIT
    as_root=(sudo --)
fi
run_tests() {  # build-dir [NAME=VALUE...]: the environment of the tests
    local dir=$1; shift
    # --no-tests=error: a run that found no test is a failure, never a green one. Four tests
    # per core: many of them wait on a simulated chip's rate or a daemon's replies, so this
    # keeps the cores busy.
    "${as_root[@]}" env "$@" ctest --test-dir "$dir" --output-on-failure --no-tests=error -j"$((4 * jobs))" --timeout 300
}

SECONDS=0
# Built as the package is (Release, -O3, for /usr; no debugger symbols, which the tests do not
# need and which cost a third of the compile): the warnings a user's Release build would meet
# are ours first, and tools/package.sh can package this very build (CI does).
echo "== normal build (Release, as packaged)"
normal_build_args=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O3 -DNDEBUG" -DCMAKE_INSTALL_PREFIX=/usr)
build "$top/build" "${normal_build_args[@]}"

if [ -x "$top/tools/check-unit-security.sh" ]; then
    echo "== systemd unit hardening"
    "$top/tools/check-unit-security.sh"
fi

if [ "$sanitize" = 0 ]; then
    echo "== normal pass's tests"
    run_tests "$top/build"
    echo "== all tests passed (${SECONDS} s)"
    exit 0
fi

# The normal pass's tests run while the sanitizer build compiles: they spend most of their
# time waiting (on a simulated chip's rate, a daemon's replies), the compile wants the cores.
# Their output is printed when both are done; either failing fails the run.
log=$(mktemp)
trap 'rm -f "$log"; [ -z "${keep_sudo_pid:-}" ] || kill "$keep_sudo_pid" 2>/dev/null || true' EXIT
echo "== normal pass's tests (beside the sanitizer build; output below when it is done)"
run_tests "$top/build" >"$log" 2>&1 &
tests_pid=$!
echo "== AddressSanitizer + UndefinedBehaviorSanitizer build"
build_status=0
# Configured as the normal build is: the instrumented code takes its own level (-O1 -g1,
# assertions on; the top CMakeLists.txt), and the test code's compile commands stay the normal
# build's, so ccache hands back the objects the normal build just made.
build "$top/build-sanitize" -DMAGCALD_SANITIZE=ON -DMAGCALD_BUILD_BENCH=OFF "${normal_build_args[@]}" || build_status=$?
tests_status=0
wait "$tests_pid" || tests_status=$?
echo "== normal pass's tests (their output)"
cat "$log"
[ "$tests_status" -eq 0 ] || { echo "!! tools/test.sh: the normal pass's tests failed" >&2; exit "$tests_status"; }
[ "$build_status" -eq 0 ] || { echo "!! tools/test.sh: the sanitizer build failed" >&2; exit "$build_status"; }

echo "== sanitizer pass's tests"
run_tests "$top/build-sanitize" ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
echo "== all tests passed (${SECONDS} s)"
