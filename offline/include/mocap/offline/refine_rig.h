// Calibration refinement (mocap-refine-rig): from silhouettes a rig captured, each camera's
// correction of camera_from_world. The poses are estimated with the blob's firmware Estimator
// (its default method), rendered with Embree through the believed cameras moved by a candidate
// correction, and the correction that makes the rendered silhouettes agree best with the captured
// ones (the fewest pixels in their XOR, at full resolution in the end) is kept, per camera.
// Pixels where a limb that moves with the estimated joints is rendered are left out of the counts
// (and of the IoU reported): a wrong limb estimate would pull the camera; the rest of the body
// stands as in training and shows the camera's pose.
//
// The gauge: silhouettes place a camera only relative to the actor. The actor is taken to stand
// where training put it (the rig's centre spot, facing +Z: the root of the training poses, which
// the estimated poses keep), so the corrections are in the actor frame of the rig file.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/blob.h"
#include "mocap/sim/body.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// Silhouettes a rig captured: frame f, camera c is masks[f][c], width × height bytes of camera
/// c (0 = background, nonzero = person), row-major.
struct CapturedFrames {
  std::string source;                                ///< the directory or stream file
  int32_t cameras = 0;
  std::vector<int32_t> width_px, height_px;          ///< per camera
  std::vector<std::vector<std::vector<uint8_t>>> masks;
  int32_t frames() const { return static_cast<int32_t>(masks.size()); }
};

/// Reads the EXR frames DIR/frame_NNNNNN_camC.exr (sim/exr.h; the layout mocap-train --frames and
/// mocapd read), at most `max_frames` of them (0 = all) spread evenly over the set; only the mask
/// channel is used (a device's headers know nothing of the truth). Throws mocap::sim::Error
/// naming the file for a missing, foreign or gapped set, or a camera whose size changes.
CapturedFrames read_exr_frames(const std::string& dir, int32_t max_frames);

/// Reads a frame stream file (frame_stream.h; mocap-sim --stream writes it, mocapd reads it), at
/// most `max_frames` records (0 = all) spread evenly over it. Throws mocap::sim::Error naming the
/// file, the record and the field for a bad header or a truncated record.
CapturedFrames read_frame_stream(const std::string& path, int32_t max_frames);

/// Refuses, with an Error naming the file, field and value: a camera count other than the rig's
/// or the blob's, a frame size other than the rig camera's, and a set in which a camera sees no
/// person in any frame (the message lists every such camera).
void check_frames(const CapturedFrames& frames, const sim::Rig& rig, const std::string& rig_path,
                  const BlobView& blob, const std::string& blob_path);
/// The same checks without a blob: the camera count and sizes against the rig, and a person seen
/// by every camera.
void check_frames(const CapturedFrames& frames, const sim::Rig& rig, const std::string& rig_path);

struct RefineOptions {
  int32_t threads = 0;            ///< render threads (0 = every core)
  bool progress = true;           ///< per level and iteration, each camera's agreement, on stderr
  /// Pose estimation, then the camera search, this many times: each later round estimates the
  /// poses again from the captured silhouettes mapped into the believed cameras by the
  /// corrections found so far (refine_rig's notes), so the estimator sees what it was trained on.
  int32_t rounds = 2;
};

struct CameraRefinement {
  std::string name;
  /// camera_from_world (refined) = correction · camera_from_world (believed); camera frame.
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
  double rotation_deg = 0, translation_mm = 0;  ///< the correction's angle and |translation|
  double iou_before = 0, iou_after = 0;         ///< rendered vs captured, full resolution, all frames
  int32_t evaluations = 0;                      ///< candidate corrections rendered over the frames
};

struct RefineResult {
  sim::Rig rig;                              ///< the believed rig with the corrections applied
  std::vector<CameraRefinement> cameras;
  int32_t frames_used = 0;                   ///< frames whose pose was estimated
  double seconds = 0;
};

/// Refines every camera of `rig` (the believed calibration, actor frame) from `frames` (checked
/// with check_frames) with `blob`'s estimator and `body`'s mesh. Throws mocap::sim::Error when no
/// frame gives a pose.
RefineResult refine_rig(const sim::Rig& rig, const BlobView& blob, const sim::Body& body, const CapturedFrames& frames,
                        const RefineOptions& options = {});

/// How far `camera` is from `truth`: the angle (deg) and |translation| (mm) of
/// camera_from_world · truth.camera_from_world⁻¹ (jitter_camera's measure of a calibration error).
std::pair<double, double> camera_error(const sim::Camera& camera, const sim::Camera& truth);

}  // namespace mocap::offline
