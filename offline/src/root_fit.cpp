#include "mocap/offline/root_fit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "blob_writer.h"
#include "mocap/pose.h"
#include "mocap/root.h"
#include "mocap/sim/error.h"

namespace mocap::offline {
namespace {

// How far beyond the trained placements an estimate is still taken: about the root's own error
// budget on top of a placement grid's spacing. Further out the model has no images of the actor.
constexpr float kAreaMarginM = 0.10f;
constexpr float kYawMarginRad = static_cast<float>(5.0 * 3.14159265358979323846 / 180.0);

}  // namespace

BlobRoot root_band(const sim::Body& body, const sim::PlacementSpec& placement) {
  const std::vector<Eigen::Vector3d> heads = sim::rest_heads_m(body.skeleton);
  const int32_t knee = body.skeleton.require("lowerleg01.L", "root band");
  const int32_t ankle = body.skeleton.require("foot.L", "root band");
  BlobRoot root{};
  // Clear of the knee (a hand can hang to mid-thigh) and of the foot (its silhouette turns with the foot).
  root.band_high_m = static_cast<float>(heads[static_cast<size_t>(knee)].y() - 0.06);
  root.band_low_m = static_cast<float>(heads[static_cast<size_t>(ankle)].y() + 0.08);
  root.pelvis_height_m = static_cast<float>(heads[0].y());
  for (int c = 0; c < 3; ++c) root.reference_root_m[c] = static_cast<float>(heads[0][c]);
  const double deg = 3.14159265358979323846 / 180.0;
  if (placement.kind == sim::PlacementSpec::Kind::kRandom) {
    root.area_half_m[0] = root.area_half_m[1] = static_cast<float>(placement.area_m / 2);
    root.yaw_half_rad = static_cast<float>(placement.yaw_range_deg * deg);
  } else if (placement.kind == sim::PlacementSpec::Kind::kFixed) {
    root.area_half_m[0] = static_cast<float>(std::abs(placement.x_m));
    root.area_half_m[1] = static_cast<float>(std::abs(placement.z_m));
    root.yaw_half_rad = static_cast<float>(std::abs(placement.yaw_deg) * deg);
  }
  root.area_margin_m = kAreaMarginM;
  root.yaw_margin_rad = kYawMarginRad;
  return root;
}

BlobRoot fit_root(const TrainingSet& set, const BlobRoot& band) {
  if (set.root_measurements.size() != static_cast<size_t>(set.n) || set.root_truth.size() != static_cast<size_t>(set.n))
    throw sim::Error("fit_root: the training set has no root measurements");
  for (int32_t i = 0; i < set.n; ++i)
    if (!set.root_status[static_cast<size_t>(i)].ok()) {
      char message[160];
      throw sim::Error("training sample " + std::to_string(i) + ": the root band is not seen: " +
                       set.root_status[static_cast<size_t>(i)].format(message, sizeof message));
    }
  BlobRoot root = band;
  double height = 0;
  for (const sim::PlacementTruth& t : set.root_truth) height += t.root_position_m.y() / set.n;
  root.pelvis_height_m = static_cast<float>(height);

  const int32_t features = root_yaw_feature_count(set.cameras);
  root.yaw_feature_count = static_cast<uint32_t>(features);
  Eigen::MatrixXd a(set.n, features);
  Eigen::VectorXd yaw(set.n);
  float row[kBlobRootMaxYawFeatures];
  for (int32_t i = 0; i < set.n; ++i) {
    root_yaw_features(set.root_measurements[static_cast<size_t>(i)], row);
    for (int32_t f = 0; f < features; ++f) a(i, f) = row[f];
    yaw(i) = set.root_truth[static_cast<size_t>(i)].root_yaw_rad;
  }
  // A small ridge keeps the solve defined when the set has one yaw or one placement (a centre-only
  // model: its features do not vary, and the fit is its mean yaw).
  Eigen::MatrixXd normal = a.transpose() * a;
  normal.diagonal().array() += 1e-9 * normal.trace() + 1e-12;
  const Eigen::VectorXd coefficients = normal.ldlt().solve(a.transpose() * yaw);
  for (int32_t f = 0; f < features; ++f) root.yaw_coefficients[f] = static_cast<float>(coefficients(f));

  double ox = 0, oz = 0;
  for (int32_t i = 0; i < set.n; ++i) {
    const sim::PlacementTruth& t = set.root_truth[static_cast<size_t>(i)];
    const RootMeasurement& m = set.root_measurements[static_cast<size_t>(i)];
    const double dx = t.root_position_m.x() - m.legs_m[0], dz = t.root_position_m.z() - m.legs_m[1];
    const double c = std::cos(t.root_yaw_rad), s = std::sin(t.root_yaw_rad);
    // The inverse turn of estimate_root's: world (dx, dz) back into the actor's frame.
    ox += (c * dx - s * dz) / set.n;
    oz += (s * dx + c * dz) / set.n;
  }
  root.offset_body_m[0] = static_cast<float>(ox);
  root.offset_body_m[1] = static_cast<float>(oz);
  return root;
}

sim::PoseSet root_set_poses(const sim::PoseSet& poses) {
  if (poses.poses.empty()) throw sim::Error("root_set_poses: no poses");
  sim::PoseSet set;
  set.spec = poses.spec + " (the root's own renders)";
  set.active_joints = poses.active_joints;
  const size_t n = poses.poses.size();
  const size_t count = std::clamp<size_t>(n, kRootSetMinPoses, kRootSetMaxPoses);
  for (size_t i = 0; i < count; ++i) set.poses.push_back(poses.poses[(i * n) / count]);
  return set;
}

TrainingSet render_root_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& poses, const BlobRoot& band,
                            int32_t threads, const sim::NoiseSpec* masks) {
  sim::PoseSet set = poses;
  sim::PlacementSpec spread;
  spread.kind = sim::PlacementSpec::Kind::kRandom;
  const float half = band.area_half_m[0] > band.area_half_m[1] ? band.area_half_m[0] : band.area_half_m[1];
  spread.area_m = 2.0 * (half + band.area_margin_m);
  spread.yaw_range_deg = (band.yaw_half_rad + band.yaw_margin_rad) * kDegreesPerRadian + kRootSetYawHeadroomDeg;
  spread.seed = 0x726f6f74;  // "root": its own draws, apart from any training placement
  sim::apply_placement(spread, body, set);
  RenderSetOptions options;
  options.root = band;
  options.root->crops_follow_root = 0;  // measured only: the tiles are not used
  options.root_cameras = blob_cameras(rig.cameras);
  return render_training_set(rig, body, set, threads, false, masks, NoiseTarget::kSilhouetteBox, options);
}

