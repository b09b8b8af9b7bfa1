# The accuracy study (a seeded Monte-Carlo over simulated sensors) and, when Google Benchmark
# is installed, micro-benchmarks of the fits and of the World Magnetic Model.
add_executable(magcald_accuracy_study accuracy_study.cpp)
target_link_libraries(magcald_accuracy_study PRIVATE magcald_cli)

# The estimate study: the expected heading error against the true one over sloppy simulated
# calibration runs (a program, not a test).
add_executable(magcald_estimate_study estimate_study.cpp)
target_link_libraries(magcald_estimate_study PRIVATE magcald_cli)

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(magcald_fit_benchmark fit_benchmark.cpp)
  target_link_libraries(magcald_fit_benchmark PRIVATE magcald_cli benchmark::benchmark)
  add_executable(magcald_wmm_benchmark wmm_benchmark.cpp)
  target_link_libraries(magcald_wmm_benchmark PRIVATE magcald_cli benchmark::benchmark)
else()
  message(STATUS "Google Benchmark not found: magcald_fit_benchmark and magcald_wmm_benchmark are not built")
endif()

# ---------------------------------------------------------------------------------------
# Daemon benchmark client (owner: daemon): GetSample round-trip latency through sd-bus,
# driven by bench/daemon_bench.sh (a script, not a test).
add_executable(magcald_getsample_latency getsample_latency.cpp)
target_link_libraries(magcald_getsample_latency PRIVATE magcald_cli)

# The calibration benchmark (owner: fits): every method and protocol on simulated sensors at
# three inclinations, and the real recordings read at run time (a program, not a test).
find_package(Threads REQUIRED)
add_executable(magcald_calibration_benchmark calibration_benchmark.cpp)
target_link_libraries(magcald_calibration_benchmark PRIVATE magcald_cli Threads::Threads)

# The tilt benchmark: the tilt-compensated heading with a brick-calibrated magnetometer and a
# six-position-calibrated accelerometer on simulated sensors, and the per-sample path's cost
# (a program, not a test).
add_executable(magcald_tilt_benchmark tilt_benchmark.cpp)
target_link_libraries(magcald_tilt_benchmark PRIVATE magcald_cli Threads::Threads)

# The soak's load generator (bench/soak.sh drives it; a program, not a test).
add_executable(magcald_soak_client soak_client.cpp)
target_link_libraries(magcald_soak_client PRIVATE magcald_service)

# The cost at the floor (bench/floor.sh): the per-sample path stage by stage, and the bare
# sd-event timer loop on the same bus that the daemon's CPU time and RSS are compared with.
# The loop links libsystemd only: no project code, so what it costs is the floor.
if(benchmark_FOUND)
  add_executable(magcald_sample_path_benchmark sample_path_benchmark.cpp)
  target_link_libraries(magcald_sample_path_benchmark PRIVATE magcald_chip magcald_core benchmark::benchmark)
endif()
add_executable(magcald_bare_loop bare_loop.cpp)
target_link_libraries(magcald_bare_loop PRIVATE PkgConfig::SYSTEMD)
# The same loop with the C++ runtime a C++ daemon cannot avoid (its RSS is the stack's floor).
add_executable(magcald_bare_loop_cxx bare_loop.cpp)
target_compile_definitions(magcald_bare_loop_cxx PRIVATE MAGCALD_BARE_LOOP_CXX_RUNTIME)
target_link_libraries(magcald_bare_loop_cxx PRIVATE PkgConfig::SYSTEMD)

# The fusion benchmark: accelerometer-only tilt, x-io Fusion (the vendored library, called
# directly) and magcald's attitude filter side by side on the simulated motion scenarios (a
# program, not a test).
add_executable(magcald_fusion_benchmark fusion_benchmark.cpp)
target_link_libraries(magcald_fusion_benchmark PRIVATE magcald_core magcald_sim magcald_third_party_fusion)

# What the in-process simulator costs the daemon per tick on sim:gy87 (bench/gyro_floor.sh
# reports the daemon's CPU with and without it; a program, not a test).
add_executable(magcald_sim_tick_cost sim_tick_cost.cpp)
target_link_libraries(magcald_sim_tick_cost PRIVATE magcald_service)

# How long a person's free rotation takes with and without the map's named turn (a program,
# not a test: docs/calibration.md, "Calibrating").
add_executable(magcald_free_rotation_guidance free_rotation_guidance.cpp)
target_link_libraries(magcald_free_rotation_guidance PRIVATE magcald_cli)

# The NMEA output's CPU a sentence against a bare sendto() (a program, not a test; docs/integrations.md).
if(benchmark_FOUND)
  add_executable(magcald_nmea_benchmark nmea_benchmark.cpp)
  target_link_libraries(magcald_nmea_benchmark PRIVATE magcald_service benchmark::benchmark)
endif()

# Every program above, for `cmake --build build --target magcald_benchmarks` (this folder is
# left out of "all": the top CMakeLists.txt says why).
get_property(magcald_bench_targets DIRECTORY PROPERTY BUILDSYSTEM_TARGETS)
add_custom_target(magcald_benchmarks)
add_dependencies(magcald_benchmarks ${magcald_bench_targets})
