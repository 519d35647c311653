# Simulator tests: one doctest executable, each TEST_CASE registered with CTest.
add_executable(test_sim $<TARGET_OBJECTS:mocap_doctest_main>)
target_compile_definitions(test_sim PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
target_link_libraries(test_sim PRIVATE mocap_sim doctest::doctest mocap_warnings)
doctest_discover_tests(test_sim)

# Rig, camera, renderer, EXR and noise tests.
target_sources(test_sim PRIVATE test_rig.cpp test_camera.cpp test_renderer.cpp test_exr.cpp test_noise.cpp test_noise_kinds.cpp
  test_frame_stream_writer.cpp test_mocap_sim_cli.cpp)
# The CLI test runs the real executable.
add_dependencies(test_sim mocap-sim)
target_compile_definitions(test_sim PRIVATE MOCAP_SIM_EXE="$<TARGET_FILE:mocap-sim>")

# Renderer benchmark: JSON on stdout, not a test.
add_executable(bench_renderer bench_renderer.cpp)
target_compile_definitions(bench_renderer PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
target_link_libraries(bench_renderer PRIVATE mocap_sim mocap_warnings)

# Body, BVH, retargeting and pose-set tests; the corpus holds broken files that must be rejected.
target_sources(test_sim PRIVATE test_body.cpp test_bvh.cpp test_retarget.cpp test_pose_set.cpp
  test_pose_set_protocol_b.cpp test_placement.cpp test_body_shape.cpp test_pose_set_reference.cpp sim_test_support.cpp)
target_compile_definitions(test_sim PRIVATE MOCAP_TEST_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

# Skinning speed of the default body: JSON on stdout, not a test.
add_executable(bench_skinning bench_skinning.cpp)
target_link_libraries(bench_skinning PRIVATE mocap_sim mocap_warnings)
