// The trainer (mocap-train's logic): a training set rendered here or read from EXR frames, the
// part-knn parts, optionally the aligned manifold with validated mu and k_out, the default method,
// and the model blob. mocap-train is a command-line wrapper around train_model.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

namespace mocap::offline {

/// What --protocol sets when the command line does not. Protocol A is the paper's §6 left-arm
/// experiment; protocol B the upper body on the four-camera ring. The values were chosen on
/// training data only (training-set validation and the training folds; docs/protocol_a.md,
/// docs/protocol_b.md).
struct ProtocolDefaults {
  std::string poses;                 ///< pose spec of the training set
  std::string rig;                   ///< calibration.toml
  int32_t k = 12;                    ///< image neighbours: the training graph and the shipped methods
  int32_t k_pose = 12;               ///< pose neighbours
  int32_t dim = 3;                   ///< embedding dimension d
  int32_t k_out_min = 8;             ///< k_out validation range
  int32_t k_out_max = 12;
  std::string crop = "silhouette";   ///< "silhouette" (the paper's per-frame box) or "upper-body"
  std::string parts = "none";        ///< "none" or "sides"
  std::string mu = "auto";           ///< "auto": validated on the training set
  int32_t k_out = 0;                 ///< 0: validated in k_out_min..k_out_max
  bool manifold = true;              ///< learn the aligned manifold (out-of-sample needs it)
  std::string mask_cleanup = "none"; ///< the preprocessing's mask clean-up (mask_cleanup_name, preprocess.h)
  std::string train_noise;           ///< segmentation noise of the augmented samples (training_noise); "" = none
  double train_noise_fraction = 0.5; ///< the share of the training samples that get it
};

/// "A" or "B"; throws mocap::sim::Error naming the protocol otherwise.
ProtocolDefaults protocol_defaults(const std::string& protocol);

/// One training run. Unset optionals take the protocol's value (ProtocolDefaults).
struct TrainOptions {
  std::string protocol = "A";
  std::string body_path;                  ///< skinned glTF body
  std::string body_shape;                 ///< sim::parse_body_shape spec or JSON file ("" = the shipped body); in the blob
  std::string out_path;                   ///< the blob to write
  std::string frames_dir;                 ///< non-empty: train on DIR/frame_NNNNNN_camC.exr (exr_frames.h)
  std::string export_npy_dir;             ///< non-empty: also write images.npy and poses.npy (sklearn peer)
  std::optional<std::string> poses;       ///< with frames_dir: the frames' poses (else their headers)
  std::optional<std::string> rig_path;    ///< not with frames_dir (the cameras come from the files)
  std::optional<std::string> crop, parts, mu, mask_cleanup, train_noise;
  std::optional<double> train_noise_fraction;
  std::optional<int32_t> k, k_pose, dim, k_out;
  std::optional<bool> manifold;
  std::string placement;                  ///< sim::parse_placement spec of the training poses ("" = the centre spot)
  /// The rig's segmenter outline (mocap-fit-actor's outline_px): every training mask eroded (< 0)
  /// or dilated (> 0) by that many pixels, as the rig's masks are; -3..3, 0 = the body's outline.
  int32_t outline_px = 0;
  double reg = 1e-3;                      ///< weight regularisation (times the Gram trace)
  uint64_t seed = 1;                      ///< of the validation split
  int32_t threads = 0;                    ///< 0 = every core
  bool progress = true;                   ///< progress lines on stderr
};

/// Trains and writes options.out_path, reporting each stage's time, the eigenvalues and the
/// connectivity on `log`. Throws (mocap::sim::Error, BlobWriteError) with a one-line message
/// naming the option, file or value on bad input; nothing is written then.
void train_model(const TrainOptions& options, std::FILE* log);

}  // namespace mocap::offline
