// The actor's root (DESIGN §4.10): where the pelvis is in the rig's world (metres) and which way the
// actor faces (yaw about +Y; 0 = facing +Z, positive turns +Z towards +X), from the m silhouettes
// and the calibrated cameras (BlobCamera).
//
// Two stages. measure_root, geometric: in each camera, the person pixels of a band of rows that
// shows the shins (world heights BlobRoot::band_low_m..band_high_m, projected at the current
// estimate; the arms never reach down there) give a column centroid and a mean width. The
// centroid's ray is a vertical plane through the camera; the planes of all cameras meet, by least
// squares, in the legs' centre on the floor. Four passes move the band to the new estimate.
// estimate_root, learned (the trainer fits it on its placed training renders): the yaw as a
// linear function of each camera's band width in metres and of the camera's bearing from the
// legs, and the pelvis as the legs' centre plus a body-fixed offset turned by that yaw.
//
// Allocation-free, bounded, no exceptions. Every fallible call returns a Status.
#pragma once

#include <cstdint>

#include "mocap/blob.h"
#include "mocap/preprocess.h"
#include "mocap/status.h"

namespace mocap {

/// Features of the yaw regression: 1, then per camera its band width (m), its bearing from the
/// legs' centre relative to the training's reference (rad), and the width squared.
constexpr int32_t root_yaw_feature_count(int32_t m) { return 1 + 3 * m; }
static_assert(1 + 3 * kMaxCameras <= kBlobRootMaxYawFeatures, "the blob's root record holds every yaw feature");
static_assert(kMaxCameras <= kBlobRootMaxCameras, "the blob's root record holds every camera's foot height");

/// What the geometric stage sees in one frame set.
struct RootMeasurement {
  float legs_m[2] = {};                 ///< the legs' centre on the floor: world x, z (metres)
  int32_t cameras = 0;                  ///< cameras measured (the frame set's m)
  float width_m[kMaxCameras] = {};      ///< per camera: mean band width, metres at the legs' depth
  float bearing_rad[kMaxCameras] = {};  ///< per camera: its bearing from legs_m minus that from the reference root
  float rows[kMaxCameras] = {};         ///< per camera: band rows that had person pixels
  /// Per camera: legs_m moved onto that camera's own centroid plane, where its crop is anchored
  /// (root_crop). The least-squares point mixes every camera's calibration; anchored on its own
  /// plane, a camera's crop follows its own silhouette sideways, so one camera that is off moves
  /// no other camera's tile across.
  float anchor_m[kMaxCameras][2] = {};
  /// Per camera: the feet's lowest image row, the last of the person rows that run down from the
  /// shin band in the legs' columns (−1 when it reaches the image's bottom or shows no feet).
  float foot_row_px[kMaxCameras] = {};
};

/// The root of one frame set.
struct RootEstimate {
  float position_m[3] = {};  ///< the pelvis (root head), world metres
  float yaw_rad = 0;
};

/// The yaw regression's features of a measurement (root_yaw_feature_count(m) values).
void root_yaw_features(const RootMeasurement& measurement, float* features);

/// The geometric stage. `cameras` are the rig the frames come from (m of them, camera order),
/// `root` the blob's record (band heights, reference root). kEmptySilhouette (value = camera) when
/// a camera shows no person pixel in its band, kBadValue "root band (camera)" when the band falls
/// outside a camera's image, kNumericalFailure when the cameras' planes do not meet (parallel), and
/// the frame errors of preprocess_tile (frame[c].width ...). `out` is unspecified on failure.
[[nodiscard]] Status measure_root(const FrameView* frames, int32_t m, const BlobCamera* cameras,
                                  const BlobRoot& root, uint8_t threshold, RootMeasurement& out);

/// The learned stage: yaw and pelvis from a measurement. kOutsideTrainedArea ("root x", "root z"
/// or "root yaw", value and limit in mm or 0.1°) when the estimate lies beyond the trained
/// placements by more than BlobRoot's margins: the model has no images of an actor there.
[[nodiscard]] Status estimate_root(const RootMeasurement& measurement, const BlobRoot& root, RootEstimate& out);

/// Where a camera's fixed crop goes for an actor anchored at `anchor_m` (world x, z; the camera's
/// RootMeasurement::anchor_m): `trained_crop` is the crop for the anchor at root.crop_anchor_m; the
/// crop moves with the anchor's projection and scales with its depth ratio about it; with
/// root.crops_follow_root 2 and `foot_row_px` >= 0 it also moves by the feet's row minus the
/// projection of (anchor, root.foot_height_m[camera]). Rounded to whole pixels, then pushed back
/// inside the image where it passes an edge (keeping its size, cut to the image when larger).
/// Deterministic (the same on every platform for the same inputs). kBadValue "root crop (camera)"
/// for an anchor behind the camera or a degenerate crop.
[[nodiscard]] Status root_crop(const BlobCamera& camera, int32_t camera_index, const PixelBox& trained_crop,
                               const BlobRoot& root, const float* anchor_m, float foot_row_px, PixelBox& out);

/// The trainer's side of crops_follow_root 2: the world height at `anchor_m` (x, z) whose
/// projection in `camera` lies on image row `foot_row_px` (bisection over ±10 m). kBadValue
/// "root foot row (camera)" when no height there projects onto that row.
[[nodiscard]] Status root_foot_height(const BlobCamera& camera, int32_t camera_index, const float* anchor_m,
                                      float foot_row_px, float& height_m);

}  // namespace mocap
