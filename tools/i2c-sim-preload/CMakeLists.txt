# LD_PRELOAD library emulating /dev/i2c-N with the simulated HMC5883L (see i2c_sim_preload.cpp).
# Added from the top-level CMakeLists.txt with add_subdirectory(tools/i2c-sim-preload).
#
# It links the io layer (the demo simulator and its control file) and, through it, the
# simulator; the layers are position-independent static libraries built with the project's
# flags, so under MAGCALD_SANITIZE=ON it is instrumented like the shipped code. The layers'
# symbols are not exported (--exclude-libs): only the interposed C functions are, so the C++
# inside never interposes on the same code linked into the program it is loaded into.
add_library(magcald_i2c_sim_preload SHARED i2c_sim_preload.cpp)
target_compile_options(magcald_i2c_sim_preload PRIVATE ${MAGCALD_SANITIZER_COMPILE_OPTIONS})
target_link_libraries(magcald_i2c_sim_preload PRIVATE magcald_io ${CMAKE_DL_LIBS} -Wl,--exclude-libs,ALL)

if(MAGCALD_BUILD_TESTS)
  find_package(GTest REQUIRED)
  # The real LinuxDevice (libi2c, ioctl) and the real driver against the emulated bus. These
  # tests only run under LD_PRELOAD: without the library /dev/i2c-<bus> does not exist and they
  # fail, they never skip.
  set(MAGCALD_PRELOAD_TEST_BUS 77)
  set(MAGCALD_PRELOAD_CONTROL ${CMAKE_CURRENT_BINARY_DIR}/preload_control.txt)
  add_executable(magcald_i2c_preload_tests test_i2c_sim_preload.cpp)
  target_link_libraries(magcald_i2c_preload_tests PRIVATE magcald_chip magcald_i2c_linux GTest::gmock_main)
  add_dependencies(magcald_i2c_preload_tests magcald_i2c_sim_preload)

  # Under ASan the sanitizer runtime is a dependency of the preload library, not the first
  # library loaded; verify_asan_link_order=0 lets it start anyway.
  set(MAGCALD_PRELOAD_ENV
    "LD_PRELOAD=$<TARGET_FILE:magcald_i2c_sim_preload>"
    "MAGCALD_PRELOAD_I2C_BUS=${MAGCALD_PRELOAD_TEST_BUS}"
    "MAGCALD_SIM_SEED=5"
    "MAGCALD_SIM_CONTROL=${MAGCALD_PRELOAD_CONTROL}"
    "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0")
  add_test(NAME i2c_sim_preload.linux_device_and_driver
           COMMAND magcald_i2c_preload_tests --gtest_filter=-PreloadGy87*)
  set_tests_properties(i2c_sim_preload.linux_device_and_driver PROPERTIES
    ENVIRONMENT "${MAGCALD_PRELOAD_ENV};MAGCALD_PRELOAD_TEST_BUS=${MAGCALD_PRELOAD_TEST_BUS}")
  # The same emulation carrying a GY-87 (MAGCALD_SIM_BOARD): the MPU6050 at 0x68, the HMC5883L
  # behind its bypass. No control file: the process's board is steered through its registers.
  add_test(NAME i2c_sim_preload.gy87_bypass
           COMMAND magcald_i2c_preload_tests --gtest_filter=PreloadGy87*)
  set_tests_properties(i2c_sim_preload.gy87_bypass PROPERTIES ENVIRONMENT
    "${MAGCALD_PRELOAD_ENV};MAGCALD_PRELOAD_TEST_BUS=${MAGCALD_PRELOAD_TEST_BUS};MAGCALD_SIM_CONTROL=;MAGCALD_SIM_BOARD=gy87")

  # The shipped binary, unmodified, on the emulated bus.
  if(TARGET magcald)
    add_test(NAME i2c_sim_preload.magcald_selftest
             COMMAND magcald selftest --device /dev/i2c-${MAGCALD_PRELOAD_TEST_BUS})
    set_tests_properties(i2c_sim_preload.magcald_selftest PROPERTIES
      ENVIRONMENT "${MAGCALD_PRELOAD_ENV};MAGCALD_SIM_CONTROL=" DEPENDS i2c_sim_preload.linux_device_and_driver)
  endif()
endif()
