# Blender in CI: mocapd's BVH recording imported by Debian's Blender, headless, and checked against
# mocapd's JSON lines (test_blender_bvh.sh, check_bvh_import.py). One CTest entry, label
# `blender` (`ctest -L blender`); it is skipped, with the reason, where Blender is not installed.
add_executable(blender_bvh_fixture blender_bvh_fixture.cpp)
target_link_libraries(blender_bvh_fixture PRIVATE mocap_runtime_test_support mocap_warnings)
add_test(NAME "blender imports mocapd's BVH with one frame per pose and the joints' rotations of the JSON lines"
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/test_blender_bvh.sh" $<TARGET_FILE:mocapd> $<TARGET_FILE:blender_bvh_fixture>
          "${CMAKE_CURRENT_BINARY_DIR}/work")
set_tests_properties("blender imports mocapd's BVH with one frame per pose and the joints' rotations of the JSON lines"
  PROPERTIES LABELS blender SKIP_RETURN_CODE 77 TIMEOUT 120)
