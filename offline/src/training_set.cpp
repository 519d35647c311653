#include "mocap/offline/training_set.h"

#include <mutex>

#include "mocap/capacity.h"
#include "mocap/preprocess.h"
#include "mocap/sim/error.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/skinning.h"

namespace mocap::offline {

TrainingSet render_training_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                int32_t threads, bool progress, const sim::NoiseSpec* noise, NoiseTarget flips_on,
                                const RenderSetOptions& options) {
  TrainingSet set;
  set.crops = options.crops;
  set.bit_order = options.bit_order;
  set.mask_cleanup = options.mask_cleanup;
  if (!options.sample_noise.empty() && (noise != nullptr || options.sample_noise.size() != pose_set.poses.size()))
    throw sim::Error("render_training_set: per-sample noise needs one spec per pose and no common noise");
  if (!known_mask_cleanup(options.mask_cleanup))
    throw sim::Error("render_training_set: unknown mask clean-up " + std::to_string(options.mask_cleanup));
  set.n = static_cast<int32_t>(pose_set.poses.size());
  set.cameras = static_cast<int32_t>(rig.cameras.size());
  if (set.n < 1) throw sim::Error("pose set '" + pose_set.spec + "' is empty");
  if (set.cameras < 1 || set.cameras > kMaxCameras)
    throw sim::error_at(rig.source_path, 0, "the rig has " + std::to_string(set.cameras) +
                                                " cameras; the firmware takes 1.." + std::to_string(kMaxCameras));
  set.words_per_image = words_per_image(set.cameras);
  if (!set.crops.empty() && set.crops.size() != rig.cameras.size())
    throw sim::Error("render_training_set: " + std::to_string(set.crops.size()) + " crops for " +
                     std::to_string(rig.cameras.size()) + " cameras");
  if (!set.bit_order.empty() && set.bit_order.size() != rig.cameras.size() * kTileBits)
    throw sim::Error("render_training_set: a bit order of " + std::to_string(set.bit_order.size()) + " bits for " +
                     std::to_string(rig.cameras.size()) + " cameras");
  if (!options.coverage_parts.empty() && set.crops.empty())
    throw sim::Error("render_training_set: part coverage needs fixed crops");
  set.parts = options.coverage_parts;
  const size_t bits = static_cast<size_t>(set.cameras) * kTileBits;
  set.part_coverage.assign(set.parts.size() * bits, 0);
  // Body part id -> part index (or -1).
  std::vector<int32_t> part_of(256, -1);
  for (size_t g = 0; g < set.parts.size(); ++g)
    for (uint8_t id : set.parts[g].body_parts) part_of[id] = static_cast<int32_t>(g);
  std::mutex coverage_mutex;
  const bool follow = options.root && options.root->crops_follow_root != 0;
  if (follow && set.crops.empty()) throw sim::Error("render_training_set: crops that follow the root need fixed crops");
  std::vector<PixelBox> frame_crops(set.crops.empty() ? 0 : static_cast<size_t>(set.n) * set.cameras);  // per frame
  for (const std::string& name : pose_set.active_joints)
    set.active_joints.push_back(body.skeleton.require(name, pose_set.spec));
  if (set.active_joints.empty()) throw sim::Error("pose set '" + pose_set.spec + "' has no active joint");
  set.images.assign(static_cast<size_t>(set.n) * set.words_per_image, 0);
  set.poses.resize(set.n, 6 * static_cast<Eigen::Index>(set.active_joints.size()));
  for (int32_t i = 0; i < set.n; ++i)
    set.poses.row(i) = pose_vector(pose_set.poses[static_cast<size_t>(i)], set.active_joints).transpose();
  set.pose_features = segment_end_features(body, set.active_joints, set.poses);
  for (const sim::Pose& pose : pose_set.poses) set.root_truth.push_back(sim::placement_truth(body, pose));
  if (options.root) {
    if (options.root_cameras.size() != rig.cameras.size())
      throw sim::Error("render_training_set: " + std::to_string(options.root_cameras.size()) + " root cameras for " +
                       std::to_string(rig.cameras.size()) + " cameras");
    set.root = options.root;
    set.root_measurements.assign(static_cast<size_t>(set.n), RootMeasurement{});
    set.root_status.assign(static_cast<size_t>(set.n), ok_status());
  }

  const sim::PositionsFn positions = [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
    sim::skin(body, pose_set.poses[static_cast<size_t>(frame)], out);
  };
  const sim::FrameFn preprocess = [&](int32_t frame, std::vector<sim::CameraImage>& images) {
    FrameView views[kMaxCameras];
    sim::NoiseSpec frame_noise = !options.sample_noise.empty() ? options.sample_noise[static_cast<size_t>(frame)]
                                 : noise                       ? *noise
                                                               : sim::NoiseSpec{};
    if (flips_on == NoiseTarget::kTile) frame_noise.flip_fraction = 0;
    if (frame_noise.any_image_noise())
      for (int32_t c = 0; c < set.cameras; ++c) {
        std::mt19937_64 rng = sim::noise_rng(frame_noise.seed, static_cast<uint64_t>(frame), static_cast<uint64_t>(c));
        sim::CameraImage& im = images[static_cast<size_t>(c)];
        apply_silhouette_noise(frame_noise, im.mask, im.width_px, im.height_px, rng);
      }
    for (int32_t c = 0; c < set.cameras; ++c)
      views[c] = FrameView{images[static_cast<size_t>(c)].mask.data(), images[static_cast<size_t>(c)].width_px,
                           images[static_cast<size_t>(c)].height_px, images[static_cast<size_t>(c)].width_px};
    PixelBox* crops = set.crops.empty() ? nullptr : frame_crops.data() + static_cast<size_t>(frame) * set.cameras;
    for (int32_t c = 0; crops != nullptr && c < set.cameras; ++c) crops[c] = set.crops[static_cast<size_t>(c)];
    if (options.root) {
      Status& root_status = set.root_status[static_cast<size_t>(frame)];
      const RootMeasurement& measurement = set.root_measurements[static_cast<size_t>(frame)];
      root_status = measure_root(views, set.cameras, options.root_cameras.data(), *options.root, 1,
                                 set.root_measurements[static_cast<size_t>(frame)]);
      // The device's crops (Estimator::estimate); a frame whose root is not seen keeps the rig's
      // crops here and counts as the device's drop (root_status).
      for (int32_t c = 0; follow && root_status.ok() && c < set.cameras; ++c)
        root_status = root_crop(options.root_cameras[static_cast<size_t>(c)], c, set.crops[static_cast<size_t>(c)],
                                *options.root, measurement.anchor_m[c], measurement.foot_row_px[c], crops[c]);
      if (!root_status.ok())
        for (int32_t c = 0; crops != nullptr && c < set.cameras; ++c) crops[c] = set.crops[static_cast<size_t>(c)];
    }
    const Status status = preprocess_frames(views, set.cameras, 1,
                                            set.images.data() + static_cast<size_t>(frame) * set.words_per_image, crops,
                                            set.bit_order.empty() ? nullptr : set.bit_order.data(),
                                            static_cast<MaskCleanup>(set.mask_cleanup));
    if (!status.ok()) {
      char message[160];
      throw sim::Error("pose " + std::to_string(frame) + " of '" + pose_set.spec +
                       "': preprocessing failed: " + status.format(message, sizeof message));
    }
    if (noise && flips_on == NoiseTarget::kTile && noise->flip_fraction > 0) {
      // A stream of its own (camera index m), so box noise and tile flips never share draws.
      std::mt19937_64 rng = sim::noise_rng(noise->seed, static_cast<uint64_t>(frame), static_cast<uint64_t>(set.cameras));
      flip_tile_bits(set.images.data() + static_cast<size_t>(frame) * set.words_per_image, set.cameras * kTileBits,
                     noise->flip_fraction, rng);
    }
  };
  // Which tile bits each part covers in this frame: a pixel belongs to the cell its left/top edge
  // falls in (the area resize of preprocess_tile, to the pixel).
  const sim::FrameFn coverage = [&](int32_t frame, std::vector<sim::CameraImage>& images) {
    preprocess(frame, images);
    if (set.parts.empty()) return;
    std::vector<uint8_t> hit(set.parts.size() * bits, 0);
    for (int32_t c = 0; c < set.cameras; ++c) {
      const sim::CameraImage& im = images[static_cast<size_t>(c)];
      const PixelBox& b = frame_crops[static_cast<size_t>(frame) * set.cameras + c];
      const int32_t bw = b.x1 - b.x0 + 1, bh = b.y1 - b.y0 + 1;
      for (int32_t y = b.y0; y <= b.y1; ++y)
        for (int32_t x = b.x0; x <= b.x1; ++x) {
          const int32_t g = part_of[im.part[static_cast<size_t>(y) * im.width_px + x]];
          if (g < 0) continue;
          const int32_t r = (y - b.y0) * kTileSide / bh, col = (x - b.x0) * kTileSide / bw;
          hit[static_cast<size_t>(g) * bits + (static_cast<size_t>(r) * set.cameras + c) * kTileSide + col] = 1;
        }
    }
    std::lock_guard<std::mutex> lock(coverage_mutex);
    for (size_t i = 0; i < hit.size(); ++i) set.part_coverage[i] += hit[i];
  };
  sim::RenderOptions render_options;
  render_options.parts = !set.parts.empty();
  sim::RenderRunOptions run;
  run.threads = threads;
  run.progress = progress;
  run.label = "render";
  set.render_s = sim::render_frames(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), body.triangle_part,
                                    render_options, set.n, positions, coverage, {}, run);
  return set;
}

LleProblem lle_problem(const TrainingSet& set) {
  LleProblem problem;
  problem.images = set.images.data();
  problem.n = set.n;
  problem.words_per_image = set.words_per_image;
  problem.cameras = set.cameras;
  problem.poses = set.poses;
  problem.pose_features = set.pose_features;
  return problem;
}

}  // namespace mocap::offline
