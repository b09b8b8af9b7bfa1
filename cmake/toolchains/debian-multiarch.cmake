# The common part of the cross toolchain files: Debian multiarch, where the target's
# libraries live in /usr/lib/<triplet> and its headers in /usr/include/<triplet> on the build
# machine itself (no separate sysroot), and /usr/<triplet> holds the target's libc for qemu.
# Set MAGCALD_CROSS_TRIPLET, CMAKE_SYSTEM_PROCESSOR, MAGCALD_DEB_ARCHITECTURE, MAGCALD_QEMU first.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${MAGCALD_CROSS_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${MAGCALD_CROSS_TRIPLET}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${MAGCALD_CROSS_TRIPLET})

# Target libraries only from the multiarch directories; programs (pkg-config, the
# compilers) from the build machine. Header-only Eigen and CLI11 are architecture-independent,
# so the build machine's /usr/include and /usr/share cmake configs serve.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${MAGCALD_CROSS_TRIPLET}/pkgconfig:/usr/share/pkgconfig")

# Programs built here that the build runs (the interface XML comes from `magcald introspect`)
# and the tests (gtest_discover_tests lists them, ctest runs them) go through qemu-user.
set(CMAKE_CROSSCOMPILING_EMULATOR ${MAGCALD_QEMU} -L /usr/${MAGCALD_CROSS_TRIPLET})

# cmake/packaging.cmake names the package's architecture from MAGCALD_DEB_ARCHITECTURE
# (dpkg --print-architecture would say the build machine's).
