# Tests that run the real magcald binary (and, below, a real dbus-daemon).

# Command-line tests: the real binary on real files.
file(GLOB CLI_TEST_SOURCES CONFIGURE_DEPENDS test_cli_*.cpp)
if(CLI_TEST_SOURCES)
  add_executable(magcald_cli_tests ${CLI_TEST_SOURCES})
  target_include_directories(magcald_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(magcald_cli_tests PRIVATE magcald_lib GTest::gmock_main)
  target_compile_definitions(magcald_cli_tests PRIVATE
    MAGCALD_BINARY="$<TARGET_FILE:magcald>"
    MAGCALD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data")
  add_dependencies(magcald_cli_tests magcald)
  gtest_discover_tests(magcald_cli_tests DISCOVERY_TIMEOUT 60)
endif()
