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
