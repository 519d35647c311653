# Tests of the firmware core (fwcore); fwd adds the mocapd tests below its marker.
add_library(mocap_firmware_test_support STATIC synthetic_model.cpp)
target_include_directories(mocap_firmware_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mocap_firmware_test_support PUBLIC mocap_core mocap_blob_writer mocap_warnings)

add_executable(test_firmware
  test_weights.cpp
  test_knn.cpp
  test_pooled.cpp
  test_preprocess.cpp
  test_pose.cpp
  test_kalman.cpp
  test_blob.cpp
  test_estimator.cpp
  test_confidence.cpp
  test_camera_residual.cpp
  test_method.cpp
  test_statistics.cpp
  test_crc32.cpp
  $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_firmware PRIVATE mocap_firmware_test_support doctest::doctest mocap_warnings)
doctest_discover_tests(test_firmware)

# A binary of its own: it links the allocation counter (firmware/testing/alloc_counter.h), so every
# allocation made while it runs the estimator is counted.
add_executable(test_firmware_zero_alloc test_zero_allocation.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_firmware_zero_alloc PRIVATE mocap_firmware_test_support mocap_alloc_counter
                      doctest::doctest mocap_warnings)
doctest_discover_tests(test_firmware_zero_alloc)

# ---- mocapd tests (fwd) go below this line ----

# The runtime: sources, sync, trigger, counters, the daemon loop and the mocapd binary. The
# binary is run by path (through the cross emulator when there is one).
if(CMAKE_CROSSCOMPILING_EMULATOR)
  string(REPLACE ";" " " mocap_emulator_words "${CMAKE_CROSSCOMPILING_EMULATOR}")
else()
  set(mocap_emulator_words "")
endif()
add_library(mocap_runtime_test_support STATIC runtime_test_support.cpp)
target_link_libraries(mocap_runtime_test_support PUBLIC mocap_runtime mocap_firmware_test_support mocap_warnings)
target_compile_definitions(mocap_runtime_test_support PRIVATE
  MOCAPD_PATH="$<TARGET_FILE:mocapd>" MOCAPD_EMULATOR="${mocap_emulator_words}")
find_package(Threads REQUIRED)

add_executable(test_runtime
  test_runtime_stream.cpp
  test_runtime_sync.cpp
  test_runtime_daemon.cpp
  test_runtime_config.cpp
  test_runtime_udp.cpp
  test_runtime_vmc.cpp
  test_runtime_bvh.cpp
  test_runtime_camera_watch.cpp
  test_runtime_v4l2.cpp
  $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_runtime PRIVATE mocap_runtime_test_support doctest::doctest Threads::Threads mocap_warnings)
add_dependencies(test_runtime mocapd)
# The VMC test's OSC decoder (liblo, not mocapd's encoder), run with /usr/bin/python3.
target_compile_definitions(test_runtime PRIVATE MOCAP_VMC_RECEIVER="${CMAKE_CURRENT_SOURCE_DIR}/vmc_receive.py")
doctest_discover_tests(test_runtime)

# Its own binary: the allocation counter replaces the C allocator and operator new for the whole process.
add_executable(test_runtime_alloc test_runtime_alloc.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
target_link_libraries(test_runtime_alloc PRIVATE mocap_runtime_test_support mocap_alloc_counter doctest::doctest
                      mocap_warnings)
doctest_discover_tests(test_runtime_alloc)

# The EXR source, host only: files in mocap-sim's layout, and from its own writer when the
# simulator library is in the build.
if(TARGET mocap_runtime_exr)
  add_executable(test_runtime_exr test_runtime_exr.cpp $<TARGET_OBJECTS:mocap_doctest_main>)
  target_link_libraries(test_runtime_exr PRIVATE mocap_runtime_exr mocap_runtime_test_support
    doctest::doctest mocap_warnings)
  if(TARGET mocap_sim)
    target_link_libraries(test_runtime_exr PRIVATE mocap_sim)
    target_compile_definitions(test_runtime_exr PRIVATE MOCAP_TEST_WITH_SIM=1)
  endif()
  add_dependencies(test_runtime_exr mocapd)
  doctest_discover_tests(test_runtime_exr)
endif()

# The GPIO triggers' set-up and errors (edges through a real kernel: firmware/hil, label hil).
if(TARGET mocap_runtime_gpio)
  target_sources(test_runtime PRIVATE test_runtime_gpio.cpp test_runtime_list.cpp
    test_runtime_strobe.cpp)
  target_link_libraries(test_runtime PRIVATE mocap_runtime_gpio)
endif()

# Daemon loop benchmark (JSON on stdout, not a test).
add_executable(bench_runtime bench_runtime.cpp)
target_link_libraries(bench_runtime PRIVATE mocap_runtime_test_support mocap_warnings)
