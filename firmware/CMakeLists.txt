# The firmware: the static-allocation estimator core (mocap_core, Eigen only) and, in later
# targets, the runtime backends and mocapd. Nothing here includes offline/ or sim/.
set(MOCAP_MAX_N 80000 CACHE STRING "Capacity: maximum training samples n")
set(MOCAP_MAX_CAMERAS 4 CACHE STRING "Capacity: maximum cameras m")
set(MOCAP_MAX_K 32 CACHE STRING "Capacity: maximum image neighbours k")
set(MOCAP_MAX_K_OUT 16 CACHE STRING "Capacity: maximum manifold neighbours k_out")
set(MOCAP_MAX_DIM 16 CACHE STRING "Capacity: maximum embedding dimension d")
set(MOCAP_MAX_POSE_DIM 48 CACHE STRING "Capacity: maximum pose vector length P")
set(MOCAP_MAX_POOL2_WORDS 64 CACHE STRING "Capacity: part-knn's 2x2-pooled words per training image, all parts together")
set(MOCAP_MAX_POOL4_WORDS 32 CACHE STRING "Capacity: part-knn's 4x4-pooled words per training image, all parts together")
set(MOCAP_MAX_FRAME_WIDTH 1920 CACHE STRING "Capacity: maximum frame width (px); 1920x1080 covers common camera sizes")
set(MOCAP_MAX_FRAME_HEIGHT 1080 CACHE STRING "Capacity: maximum frame height (px)")
configure_file(capacity.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/mocap/capacity.h" @ONLY)

# The core: no allocation, no exceptions, no RTTI (DESIGN §6). The flags are PRIVATE because the
# trainer links the core and is free to throw; the core's headers do not depend on them.
# The popcount backend follows the target flags (e.g. -march=native gives AVX-512 here).
add_library(mocap_core STATIC
  src/status.cpp
  src/method.cpp
  src/crc32.cpp
  src/blob.cpp
  src/preprocess.cpp
  src/popcount.cpp
  src/knn.cpp
  src/pooled.cpp
  src/project.cpp
  src/pose.cpp
  src/kalman.cpp
  src/estimator.cpp
  src/estimator_neighbours.cpp
  src/estimator_part_knn.cpp
  src/estimator_confidence.cpp
  src/estimator_residual.cpp
  src/root.cpp)
target_include_directories(mocap_core PUBLIC include "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(mocap_core PUBLIC Eigen3::Eigen mocap_warnings)
target_compile_options(mocap_core PRIVATE -fno-exceptions -fno-rtti)
# e.g. -DMOCAP_CORE_ARCH_FLAGS=-march=native (AVX-512 VPOPCNTDQ on this host) or -mcpu=cortex-a53.
# PUBLIC on purpose: the core's header templates (weights.h, Eigen) are instantiated in its users
# too, and Eigen's object layout depends on the vector width, so everything linked with the core
# must be compiled for the same target (mixing them crashed in LDLT).
set(MOCAP_CORE_ARCH_FLAGS "" CACHE STRING "Code-generation flags for mocap_core and everything linking it")
if(MOCAP_CORE_ARCH_FLAGS)
  separate_arguments(_mocap_core_arch UNIX_COMMAND "${MOCAP_CORE_ARCH_FLAGS}")
  target_compile_options(mocap_core PUBLIC ${_mocap_core_arch})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12's AVX-512 intrinsic headers (used by Eigen) trip -W(maybe-)uninitialized on their
    # own _mm256_undefined_si256 (GCC PR 105593, fixed in 13).
    target_compile_options(mocap_core PUBLIC -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endif()
if(MOCAP_FUZZ)
  # Coverage feedback and sanitizers inside the core itself, not only in the fuzz drivers.
  target_compile_options(mocap_core PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  target_link_options(mocap_core INTERFACE -fsanitize=address,undefined)
endif()

# Host-only blob writer (allocates, throws mocap::BlobWriteError); the trainer and the tests use it.
add_library(mocap_blob_writer STATIC host/blob_writer.cpp)
target_include_directories(mocap_blob_writer PUBLIC host)
target_link_libraries(mocap_blob_writer PUBLIC mocap_core mocap_warnings)

# ---- mocapd and its trigger/camera sources (fwd) go below this line ----

# The runtime: triggers, camera sources, sync, JSON output and the daemon loop (DESIGN §7).
# Like the core it builds without exceptions and RTTI; it allocates only at start-up.
add_library(mocap_runtime STATIC
  src/runtime/counters.cpp
  src/runtime/camera_moved.cpp
  src/runtime/trigger.cpp
  src/runtime/camera.cpp
  src/runtime/sync.cpp
  src/runtime/output.cpp
  src/runtime/udp_output.cpp
  src/runtime/vmc_output.cpp
  src/runtime/bvh_recorder.cpp
  src/runtime/v4l2_camera.cpp
  src/runtime/daemon_options.cpp
  src/runtime/daemon_check.cpp
  src/runtime/daemon_startup.cpp
  src/runtime/daemon_loop.cpp
  src/runtime/daemon_main.cpp)
target_link_libraries(mocap_runtime PUBLIC mocap_core mocap_warnings)
target_compile_options(mocap_runtime PRIVATE -fno-exceptions)
# -fno-rtti proves that no dynamic_cast/typeid is used, except under UBSan: its vptr check, in
# code that implements or holds the runtime's interfaces, needs the typeinfo of classes whose key
# functions live here (the debug-asan preset would not link).
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined")
  target_compile_options(mocap_runtime PRIVATE -fno-rtti)
endif()
# 64-bit file offsets and inode numbers on 32-bit targets (armhf): without them readdir() fails
# with EOVERFLOW on file systems with large inode numbers or directory offsets.
target_compile_definitions(mocap_runtime PUBLIC _FILE_OFFSET_BITS=64)

# EXR masks from mocap-sim, host only: OpenEXR is not a firmware dependency (and throws, so this
# target keeps exceptions and turns them into error lines at its boundary).
if(NOT MOCAP_FIRMWARE_ONLY)
  find_package(OpenEXR QUIET)
  if(OpenEXR_FOUND)
    add_library(mocap_runtime_exr STATIC src/runtime/camera_exr.cpp)
    target_link_libraries(mocap_runtime_exr PUBLIC mocap_runtime OpenEXR::OpenEXR mocap_warnings)
  endif()
endif()

# GPIO triggers (gpio-in, gpio-out) through libgpiod v1.6, which has no CMake package. Built for
# the host and the cross targets alike wherever the (multiarch) libgpiod-dev is installed.
# MOCAP_STATIC_MOCAPD links mocapd fully static (the HIL guest has no libc besides busybox);
# libgpiod's imported target must then resolve to libgpiod.a.
option(MOCAP_STATIC_MOCAPD "Link mocapd fully static (-static, libgpiod.a)" OFF)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  if(MOCAP_STATIC_MOCAPD)
    set(CMAKE_FIND_LIBRARY_SUFFIXES .a)
  endif()
  pkg_check_modules(GPIOD QUIET IMPORTED_TARGET libgpiod)
endif()
if(TARGET PkgConfig::GPIOD)
  add_library(mocap_runtime_gpio STATIC src/runtime/trigger_gpio.cpp src/runtime/device_list.cpp
    src/runtime/strobe_gpio.cpp)
  target_link_libraries(mocap_runtime_gpio PUBLIC mocap_runtime PkgConfig::GPIOD mocap_warnings)
  target_compile_options(mocap_runtime_gpio PRIVATE -fno-exceptions)
  if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined")
    target_compile_options(mocap_runtime_gpio PRIVATE -fno-rtti)
  endif()
endif()

add_executable(mocapd tools/mocapd.cpp)
target_link_libraries(mocapd PRIVATE mocap_runtime mocap_warnings)
if(TARGET mocap_runtime_exr)
  target_link_libraries(mocapd PRIVATE mocap_runtime_exr)
  target_compile_definitions(mocapd PRIVATE MOCAP_HAVE_EXR=1)
endif()
if(TARGET mocap_runtime_gpio)
  target_link_libraries(mocapd PRIVATE mocap_runtime_gpio)
  target_compile_definitions(mocapd PRIVATE MOCAP_HAVE_GPIOD=1)
endif()
if(MOCAP_STATIC_MOCAPD)
  target_link_options(mocapd PRIVATE -static)
endif()

# The allocation counter (testing/alloc_counter.h) of the zero-allocation tests and the HIL mocapd.
# OBJECT libraries: the hooks replace symbols, so they must be linked in whole, not picked from an
# archive only if something happens to reference them. mocap_alloc_counter replaces the C
# allocator (dynamic links); under AddressSanitizer, whose allocator that is, and for a fully
# static link (mocap_alloc_counter_static) it hooks it with --wrap instead (alloc_counter.cpp).
set(MOCAP_ALLOC_COUNTER_WRAP_FLAGS
  "LINKER:--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=memalign,--wrap=aligned_alloc,--wrap=posix_memalign")
function(mocap_add_alloc_counter name wrap)
  add_library(${name} OBJECT testing/alloc_counter.cpp)
  target_include_directories(${name} PUBLIC testing)
  target_link_libraries(${name} PRIVATE mocap_warnings)
  if(wrap)
    target_compile_definitions(${name} PRIVATE MOCAP_ALLOC_COUNTER_WRAP=1)
    target_link_options(${name} INTERFACE ${MOCAP_ALLOC_COUNTER_WRAP_FLAGS})
  endif()
endfunction()
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
  mocap_add_alloc_counter(mocap_alloc_counter ON)
else()
  mocap_add_alloc_counter(mocap_alloc_counter OFF)
endif()

# mocapd with an allocation counter for the hardware-in-loop guest (hil/mocapd_alloc_count.cpp):
# only in the fully static build, where --wrap reaches libc's own allocation calls too.
if(MOCAP_STATIC_MOCAPD AND TARGET mocap_runtime_gpio)
  mocap_add_alloc_counter(mocap_alloc_counter_static ON)
  add_executable(mocapd_alloc_count hil/mocapd_alloc_count.cpp)
  target_link_libraries(mocapd_alloc_count PRIVATE mocap_runtime_gpio mocap_alloc_counter_static mocap_warnings)
  target_link_options(mocapd_alloc_count PRIVATE -static "LINKER:--wrap=write,--wrap=send")
endif()

if(NOT MOCAP_FIRMWARE_ONLY)
  add_subdirectory(hil)  # qemu hardware-in-loop tests, label hil (firmware/hil/README.md)
endif()
