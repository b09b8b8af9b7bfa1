find_package(GTest REQUIRED)
include(GoogleTest)

# magcald_test_build_settings(<target>): how a test executable compiles (docs/development.md,
# "Build and test time").
#  - As unity units of sixteen files: gtest, gmock and Eigen are parsed, and their templates
#    instantiated, once a unit instead of once a file, which was most of the tests' compile
#    (the sources keep their helpers apart to allow it: shared ones live in the *_support.hpp
#    and the harness headers). Sixteen, not eight: the three test programs' compile went from
#    164 to 117 s of CPU (the unit tests from 10 units to 6).
#  - At -O1 in every optimised build type: the layers they test keep the build type's level
#    (-O3 as packaged); the test code's own optimisation level tests nothing, and -O3 cost a
#    third more of its compile.
#  - Under MAGCALD_SANITIZE the test code itself is not instrumented: the layers it links and
#    the magcald binary it runs are (MAGCALD_PRODUCT_COMPILE_OPTIONS), and they are what the
#    sanitizers are there to check. The instrumented gtest macros were more than half of the
#    sanitizer pass's compile. The test code's compile commands are the normal build's, so
#    tools/test.sh's two builds share its objects through ccache; what a test must know of
#    the build is asked at run time (test_paths::daemon_is_sanitized()).
function(magcald_test_build_settings target)
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 16)
  target_compile_options(${target} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
endfunction()

# The source and build tree's paths the tests need, in one generated file the three test
# programs link (why not -D flags: test_paths.hpp). The magcald target may be defined after
# this file is read: file(GENERATE) resolves it when the build system is written.
if(MAGCALD_SANITIZE)
  set(MAGCALD_SANITIZE_CXX true)
else()
  set(MAGCALD_SANITIZE_CXX false)
endif()
configure_file(test_paths.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/test_paths.cpp.genex @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/test_paths.cpp INPUT ${CMAKE_CURRENT_BINARY_DIR}/test_paths.cpp.genex)
add_library(magcald_test_paths STATIC ${CMAKE_CURRENT_BINARY_DIR}/test_paths.cpp)
target_include_directories(magcald_test_paths PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# Unit tests: pure logic, the driver against the GoogleMock bus, the simulator.
file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS unit/*.cpp)
add_executable(magcald_unit_tests ${UNIT_TEST_SOURCES})
target_include_directories(magcald_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magcald_unit_tests PRIVATE magcald_cli magcald_i2c_linux magcald_test_paths GTest::gmock_main)
if(MAGCALD_SANITIZE)
  # Under ASan a process takes some 170 ms to start (its shadow memory: 80 MB) where the whole
  # unit suite runs in 24 s: one process a case, as in the normal pass, spent 150 s of the
  # sanitizer pass's CPU starting 880 processes. So this pass runs them in shards, with
  # gtest's own sharding (GTEST_TOTAL_SHARDS / GTEST_SHARD_INDEX: each case runs in exactly
  # one shard), and a failing shard's output names the case.
  set(MAGCALD_UNIT_SHARDS 24)
  math(EXPR last_shard "${MAGCALD_UNIT_SHARDS} - 1")
  foreach(shard RANGE ${last_shard})
    set(name magcald_unit_tests.shard_${shard}_of_${MAGCALD_UNIT_SHARDS})
    add_test(NAME ${name} COMMAND magcald_unit_tests)
    set_tests_properties(${name} PROPERTIES TIMEOUT 300
      ENVIRONMENT "GTEST_TOTAL_SHARDS=${MAGCALD_UNIT_SHARDS};GTEST_SHARD_INDEX=${shard}")
  endforeach()
else()
  gtest_discover_tests(magcald_unit_tests DISCOVERY_TIMEOUT 60)
endif()
magcald_test_build_settings(magcald_unit_tests)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()

# The layering: each layer's link check needs only the libraries its arrows allow, and an
# include across a missing arrow does not compile (tools/check-layers.sh).
add_test(NAME layers.link_and_include_only_along_the_arrows
         COMMAND ${PROJECT_SOURCE_DIR}/tools/check-layers.sh ${PROJECT_BINARY_DIR} ${CMAKE_CXX_COMPILER})
