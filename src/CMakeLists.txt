# SPDX-License-Identifier: GPL-3.0-or-later
# The layers, one static library each. A layer's link dependencies are exactly the arrows
# docs/development.md's "Layout" shows; the build enforces them twice:
#  - includes: a layer's public include directory is a "view" (build/layers/<layer>/) holding
#    only its own headers, so a layer sees the headers of itself and of what it links, and an
#    #include of any other layer's header fails to compile;
#  - symbols: magcald_layer_check_<layer> links all of a layer's objects (whole archive) with
#    only its declared dependencies, so a call into a layer it may not use fails to link.
#
#   core       pure logic              -> Eigen, fmt (libfmt, as every layer above),
#                                         x-io Fusion (third_party/fusion, static, C)
#   sys        POSIX edges: fds, clocks -> core
#   i2c        the abstract I2C device -> core
#   i2c_linux  /dev/i2c-N via libi2c    -> i2c, sys, libi2c
#   chip       chip drivers            -> core, i2c
#   sim        the simulated chips     -> core, i2c
#   io         files, device opening   -> core, sys, sim, i2c_linux
#   service    the daemon              -> core, sys, chip, io, libsystemd
#   cli        the front ends          -> everything above, CLI11

# The shipped code is hardened (MAGCALD_HARDENING, the top CMakeLists.txt), or instrumented
# under MAGCALD_SANITIZE: every layer below; the test programs are neither.
add_compile_options(${MAGCALD_PRODUCT_COMPILE_OPTIONS})

set(MAGCALD_LAYER_VIEWS ${PROJECT_BINARY_DIR}/layers)

# magcald_view(<layer> <header>...): the include view of a layer; headers are paths under
# include/ (a whole folder, or single files when two layers share one folder).
function(magcald_view layer)
  set(view ${MAGCALD_LAYER_VIEWS}/${layer})
  foreach(path IN LISTS ARGN)
    get_filename_component(parent ${view}/${path} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/${path} ${view}/${path} SYMBOLIC)
  endforeach()
endfunction()

