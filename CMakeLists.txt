# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.25)
# C for the vendored x-io Fusion (third_party/fusion/); magcald itself is C++.
project(magcald VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The layers are static libraries; position-independent so the LD_PRELOAD emulation
# (a shared library) can link the simulator and io layers too.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MAGCALD_WERROR "Treat compiler warnings as errors (on in CI and tools/test.sh; a user's compiler may differ)" OFF)
option(MAGCALD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MAGCALD_BUILD_TESTS "Build the test suite" ON)
option(MAGCALD_UNITY_BUILD "Compile the core and the CLI in unity units (off: a file at a time, as the mutation runs' own build does)" ON)
option(MAGCALD_BUILD_BENCH "Build benchmarks and the accuracy study" ON)
option(MAGCALD_FUZZ "Build the libFuzzer targets (tests/fuzz/; clang only, with ASan and UBSan; tools/fuzz.sh)" OFF)

include(GNUInstallDirs)

add_compile_options(-Wall -Wextra)
if(MAGCALD_WERROR)
  add_compile_options(-Werror)
endif()
# libstdc++'s precondition checks (a subscript past a vector's or a string_view's end, front()
# of an empty deque abort instead of reading what lies there): Fedora's default hardening. Every
# method of the daemon is reachable by any local user, so an abort (systemd restarts it) beats a
# quiet read past the end; the cost is a compare per subscript. The tests then see such a read
# in every build, not only under the sanitizers (which miss one inside an allocation's capacity).
add_compile_definitions(_GLIBCXX_ASSERTIONS)
# On 32-bit targets (armhf) glibc's readdir() fails with EOVERFLOW as soon as a directory
# cookie does not fit a 32-bit off_t, which ext4's hashed directories hand out under a 64-bit
# kernel (a Pi 4 or 5 running 32-bit Raspberry Pi OS, or qemu-arm): the stale-temp cleanup saw
# an empty directory. stat() has the same limit for inodes and sizes, and time_t ends in 2038.
# Our own calls take the 64-bit forms; no time_t or off_t crosses into the C libraries we link
# (sd-bus speaks uint64_t microseconds).
if(CMAKE_SIZEOF_VOID_P EQUAL 4)
  add_compile_definitions(_FILE_OFFSET_BITS=64 _TIME_BITS=64)
endif()
# Under the sanitizers the product's code (the layers under src/, third_party/fusion, the
# magcald binary, the LD_PRELOAD emulation: MAGCALD_PRODUCT_COMPILE_OPTIONS below) is
# instrumented, at the sanitizers' usual level (-O1, line tables for the stack traces,
# assertions on: Eigen's catch a size mismatch) whatever the build type. The test programs are
# not: their compile commands are then the normal build's own, so ccache compiles the test code
# once for both passes of tools/test.sh (docs/development.md, "Build and test time").
set(MAGCALD_SANITIZER_COMPILE_OPTIONS)
if(MAGCALD_SANITIZE)
  set(MAGCALD_SANITIZER_COMPILE_OPTIONS -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=all $<$<NOT:$<CONFIG:Debug>>:-O1> -g1 -UNDEBUG)
  add_link_options(-fsanitize=address,undefined)
endif()

if(MAGCALD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MAGCALD_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with -DCMAKE_CXX_COMPILER=clang++-14, or run tools/fuzz.sh")
  endif()
  # The vendored C (third_party/fusion) is instrumented too: its compiler must take the flags.
  if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MAGCALD_FUZZ needs clang for C as well, not ${CMAKE_C_COMPILER_ID}: "
                        "configure with -DCMAKE_C_COMPILER=clang-14, or run tools/fuzz.sh")
  endif()
  # Every layer is instrumented for coverage (fuzzer-no-link); only the fuzz binaries link
  # libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Debian's hardening (what dpkg-buildflags gives a package, and lintian's hardening-* checks
# look for) for the shipped code: the layers under src/ and the magcald binary, not the test
# programs. Off under the sanitizers and the fuzzers (they bring their own checks, and
# _FORTIFY_SOURCE's wrappers hide accesses from ASan).
option(MAGCALD_HARDENING "Build the daemon with stack protector, _FORTIFY_SOURCE=2, RELRO and BIND_NOW" ON)
set(MAGCALD_HARDENING_COMPILE_OPTIONS)
set(MAGCALD_HARDENING_LINK_OPTIONS)
if(MAGCALD_HARDENING AND NOT MAGCALD_SANITIZE AND NOT MAGCALD_FUZZ)
  set(MAGCALD_HARDENING_COMPILE_OPTIONS -fstack-protector-strong -fstack-clash-protection
      # Only where the code is optimised (glibc's checks need it); -U first, for a compiler
      # that defines it already.
      $<$<NOT:$<CONFIG:Debug>>:-U_FORTIFY_SOURCE> $<$<NOT:$<CONFIG:Debug>>:-D_FORTIFY_SOURCE=2>)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|i.86)$")
    list(APPEND MAGCALD_HARDENING_COMPILE_OPTIONS -fcf-protection)
  endif()
  set(MAGCALD_HARDENING_LINK_OPTIONS -Wl,-z,relro -Wl,-z,now)