void set_crops_follow_root(BlobRoot& root, const sim::Rig& rig, const sim::Body& body, const sim::Pose& centre_pose,
                           int32_t threads) {
  sim::PoseSet one;
  one.spec = "the centre pose";
  one.poses = {centre_pose};
  one.active_joints = {body.skeleton.names[0]};
  RenderSetOptions options;
  options.root = root;
  options.root_cameras = blob_cameras(rig.cameras);
  const TrainingSet centre = render_training_set(rig, body, one, threads, false, nullptr, NoiseTarget::kSilhouetteBox, options);
  if (!centre.root_status[0].ok()) {
    char message[160];
    throw sim::Error("the centre spot's root band is not seen: " + std::string(centre.root_status[0].format(message, sizeof message)));
  }
  const RootMeasurement& measured = centre.root_measurements[0];
  root.crops_follow_root = 2;
  root.crop_anchor_m[0] = measured.legs_m[0];
  root.crop_anchor_m[1] = root.pelvis_height_m;
  root.crop_anchor_m[2] = measured.legs_m[1];
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const int32_t camera = static_cast<int32_t>(c);
    char message[160];
    if (measured.foot_row_px[c] < 0)
      throw sim::Error("camera " + rig.cameras[c].name + " does not show the feet on the centre spot (its crop cannot follow them)");
    const Status st = root_foot_height(options.root_cameras[c], camera, measured.anchor_m[c], measured.foot_row_px[c],
                                       root.foot_height_m[c]);
    if (!st.ok()) throw sim::Error("camera " + rig.cameras[c].name + ": " + st.format(message, sizeof message));
  }
}

BlobCamera blob_camera(const sim::Camera& c) {
  double matrix[9], distortions[5], camera_from_world[12];
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) matrix[r * 3 + col] = c.intrinsics(r, col);
  for (int i = 0; i < 5; ++i) distortions[i] = c.distortion[static_cast<size_t>(i)];
  const Eigen::Matrix<double, 3, 4> rt = c.camera_from_world.matrix().topRows<3>();
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 4; ++col) camera_from_world[r * 4 + col] = rt(r, col);
  return make_blob_camera(c.name, static_cast<uint32_t>(c.width_px), static_cast<uint32_t>(c.height_px), matrix,
                          distortions, camera_from_world);
}

std::vector<BlobCamera> blob_cameras(const std::vector<sim::Camera>& cameras) {
  std::vector<BlobCamera> out;
  for (const sim::Camera& c : cameras) out.push_back(blob_camera(c));
  return out;
}

}  // namespace mocap::offline
