# Fuzz targets: one LLVMFuzzerTestOneInput per parser or validator the outside world feeds,
# each with a seed corpus in the folder of its name.
#  - MAGCALD_FUZZ (clang only; tools/fuzz.sh): libFuzzer binaries magcald_fuzz_<target>, with
#    the whole project built under -fsanitize=fuzzer-no-link,address,undefined.
#  - MAGCALD_BUILD_TESTS (any compiler): magcald_fuzz_replay_<target>, the same function fed each
#    corpus file once by replay_main.cpp, run by ctest: the seeds and every input that once found
#    a bug stay in the normal suite.
set(MAGCALD_FUZZ_TARGETS sample_csv calibration_file config dbus_arguments wmm utf8_text)
# What each target exercises (the layer it needs).
set(MAGCALD_FUZZ_LIBS_sample_csv magcald_core)
set(MAGCALD_FUZZ_LIBS_calibration_file magcald_core)
set(MAGCALD_FUZZ_LIBS_config magcald_service)
set(MAGCALD_FUZZ_LIBS_dbus_arguments magcald_service)
set(MAGCALD_FUZZ_LIBS_wmm magcald_core)
set(MAGCALD_FUZZ_LIBS_utf8_text magcald_core)

foreach(target IN LISTS MAGCALD_FUZZ_TARGETS)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  if(MAGCALD_FUZZ)
    add_executable(magcald_fuzz_${target} ${source})
    target_link_libraries(magcald_fuzz_${target} PRIVATE ${MAGCALD_FUZZ_LIBS_${target}})
    target_link_options(magcald_fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
  if(MAGCALD_BUILD_TESTS)
    add_executable(magcald_fuzz_replay_${target} ${source} replay_main.cpp)
    target_link_libraries(magcald_fuzz_replay_${target} PRIVATE ${MAGCALD_FUZZ_LIBS_${target}})
    add_test(NAME fuzz_corpus.${target}
             COMMAND magcald_fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target})
  endif()
endforeach()
