find_package(doctest REQUIRED)
include(doctest)

# One translation unit implements doctest's main for every suite.
add_library(mocap_doctest_main OBJECT doctest_main.cpp)
target_link_libraries(mocap_doctest_main PUBLIC doctest::doctest)

add_subdirectory(firmware)
add_subdirectory(bench)
if(MOCAP_FUZZ)
  add_subdirectory(fuzz)
endif()
if(NOT MOCAP_FIRMWARE_ONLY)
  add_subdirectory(sim)
  add_subdirectory(offline)
  add_subdirectory(view)
endif()
