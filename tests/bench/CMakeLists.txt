# Benchmarks: separate executables printing JSON, not timed tests.
# bench_estimator (fwcore): frame → pose latency of the firmware core, scan bandwidth.
add_executable(bench_estimator bench_estimator.cpp)
target_link_libraries(bench_estimator PRIVATE mocap_firmware_test_support mocap_warnings)
