// The root estimate's learned stage (firmware root.h), fitted on a placed training set: the shin
// band from the body, the yaw regression and the pelvis offset from the set's measurements.
#pragma once

#include <vector>

#include "mocap/blob.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/camera.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/rig.h"

namespace mocap::offline {

/// A BlobRoot without its learned stage: world heights between the rest body's ankles and knees
/// (the shins, which no arm reaches), the pelvis height and the reference root at the rest pelvis
/// (the centre spot), the trained area of `placement` around it (a fixed placement's area reaches
/// its offset and turn) and the margins beyond it. Throws sim::Error when the body has no
/// lowerleg01.L / foot.L joints.
BlobRoot root_band(const sim::Body& body, const sim::PlacementSpec& placement);

/// `band` completed from `set` (rendered with RenderSetOptions::root = band): the pelvis height, the yaw by least squares on root_yaw_features, and
/// the pelvis offset as the mean of (pelvis − legs' centre) in each sample's own frame. Throws
/// sim::Error naming the sample when a training sample's measurement failed.
BlobRoot fit_root(const TrainingSet& set, const BlobRoot& band);

/// The poses of the root regression's own renders: n of the n `poses`, clamped to
/// kRootSetMinPoses..kRootSetMaxPoses, spread evenly (repeated when there are fewer).
inline constexpr size_t kRootSetMinPoses = 200, kRootSetMaxPoses = 800;
sim::PoseSet root_set_poses(const sim::PoseSet& poses);

/// The root regression's own renders: `poses` (unplaced; root_set_poses) each moved at random over
/// the area the estimate accepts (`band`'s trained area and margin) and turned at random within
/// ±(the trained yaw and margin + kRootSetYawHeadroomDeg), so that a model trained without turns
/// still measures one, and refuses it past the margin. Measured as the device measures them
/// (`band`'s shin band, the rig's cameras; `masks`: the noise every mask gets, the rig's outline);
/// only their root measurements and truths are meant to be used (their tiles are the silhouette's
/// box).
inline constexpr double kRootSetYawHeadroomDeg = 10.0;
TrainingSet render_root_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& poses, const BlobRoot& band,
                            int32_t threads, const sim::NoiseSpec* masks = nullptr);

/// Makes `root`'s crops follow the root and the feet (crops_follow_root 2): the crop anchor is where
/// measure_root puts the legs of `centre_pose` (on the centre spot, facing +Z) rendered in `rig`,
/// at the pelvis height, and each camera's foot height the one its feet's row there gives. Throws
/// sim::Error when a camera does not see the centre pose's band or feet.
void set_crops_follow_root(BlobRoot& root, const sim::Rig& rig, const sim::Body& body, const sim::Pose& centre_pose,
                           int32_t threads);

/// A simulator camera as a blob camera record (no crop).
BlobCamera blob_camera(const sim::Camera& camera);
std::vector<BlobCamera> blob_cameras(const std::vector<sim::Camera>& cameras);

}  // namespace mocap::offline
