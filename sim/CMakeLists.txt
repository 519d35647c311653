# simulator library and mocap-sim
find_package(embree 3 REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_library(mocap_sim STATIC)
target_include_directories(mocap_sim PUBLIC include)
target_link_libraries(mocap_sim PUBLIC Eigen3::Eigen mocap_warnings)

# Rig, camera model, Embree renderer, EXR, noise, frame stream writer.
target_sources(mocap_sim PRIVATE
  src/rig.cpp src/camera.cpp src/renderer.cpp src/render_frames.cpp src/exr.cpp src/noise.cpp src/key_numbers.cpp src/frame_stream_writer.cpp
  src/placement.cpp)
# The actor's build: scale factors on the shipped body (--body-shape).
target_sources(mocap_sim PRIVATE src/body_shape.cpp)
# mocap_core carries the frame stream wire format (firmware/include/mocap/frame_stream.h).
target_link_libraries(mocap_sim PUBLIC embree OpenEXR::OpenEXR mocap_core
  PRIVATE tomlplusplus::tomlplusplus)
find_package(Threads REQUIRED)
target_link_libraries(mocap_sim PUBLIC Threads::Threads)

add_executable(mocap-sim tools/mocap_sim.cpp)
target_link_libraries(mocap-sim PRIVATE mocap_sim CLI11::CLI11 mocap_warnings)

# Body, skeleton, skinning, BVH, retargeting and pose sets.
find_package(TinyGLTF REQUIRED)
target_sources(mocap_sim PRIVATE
  src/skeleton.cpp src/body.cpp src/skinning.cpp src/bvh.cpp src/retarget.cpp)
# Pose sets: the spec parser (pose_set.cpp), one file per family of kinds, the self-contact model
# the samplers keep their arms by, and the elbow prior fitted to clips.
target_sources(mocap_sim PRIVATE
  src/pose_set.cpp src/pose_set_left_arm.cpp src/pose_set_upper_body.cpp src/pose_set_clip.cpp src/pose_set_reference.cpp
  src/self_contact.cpp src/elbow_prior.cpp)
target_link_libraries(mocap_sim PRIVATE TinyGLTF::TinyGLTF)
# The shipped body is the default actor; its path is baked in so the tools work from any directory.
target_compile_definitions(mocap_sim PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
