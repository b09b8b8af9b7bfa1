cmake_minimum_required(VERSION 3.25)
project(magcald VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MAGCALD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MAGCALD_BUILD_TESTS "Build the test suite" ON)
option(MAGCALD_BUILD_BENCH "Build benchmarks and the accuracy study" ON)

include(GNUInstallDirs)

add_compile_options(-Wall -Wextra -Werror)
if(MAGCALD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_library(I2C_LIBRARY NAMES i2c REQUIRED)
find_path(I2C_INCLUDE_DIR NAMES i2c/smbus.h REQUIRED)

# One library holds everything; the binary and the tests link it. Sources are
# listed per layer (see README "Layout"): core -> i2c -> chip -> sim -> service -> cli.
file(GLOB MAGCALD_SOURCES CONFIGURE_DEPENDS
  src/core/*.cpp src/io/*.cpp src/i2c/*.cpp src/chip/*.cpp src/chip/*/*.cpp src/sim/*.cpp
  src/service/*.cpp src/cli/*.cpp)
list(FILTER MAGCALD_SOURCES EXCLUDE REGEX ".*/src/cli/main\\.cpp$")

add_library(magcald_lib STATIC ${MAGCALD_SOURCES})
target_include_directories(magcald_lib PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${I2C_INCLUDE_DIR})
target_link_libraries(magcald_lib PUBLIC
  Eigen3::Eigen PkgConfig::SYSTEMD PkgConfig::INIH fmt::fmt CLI11::CLI11 ${I2C_LIBRARY})
target_compile_definitions(magcald_lib PUBLIC
  MAGCALD_VERSION="${PROJECT_VERSION}"
  MAGCALD_SYSCONFDIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}"
  MAGCALD_LOCALSTATEDIR="${CMAKE_INSTALL_FULL_LOCALSTATEDIR}")

add_executable(magcald src/cli/main.cpp)
target_link_libraries(magcald PRIVATE magcald_lib)
install(TARGETS magcald RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/systemd/CMakeLists.txt)
  add_subdirectory(systemd)
endif()

if(MAGCALD_BUILD_TESTS)
  enable_testing()
endif()
# The LD_PRELOAD emulation of /dev/i2c-N over the simulator: runs the shipped binary's real
# Linux I2C backend without hardware (tests, demos).
add_subdirectory(tools/i2c-sim-preload)
if(MAGCALD_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(MAGCALD_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
