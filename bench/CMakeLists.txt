# The accuracy study (a seeded Monte-Carlo over simulated sensors) and, when Google Benchmark
# is installed, a micro-benchmark of the fits.
add_executable(magcald_accuracy_study accuracy_study.cpp)
target_link_libraries(magcald_accuracy_study PRIVATE magcald_lib)

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(magcald_fit_benchmark fit_benchmark.cpp)
  target_link_libraries(magcald_fit_benchmark PRIVATE magcald_lib benchmark::benchmark)
else()
  message(STATUS "Google Benchmark not found: magcald_fit_benchmark is not built")
endif()

# ---------------------------------------------------------------------------------------
# Daemon benchmark client (owner: daemon): GetSample round-trip latency through sd-bus,
# driven by bench/daemon_bench.sh (a script, not a test).
add_executable(magcald_getsample_latency getsample_latency.cpp)
target_link_libraries(magcald_getsample_latency PRIVATE magcald_lib)

# The calibration benchmark (owner: fits): every method and protocol on simulated sensors at
# three inclinations, and the real recordings read at run time (a program, not a test).
find_package(Threads REQUIRED)
add_executable(magcald_calibration_benchmark calibration_benchmark.cpp)
target_link_libraries(magcald_calibration_benchmark PRIVATE magcald_lib Threads::Threads)
