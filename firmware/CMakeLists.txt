# The firmware: the static-allocation estimator core (mocap_core, Eigen only) and, in later
# targets, the runtime backends and mocapd. Nothing here includes offline/ or sim/.
set(MOCAP_MAX_N 20000 CACHE STRING "Capacity: maximum training samples n")
set(MOCAP_MAX_CAMERAS 4 CACHE STRING "Capacity: maximum cameras m")
set(MOCAP_MAX_K 16 CACHE STRING "Capacity: maximum image neighbours k")
set(MOCAP_MAX_K_OUT 16 CACHE STRING "Capacity: maximum manifold neighbours k_out")
set(MOCAP_MAX_DIM 16 CACHE STRING "Capacity: maximum embedding dimension d")
set(MOCAP_MAX_POSE_DIM 48 CACHE STRING "Capacity: maximum pose vector length P")
set(MOCAP_MAX_FRAME_WIDTH 640 CACHE STRING "Capacity: maximum frame width (px)")
set(MOCAP_MAX_FRAME_HEIGHT 480 CACHE STRING "Capacity: maximum frame height (px)")
configure_file(capacity.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/mocap/capacity.h" @ONLY)

add_library(mocap_core INTERFACE)
target_include_directories(mocap_core INTERFACE include "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(mocap_core INTERFACE Eigen3::Eigen mocap_warnings)
