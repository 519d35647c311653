# Benchmarks: separate executables printing JSON, not timed tests.
# bench_estimator (fwcore): frame → pose latency of the firmware core, scan bandwidth.
add_executable(bench_estimator bench_estimator.cpp)
target_link_libraries(bench_estimator PRIVATE mocap_firmware_test_support mocap_runtime mocap_warnings)

# bench_lle* (offline): trainer numerics stage times; bench_lle_sklearn.sh: the sklearn speed run.
if(NOT MOCAP_FIRMWARE_ONLY)
  add_executable(bench_lle bench_lle.cpp)
  target_link_libraries(bench_lle PRIVATE mocap_offline mocap_warnings)
  # bench_fit_actor: mocap-fit-actor's errors on rendered frames of random shapes (a study, JSON lines).
  add_executable(bench_fit_actor bench_fit_actor.cpp)
  target_link_libraries(bench_fit_actor PRIVATE mocap_offline mocap_warnings)
  target_compile_definitions(bench_fit_actor PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
endif()
