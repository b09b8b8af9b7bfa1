#!/usr/bin/env bash
# Builds the Release Debian package: tools/package.sh [amd64|arm64|armhf] [BUILD_DIR]
# Prints the path of the .deb. amd64 is the machine's own compiler; arm64 and armhf cross-
# compile with cmake/toolchains/ (tools/cross-deps.sh installs the compilers and libraries).
# Warnings are errors here, as in tools/test.sh (-DMAGCALD_WERROR=OFF in MAGCALD_CMAKE_ARGS
# to build anyway); a user's plain `cmake -DCMAKE_BUILD_TYPE=Release` does not set it.
# The man pages are required here (scdoc, from tools/deps.sh): a package must have them.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
arch=${1:-amd64}
case $arch in
    amd64) toolchain=() ;;
    arm64) toolchain=(-DCMAKE_TOOLCHAIN_FILE="$top/cmake/toolchains/aarch64-linux-gnu.cmake") ;;
    armhf) toolchain=(-DCMAKE_TOOLCHAIN_FILE="$top/cmake/toolchains/arm-linux-gnueabihf.cmake") ;;
    *) echo "tools/package.sh: unknown architecture '$arch' (amd64, arm64 or armhf)" >&2; exit 2 ;;
esac
build=${2:-$top/build-package-$arch}
jobs=${JOBS:-$(nproc 2>/dev/null || echo 2)}

# The prefix is compiled in (config, WMM file): a package must be configured for /usr.
# shellcheck disable=SC2086  # MAGCALD_CMAKE_ARGS is a list of words
cmake -S "$top" -B "$build" "${toolchain[@]}" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr \
    -DMAGCALD_BUILD_TESTS=OFF -DMAGCALD_BUILD_BENCH=OFF -DMAGCALD_WERROR=ON -DMAGCALD_REQUIRE_MAN_PAGES=ON -DCMAKE_SKIP_INSTALL_ALL_DEPENDENCY=ON ${MAGCALD_CMAKE_ARGS:-} >/dev/null
cmake --build "$build" -j"$jobs" --target magcald magcald_interface_xml magcald_man_pages magcald_changelog
rm -f "$build"/magcald_*.deb
(cd "$build" && cpack -G DEB >/dev/null)
deb=$(ls "$build"/magcald_*.deb)
echo "$deb"