endif()
# What the shipped code compiles with beyond the project's flags: hardened, or instrumented.
set(MAGCALD_PRODUCT_COMPILE_OPTIONS ${MAGCALD_HARDENING_COMPILE_OPTIONS} ${MAGCALD_SANITIZER_COMPILE_OPTIONS})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# One heap allocator for Eigen's dynamic matrices in every file: Eigen takes malloc as aligned
# except under AddressSanitizer, where it aligns by hand (a header before each block). The
# sanitizer build instruments the product's code and not the tests', so a VectorXd made in
# the core and freed in a test went to free() 16 bytes off. The hand-aligned form everywhere
# costs a few bytes a dynamic matrix.
set_property(TARGET Eigen3::Eigen APPEND PROPERTY INTERFACE_COMPILE_DEFINITIONS EIGEN_MALLOC_ALREADY_ALIGNED=0)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_library(I2C_LIBRARY NAMES i2c REQUIRED)
find_path(I2C_INCLUDE_DIR NAMES i2c/smbus.h REQUIRED)

# Third-party code built from source (third_party/*/README.md says where each came from).
add_subdirectory(third_party/fusion)
# One library per layer (src/CMakeLists.txt); their link dependencies are the allowed arrows.
add_subdirectory(src)

add_executable(magcald src/cli/main.cpp)
target_link_libraries(magcald PRIVATE magcald_cli)
target_compile_options(magcald PRIVATE ${MAGCALD_PRODUCT_COMPILE_OPTIONS})
target_link_options(magcald PRIVATE ${MAGCALD_HARDENING_LINK_OPTIONS})
install(TARGETS magcald RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The World Magnetic Model coefficients that `magcald field` reads (NOAA, public domain).
install(FILES data/wmm/WMM2025.COF DESTINATION ${CMAKE_INSTALL_DATADIR}/magcald)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/systemd/CMakeLists.txt)
  add_subdirectory(systemd)
endif()

# The man pages (scdoc) and the bash completion.
add_subdirectory(docs/man)
add_subdirectory(packaging/completion)
# /usr/share/doc/magcald (copyright, changelog) and the lintian overrides.
add_subdirectory(packaging/debian)

include(cmake/packaging.cmake)

if(MAGCALD_BUILD_TESTS)
  enable_testing()
endif()
# The LD_PRELOAD emulation of /dev/i2c-N over the simulator: runs the shipped binary's real
# Linux I2C backend without hardware (tests, demos).
add_subdirectory(tools/i2c-sim-preload)
if(MAGCALD_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# The fuzz targets, and their corpus replay in the normal test suite.
if(MAGCALD_BUILD_TESTS OR MAGCALD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# The benchmarks and studies are programs a person runs, not tests, and not part of "all": a
# build for the tests or for an install (on a Raspberry Pi, say) does not wait for them.
# `cmake --build build --target magcald_benchmarks` builds them all (CI does, with -Werror);
# bench/*.sh build the ones they run.
if(MAGCALD_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench EXCLUDE_FROM_ALL)
endif()
