find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests: pure logic, the driver against the GoogleMock bus, the simulator.
file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS unit/*.cpp)
add_executable(magcald_unit_tests ${UNIT_TEST_SOURCES})
target_include_directories(magcald_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magcald_unit_tests PRIVATE magcald_lib GTest::gmock_main)
target_compile_definitions(magcald_unit_tests PRIVATE
  MAGCALD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(magcald_unit_tests DISCOVERY_TIMEOUT 60)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
