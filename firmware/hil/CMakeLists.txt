# Hardware-in-loop tests on a real kernel: the pinned Debian kernel with gpio-sim under qemu, one
# test per guest arch (README.md). They need host tools and a kernel cache outside the build
# tree, not this project's targets, so each is one CTest entry around hil-test.sh with the label
# `hil` (`ctest -L hil`; `ctest -LE hil` skips them). RUN_SERIAL: a VM wants a core to itself.
option(MOCAP_HIL_TESTS "Register the qemu hardware-in-loop tests (label hil)" ON)

if(MOCAP_HIL_TESTS AND MOCAP_BUILD_TESTS AND NOT CMAKE_CROSSCOMPILING
   AND CMAKE_HOST_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  foreach(arch amd64 arm64)
    add_test(NAME hil_gpio_sim_${arch}
      COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/hil-test.sh" ${arch} "${CMAKE_CURRENT_BINARY_DIR}/${arch}")
    set_tests_properties(hil_gpio_sim_${arch} PROPERTIES LABELS hil TIMEOUT 300 RUN_SERIAL TRUE)
  endforeach()
endif()

# mocapd itself in the VM (hil-mocapd.sh, payloads/mocapd/run.sh, check-mocapd.py): gpio-in with
# PGM frames and poses checked against ground truth, gpio-out counted through gpio-sim, a trigger
# storm, a stopped and resumed generator, a missing chip and a busy line, and the allocation
# count after start-up. The host tool writes the fixture; each test builds its static mocapd.
if(MOCAP_HIL_TESTS AND MOCAP_BUILD_TESTS AND NOT CMAKE_CROSSCOMPILING
   AND CMAKE_HOST_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  add_executable(hil_mocapd_fixture hil_mocapd_fixture.cpp)
  target_link_libraries(hil_mocapd_fixture PRIVATE mocap_runtime_test_support mocap_warnings)
  foreach(arch amd64 arm64)
    add_test(NAME hil_mocapd_${arch}
      COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/hil-mocapd.sh" ${arch}
              "${CMAKE_CURRENT_BINARY_DIR}/mocapd-${arch}" $<TARGET_FILE:hil_mocapd_fixture>)
    set_tests_properties(hil_mocapd_${arch} PROPERTIES LABELS hil TIMEOUT 400 RUN_SERIAL TRUE)
  endforeach()
endif()