# magcald_layer(<layer> SOURCES <glob>... [PUBLIC <dep>...] [PRIVATE <dep>...] VIEW <path>...)
function(magcald_layer layer)
  cmake_parse_arguments(L "" "" "SOURCES;PUBLIC;PRIVATE;VIEW" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${L_SOURCES})
  list(FILTER sources EXCLUDE REGEX ".*/src/cli/main\\.cpp$")
  add_library(magcald_${layer} STATIC ${sources})
  magcald_view(${layer} ${L_VIEW})
  target_include_directories(magcald_${layer} PUBLIC ${MAGCALD_LAYER_VIEWS}/${layer})
  target_link_libraries(magcald_${layer} PUBLIC ${L_PUBLIC} PRIVATE ${L_PRIVATE})
  # The link check: every object of the layer, and nothing it does not declare.
  add_executable(magcald_layer_check_${layer} ${PROJECT_SOURCE_DIR}/tools/layer_check_main.cpp)
  target_link_libraries(magcald_layer_check_${layer} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,magcald_${layer}>")
endfunction()

magcald_layer(core SOURCES core/*.cpp
  PUBLIC Eigen3::Eigen PRIVATE fmt::fmt magcald_third_party_fusion VIEW magcald/core)
# libfmt, not fmt's header-only form: compiled in, fmt's formatter (float to text, the
# replacement-field parser) was compiled again in every unit of the core, a fifth of the
# biggest unit's compile under the sanitizers (64 s against 50.5 s).
# Compiled in units of six files: Eigen's solvers (SVD, LDLT, the dense products) are parsed
# and instantiated once a unit instead of once a file, which was most of the core's compile.
set_target_properties(magcald_core PROPERTIES UNITY_BUILD ${MAGCALD_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 6)

magcald_layer(sys SOURCES sys/*.cpp PUBLIC magcald_core VIEW magcald/sys)

# The abstract device is header-only: an interface library with its own view.
add_library(magcald_i2c INTERFACE)
magcald_view(i2c magcald/i2c/device.hpp)
target_include_directories(magcald_i2c INTERFACE ${MAGCALD_LAYER_VIEWS}/i2c)
target_link_libraries(magcald_i2c INTERFACE magcald_core)

magcald_layer(i2c_linux SOURCES i2c/*.cpp
  PUBLIC magcald_i2c magcald_sys PRIVATE fmt::fmt ${I2C_LIBRARY} VIEW magcald/i2c/linux_device.hpp)
target_include_directories(magcald_i2c_linux PRIVATE ${I2C_INCLUDE_DIR})

magcald_layer(chip SOURCES chip/*.cpp PUBLIC magcald_core magcald_i2c PRIVATE fmt::fmt VIEW magcald/chip)

magcald_layer(sim SOURCES sim/*.cpp PUBLIC magcald_core magcald_i2c VIEW magcald/sim)

magcald_layer(io SOURCES io/*.cpp
  PUBLIC magcald_core magcald_sys magcald_sim PRIVATE magcald_i2c_linux fmt::fmt VIEW magcald/io)
# Where the World Magnetic Model file is installed (a flag: the same in every clone), and the
# source tree's copy for a binary run from its build tree (a generated file: why, in its .in).
target_compile_definitions(magcald_io PUBLIC MAGCALD_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}")
configure_file(io/source_tree_paths.cpp.in ${PROJECT_BINARY_DIR}/generated/source_tree_paths.cpp @ONLY)
target_sources(magcald_io PRIVATE ${PROJECT_BINARY_DIR}/generated/source_tree_paths.cpp)

# The unit's StateDirectory=magcald is /var/lib/magcald whatever the install prefix, so the
# daemon's calibration lives there by default (a /usr/local build too: CLI and daemon agree).
set(MAGCALD_STATE_DIR "/var/lib/magcald" CACHE PATH "Where the daemon keeps its calibration (systemd's StateDirectory)")
magcald_layer(service SOURCES service/*.cpp
  PUBLIC magcald_core magcald_sys magcald_chip magcald_io PkgConfig::SYSTEMD fmt::fmt VIEW magcald/service)
target_compile_definitions(magcald_service PUBLIC
  MAGCALD_SYSCONFDIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}"
  MAGCALD_STATE_DIR="${MAGCALD_STATE_DIR}")

magcald_layer(cli SOURCES cli/*.cpp
  PUBLIC magcald_service magcald_io magcald_chip magcald_sim magcald_core magcald_sys CLI11::CLI11 fmt::fmt
  VIEW magcald/cli)
target_compile_definitions(magcald_cli PRIVATE MAGCALD_VERSION="${PROJECT_VERSION}")
# Compiled as two units: CLI11 is header-only and costs about 5 s of compile in every unit that
# includes it (10 s under the sanitizers: its validators are objects each unit builds). So the
# files that define the command line (they include CLI11) are one unit, and the calibration
# procedure's files, which never see CLI11, the other: one unit per core of a 2-core machine.
set(MAGCALD_CLI_WITHOUT_CLI11 calibrate_dbus calibrate_procedure calibrate_report calibrate_source
    calibrate_terminal daemon_properties status_report)
get_target_property(cli_sources magcald_cli SOURCES)
foreach(source IN LISTS cli_sources)
  get_filename_component(name ${source} NAME_WE)
  if(name IN_LIST MAGCALD_CLI_WITHOUT_CLI11)
    set_source_files_properties(${source} PROPERTIES UNITY_GROUP procedure)
  else()
    set_source_files_properties(${source} PROPERTIES UNITY_GROUP command_line)
  endif()
endforeach()
set_target_properties(magcald_cli PROPERTIES UNITY_BUILD ${MAGCALD_UNITY_BUILD} UNITY_BUILD_MODE GROUP)
