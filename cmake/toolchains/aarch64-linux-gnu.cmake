# Cross-compiling for 64-bit Raspberry Pi OS (arm64) with Debian's multiarch toolchain:
# g++-aarch64-linux-gnu and the :arm64 -dev packages (tools/cross-deps.sh installs them).
#   cmake -S . -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake
set(MAGCALD_CROSS_TRIPLET aarch64-linux-gnu)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(MAGCALD_DEB_ARCHITECTURE arm64)
set(MAGCALD_QEMU qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
