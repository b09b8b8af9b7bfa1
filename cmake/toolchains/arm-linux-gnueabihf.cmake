# Cross-compiling for 32-bit Raspberry Pi OS (armhf) with Debian's multiarch toolchain:
# g++-arm-linux-gnueabihf and the :armhf -dev packages (tools/cross-deps.sh installs them).
# Debian's armhf is ARMv7 + VFPv3-D16 (Pi 2 and later); Raspberry Pi OS's own armhf also runs
# on the ARMv6 Pi Zero/1, which this compiler's default code does not.
#   cmake -S . -B build-armhf -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/arm-linux-gnueabihf.cmake
set(MAGCALD_CROSS_TRIPLET arm-linux-gnueabihf)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(MAGCALD_DEB_ARCHITECTURE armhf)
set(MAGCALD_QEMU qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
# g++ notes "parameter passing for argument of type ... changed in GCC 7.1" on every
# std::vector instantiation here: an ABI note about code built with GCC < 7.1, none of which
# is linked in; silenced so real warnings stand out.
set(CMAKE_CXX_FLAGS_INIT "-Wno-psabi")
