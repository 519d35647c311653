# libFuzzer targets for the firmware core (fwcore): the blob reader and preprocessing of arbitrary
# frames. Built only with MOCAP_FUZZ=ON and clang (the `fuzz` preset); run by scripts/fuzz-smoke.sh.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOCAP_FUZZ=ON needs clang (use the fuzz preset), got ${CMAKE_CXX_COMPILER_ID}")
endif()

foreach(target fuzz_blob fuzz_preprocess)
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${target} PRIVATE mocap_core mocap_blob_writer mocap_warnings)
endforeach()

# Writes a small valid blob: the seed that lets the blob fuzzer get past the checksums.
add_executable(fuzz_seed_blob fuzz_seed_blob.cpp)
target_link_libraries(fuzz_seed_blob PRIVATE mocap_firmware_test_support mocap_warnings)
