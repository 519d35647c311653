cmake_minimum_required(VERSION 3.25)
project(lle_mocap VERSION 0.1.0 LANGUAGES C CXX)

# Cross builds (and the HIL guest image) need only the firmware and its tests; Embree, OpenEXR and
# the trainer are host tools (DESIGN §2).
option(MOCAP_FIRMWARE_ONLY "Build only firmware/ and its tests" OFF)
option(MOCAP_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(MOCAP_BUILD_TESTS "Build tests and benchmarks" ON)
option(MOCAP_FUZZ "Build libFuzzer targets (clang only)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# One place for warnings: every target links mocap_warnings.
add_library(mocap_warnings INTERFACE)
target_compile_options(mocap_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${MOCAP_WARNINGS_AS_ERRORS}>:-Werror>)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mocap_warnings INTERFACE -Wno-psabi)
endif()

set(MOCAP_DATA_DIR "${PROJECT_SOURCE_DIR}/data")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Before any add_subdirectory: add_test() in a directory read before enable_testing() is dropped.
if(MOCAP_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(firmware)
if(NOT MOCAP_FIRMWARE_ONLY)
  add_subdirectory(sim)
  add_subdirectory(offline)
endif()

if(MOCAP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
