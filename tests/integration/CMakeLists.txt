# Tests that run the real magcald binary (and, below, a real dbus-daemon).

# Command-line tests: the real binary on real files.
file(GLOB CLI_TEST_SOURCES CONFIGURE_DEPENDS test_cli_*.cpp)
if(CLI_TEST_SOURCES)
  add_executable(magcald_cli_tests ${CLI_TEST_SOURCES} hermetic_config.cpp)
  target_include_directories(magcald_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(magcald_cli_tests PRIVATE magcald_cli magcald_test_paths GTest::gmock_main)
  target_compile_definitions(magcald_cli_tests PRIVATE MAGCALD_VERSION="${PROJECT_VERSION}")
  add_dependencies(magcald_cli_tests magcald)
  gtest_discover_tests(magcald_cli_tests DISCOVERY_TIMEOUT 60)
  magcald_test_build_settings(magcald_cli_tests)
endif()

# ---------------------------------------------------------------------------------------
# D-Bus tests (owner: daemon): a private dbus-daemon with dbus-test.conf (the installed
# policy, included from systemd/), the real `magcald run --device sim` on it, busctl and an
# sd-bus client. Needs dbus-daemon, busctl and setpriv; runs as root (CI does) so that the
# "nobody is denied" tests can switch user. ctest label: dbus.
file(GLOB DBUS_TEST_SOURCES CONFIGURE_DEPENDS test_dbus_*.cpp)
if(DBUS_TEST_SOURCES)
  add_executable(magcald_dbus_tests ${DBUS_TEST_SOURCES} dbus_harness.cpp raw_dbus_client.cpp hermetic_config.cpp)
  target_include_directories(magcald_dbus_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(magcald_dbus_tests PRIVATE magcald_cli magcald_test_paths GTest::gmock_main)
  add_dependencies(magcald_dbus_tests magcald)
  # The LD_PRELOAD i2c-dev emulation (tools/i2c-sim-preload), when the build has it: the
  # shipped binary on /dev/i2c-N. Known only at generate time (it may be added after us); its
  # path is test_paths::i2c_sim_preload().
  target_compile_definitions(magcald_dbus_tests PRIVATE
    MAGCALD_HAVE_I2C_SIM_PRELOAD=$<TARGET_EXISTS:magcald_i2c_sim_preload>)
  if(TARGET magcald_i2c_sim_preload)
    add_dependencies(magcald_dbus_tests magcald_i2c_sim_preload)
  endif()
  # The interface XML the tests compare with the live introspection.
  if(TARGET magcald_interface_xml)
    add_dependencies(magcald_dbus_tests magcald_interface_xml)
  endif()
  gtest_discover_tests(magcald_dbus_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS dbus TIMEOUT 60)
  magcald_test_build_settings(magcald_dbus_tests)
endif()

# ---------------------------------------------------------------------------------------
# The man pages and the bash completion against the real binary (shell, a few seconds):
# every subcommand, option and config key the binary accepts is in docs/man/*.scd (and the
# config keys in conf/magcald.conf); the completion offers exactly the options and values
# the binary takes.
add_test(NAME docs.man_pages_mention_every_option_and_config_key
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-man-pages.sh $<TARGET_FILE:magcald> ${PROJECT_SOURCE_DIR})
add_test(NAME packaging.bash_completion_offers_what_the_binary_takes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-bash-completion.sh $<TARGET_FILE:magcald>
                 ${PROJECT_SOURCE_DIR}/packaging/completion/magcald)
set_tests_properties(docs.man_pages_mention_every_option_and_config_key
                     packaging.bash_completion_offers_what_the_binary_takes PROPERTIES TIMEOUT 120)
