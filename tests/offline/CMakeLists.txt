# What several offline tests share: a small model blob trained through mocap-train's library calls.
add_library(mocap_offline_test_support STATIC offline_test_support.cpp)
target_include_directories(mocap_offline_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mocap_offline_test_support PUBLIC mocap_offline mocap_warnings)

# Unit tests of the offline numerics (tests/doctest_main.cpp provides main).
add_executable(test_offline
  test_knn_graph.cpp test_lle.cpp test_eigensolver.cpp test_align.cpp test_npy.cpp test_train.cpp test_temporal.cpp
  test_report_file.cpp test_root.cpp
  $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_offline PRIVATE mocap_offline mocap_offline_test_support doctest::doctest mocap_warnings)
target_compile_definitions(test_offline PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
doctest_discover_tests(test_offline)

# The command-line tools end to end (mocap-train on protocol A defaults, mocap-eval JSON and --plots)
# and the silhouette-local noise.
add_executable(test_offline_tools test_tools.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_offline_tools PRIVATE mocap_offline doctest::doctest mocap_warnings)
target_compile_definitions(test_offline_tools PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}" MOCAP_TRAIN_EXE="$<TARGET_FILE:mocap-train>"
                                                      MOCAP_EVAL_EXE="$<TARGET_FILE:mocap-eval>"
                                                      MOCAP_SIM_EXE="$<TARGET_FILE:mocap-sim>"
                                                      MOCAP_COVERAGE_EXE="$<TARGET_FILE:mocap-coverage>")
add_dependencies(test_offline_tools mocap-train mocap-eval mocap-sim mocap-coverage)
doctest_discover_tests(test_offline_tools)

# The robustness sweep (noise_sweep.h): ROC arithmetic, level lists, a small sweep on rendered
# silhouettes (about 30 s on 2 cores).
add_executable(test_noise_sweep test_noise_sweep.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_noise_sweep PRIVATE mocap_offline mocap_offline_test_support doctest::doctest mocap_warnings)
target_compile_definitions(test_noise_sweep PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}" MOCAP_EVAL_EXE="$<TARGET_FILE:mocap-eval>")
add_dependencies(test_noise_sweep mocap-eval)
doctest_discover_tests(test_noise_sweep)

# The scikit-learn peer check at small n: our C++ export, then sklearn on the same data; fails on
# any disagreement. /usr/bin/python3: Debian's python3-sklearn (a pyenv shim on PATH cannot see it).
add_test(NAME offline.sklearn_peer_small
  COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/offline/peer/sklearn_peer.py"
          --export "$<TARGET_FILE:mocap-peer-export>" --n 300 --dir "${CMAKE_CURRENT_BINARY_DIR}/peer_small")

# Protocol B at a small scale: an upper-body model on the four-camera ring against chance,
# and the per-joint metrics (about 30 s on 2 cores).
add_executable(test_protocol_b test_protocol_b.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_protocol_b PRIVATE mocap_offline mocap_offline_test_support doctest::doctest mocap_warnings)
target_compile_definitions(test_protocol_b PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
doctest_discover_tests(test_protocol_b)
add_executable(test_error_breakdown test_error_breakdown.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_error_breakdown PRIVATE mocap_offline mocap_offline_test_support doctest::doctest mocap_warnings)
target_compile_definitions(test_error_breakdown PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
doctest_discover_tests(test_error_breakdown)

# The temporal filter's tools end to end: mocap-eval --filter (JSON fields) and mocap-tune-filter
# (a grid on a train clip, refusal of a held-out one).
add_executable(test_offline_temporal_tools test_temporal_tools.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_offline_temporal_tools PRIVATE doctest::doctest mocap_warnings)
target_compile_definitions(test_offline_temporal_tools PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}"
                           MOCAP_TRAIN_EXE="$<TARGET_FILE:mocap-train>" MOCAP_EVAL_EXE="$<TARGET_FILE:mocap-eval>"
                           MOCAP_TUNE_FILTER_EXE="$<TARGET_FILE:mocap-tune-filter>")
add_dependencies(test_offline_temporal_tools mocap-train mocap-eval mocap-tune-filter)
doctest_discover_tests(test_offline_temporal_tools)

# Real rigs through the shipped tools: camera sizes up to the frame capacity (mocap-train, mocap-sim,
# mocapd), one pixel above it refused, and mocapd's "camera moved" warning on a bumped camera.
add_executable(test_real_rigs test_real_rigs.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_real_rigs PRIVATE mocap_offline doctest::doctest mocap_warnings)
target_compile_definitions(test_real_rigs PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}" MOCAP_TRAIN_EXE="$<TARGET_FILE:mocap-train>"
                                                  MOCAP_SIM_EXE="$<TARGET_FILE:mocap-sim>" MOCAPD_EXE="$<TARGET_FILE:mocapd>")
add_dependencies(test_real_rigs mocap-train mocap-sim mocapd)
doctest_discover_tests(test_real_rigs)

# The root's frame path under the allocation counter: a binary of its own, as the firmware's.
add_executable(test_root_zero_alloc test_root_zero_allocation.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_root_zero_alloc PRIVATE mocap_offline mocap_alloc_counter doctest::doctest mocap_warnings)
target_compile_definitions(test_root_zero_alloc PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
doctest_discover_tests(test_root_zero_alloc)

# mocap-refine-rig: a known calibration error recovered on rendered frames (a small protocol A
# blob, half-resolution cameras), and the refusals of its library and command line.
add_executable(test_refine_rig test_refine_rig.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_refine_rig PRIVATE mocap_offline mocap_offline_test_support doctest::doctest mocap_warnings)
target_compile_definitions(test_refine_rig PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}"
                           MOCAP_REFINE_RIG_EXE="$<TARGET_FILE:mocap-refine-rig>" MOCAP_SIM_EXE="$<TARGET_FILE:mocap-sim>")
add_dependencies(test_refine_rig mocap-refine-rig mocap-sim)
doctest_discover_tests(test_refine_rig)

# mocap-fit-actor: a known body shape and placement recovered from rendered frames of the reference
# pose (the ring at half resolution), and the refusals of its command line.
add_executable(test_fit_actor test_fit_actor.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_fit_actor PRIVATE mocap_offline doctest::doctest mocap_warnings)
target_compile_definitions(test_fit_actor PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}"
                           MOCAP_FIT_ACTOR_EXE="$<TARGET_FILE:mocap-fit-actor>" MOCAP_SIM_EXE="$<TARGET_FILE:mocap-sim>")
add_dependencies(test_fit_actor mocap-fit-actor mocap-sim)
doctest_discover_tests(test_fit_actor)
