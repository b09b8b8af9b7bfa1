#!/usr/bin/env bash
# Cross-builds the unit tests for a Raspberry Pi architecture and runs them under qemu-user,
# so the maths and the drivers are proven on the Pi's instruction set and ABI (alignment,
# char signedness, 32-bit long and time_t on armhf, ...).
# Usage: tools/cross-test.sh aarch64|armhf [BUILD_DIR]   (tools/cross-deps.sh installs the tools)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
target=${1:-}
case $target in
    aarch64) triplet=aarch64-linux-gnu qemu=qemu-aarch64 ;;
    armhf) triplet=arm-linux-gnueabihf qemu=qemu-arm ;;
    *) echo "usage: tools/cross-test.sh aarch64|armhf [BUILD_DIR]" >&2; exit 2 ;;
esac
build=${2:-$top/build-$target}
jobs=${JOBS:-$(nproc 2>/dev/null || echo 2)}
for tool in "$triplet-g++" "$qemu"; do
    command -v "$tool" >/dev/null || { echo "tools/cross-test.sh: $tool not found: run tools/cross-deps.sh $target" >&2; exit 2; }
done

# shellcheck source=tools/build-env.sh
. "$top/tools/build-env.sh"
SECONDS=0
# As tools/test.sh's normal pass: -O2 as shipped, no debugger symbols, warnings are errors
# (MAGCALD_CROSS_CXXFLAGS to change the level, e.g. -O0 for a quicker armhf build).
# PRE_TEST discovery: the build does not run the test binary (under qemu) to list its tests.
cmake -S "$top" -B "$build" -DCMAKE_TOOLCHAIN_FILE="$top/cmake/toolchains/$triplet.cmake" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="${MAGCALD_CROSS_CXXFLAGS:--O2} -DNDEBUG" \
    -DMAGCALD_BUILD_TESTS=ON -DMAGCALD_BUILD_BENCH=OFF -DMAGCALD_WERROR=ON \
    -DCMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE=PRE_TEST "${compiler_cache_args[@]}" >/dev/null
cmake --build "$build" -j"$jobs" --target magcald_unit_tests
built=$SECONDS

binary=$build/tests/magcald_unit_tests
file -b "$binary" | grep -q "$( [ "$target" = aarch64 ] && echo 'ARM aarch64' || echo 'ARM, EABI5')" || {
    echo "tools/cross-test.sh: $binary is not an $target binary: $(file -b "$binary")" >&2; exit 1; }
# Tests that qemu-user cannot run faithfully, excluded by name and said so (they run natively
# in tools/test.sh; on a Pi they would pass or fail on their merits):
#  - the fork()ed child of this one hangs in qemu-user 7.2 before its first system call;
#  - the FIFO test's std::async thread hangs in qemu-user 7.2 as it is created (its last
#    system call is the rt_sigprocmask before the clone: qemu -strace);
#  - qemu-user answers the I2C_FUNCS ioctl, which it does not know, with ENOSYS where the
#    kernel says ENOTTY, and this test checks the kernel's errno.
emulator_limits=(
    FilesTest.FailureInUnwritableDirectoryLeavesOldFileIntact
    FilesTest.AFifoIsRefusedAtOnceNamingItsKind
    LinuxDevice.AFileThatIsNotAnI2cDeviceFailsTheFunctionsQuery
)
echo "tools/cross-test.sh: not run under $qemu (emulator limits, see the script): ${emulator_limits[*]}"
filter="-$(IFS=:; echo "${emulator_limits[*]}")"
# One qemu process for the whole suite (ctest would start one per test case).
log=$build/unit-tests-$target.log
status=0
timeout 1800 "$qemu" -L "/usr/$triplet" "$binary" --gtest_brief=1 --gtest_filter="$filter" >"$log" 2>&1 || status=$?
tail -n 5 "$log"
passed=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' "$log")
if [ "$status" -ne 0 ] || [ -z "$passed" ] || [ "$passed" -eq 0 ]; then
    grep -E '^\[  FAILED  \]' "$log" >&2 || true
    echo "tools/cross-test.sh: $target unit tests failed (exit $status; full log $log)" >&2
    exit 1
fi
echo "tools/cross-test.sh: $target: $passed unit tests passed under $qemu (build ${built} s, tests $((SECONDS - built)) s)"
