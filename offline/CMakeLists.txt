# The trainer and evaluator: LLE, alignment, eigen solver, out-of-sample reference paths (DESIGN §4).
find_package(Spectra REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_library(mocap_offline STATIC
  src/align.cpp src/eigensolver.cpp src/kernel_weights.cpp src/knn_graph.cpp src/lle.cpp src/npy.cpp
  src/progress.cpp src/report_file.cpp src/resolve.cpp src/synthetic.cpp src/training_set.cpp src/pose_features.cpp
  src/silhouette_noise.cpp src/training_parts.cpp src/error_breakdown.cpp src/coverage.cpp src/exr_frames.cpp src/heldout.cpp src/train.cpp src/evaluate.cpp src/model_blob.cpp src/root_fit.cpp src/temporal.cpp
  src/noise_sweep.cpp src/refine_rig.cpp src/silhouette_agreement.cpp src/fit_actor.cpp)
target_include_directories(mocap_offline PUBLIC include)
# The held-out guard knows where the shipped held-out clips are; the protocols name the shipped rigs and clips.
target_compile_definitions(mocap_offline PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")
# The simulator renders the training set; its Error is the host tools' error type.
# CHOLMOD (SuiteSparse; Debian's libsuitesparse-dev, which ships no CMake config in 5.12): the
# eigensolver's supernodal sparse Cholesky.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
target_include_directories(mocap_offline SYSTEM PUBLIC ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(mocap_offline PUBLIC mocap_sim mocap_core mocap_blob_writer Eigen3::Eigen Spectra::Spectra Threads::Threads mocap_warnings
                      ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})
# With AVX-512 code generation (MOCAP_CORE_ARCH_FLAGS=-march=native, which mocap_core passes on to
# its users) GCC 12 reports -Wmaybe-uninitialized inside its own _mm512 intrinsics as inlined into
# Eigen's and Spectra's reductions (GCC bug 105593); it is not about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND MOCAP_CORE_ARCH_FLAGS)
  target_compile_options(mocap_offline PUBLIC -Wno-maybe-uninitialized)
endif()

# Exports synthetic (or, later, rendered) images and poses with our k-NN and LLE results as .npy for
# the scikit-learn peer check (offline/peer/sklearn_peer.py).
add_executable(mocap-peer-export tools/mocap_peer_export.cpp)
target_link_libraries(mocap-peer-export PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)

# The trainer: render (sim) → preprocess (firmware core) → aligned manifold → blob (firmware host writer).
add_executable(mocap-train tools/mocap_train.cpp)
target_link_libraries(mocap-train PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)

# The evaluator: render a test set, estimate through the firmware Estimator (or the eq. 7 re-solve).
add_executable(mocap-eval tools/mocap_eval.cpp)
target_link_libraries(mocap-eval PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)
target_compile_definitions(mocap-eval PRIVATE MOCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Coverage: each limb's nearest training pose over a pose set (no rendering).
add_executable(mocap-coverage tools/mocap_coverage.cpp)
target_link_libraries(mocap-coverage PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)

# The protocol A study by stage (mu, projection k, k_out; leave-one-out and test; JSON lines).
add_executable(mocap-study tools/mocap_study.cpp)
target_link_libraries(mocap-study PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)
target_compile_definitions(mocap-study PRIVATE MOCAP_DATA_DIR="${MOCAP_DATA_DIR}")

# The temporal filter on whole clips: jitter and error with and without it, a grid that
# chooses its config on the train clips.
add_executable(mocap-tune-filter tools/mocap_tune_filter.cpp)
target_link_libraries(mocap-tune-filter PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)

# The actor's build at bring-up: body shape and placement fitted to frames of the reference pose.
add_executable(mocap-fit-actor tools/mocap_fit_actor.cpp)
target_link_libraries(mocap-fit-actor PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)

# Calibration refinement: each camera's correction from captured silhouettes, the calibration file rewritten.
add_executable(mocap-refine-rig tools/mocap_refine_rig.cpp)
target_link_libraries(mocap-refine-rig PRIVATE mocap_offline CLI11::CLI11 mocap_warnings)
