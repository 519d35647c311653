#include "mocap/offline/training_set.h"

#include <algorithm>

#include "mocap/capacity.h"
#include "mocap/preprocess.h"
#include "mocap/sim/error.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/skinning.h"

namespace mocap::offline {

Eigen::VectorXd pose_vector(const sim::Pose& pose, const std::vector<int32_t>& active_joints) {
  Eigen::VectorXd v(6 * static_cast<Eigen::Index>(active_joints.size()));
  for (size_t a = 0; a < active_joints.size(); ++a) {
    const Eigen::Matrix3d r = pose.local_rotation.at(static_cast<size_t>(active_joints[a])).toRotationMatrix();
    const Eigen::Index o = 6 * static_cast<Eigen::Index>(a);
    v.segment<3>(o) = r.col(0);
    v.segment<3>(o + 3) = r.col(1);
  }
  return v;
}

namespace {

struct Box {
  int32_t x0, y0, x1, y1;  // inclusive
};

// Copies the box of `mask` out, runs `f` on the crop, writes it back.
template <class F>
void on_crop(std::vector<uint8_t>& mask, int32_t width, const Box& b, F&& f) {
  const int32_t w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
  std::vector<uint8_t> crop(static_cast<size_t>(w) * h);
  for (int32_t y = 0; y < h; ++y)
    std::copy_n(mask.begin() + (static_cast<ptrdiff_t>(b.y0 + y) * width + b.x0), w, crop.begin() + static_cast<ptrdiff_t>(y) * w);
  f(crop, w, h);
  for (int32_t y = 0; y < h; ++y)
    std::copy_n(crop.begin() + static_cast<ptrdiff_t>(y) * w, w, mask.begin() + (static_cast<ptrdiff_t>(b.y0 + y) * width + b.x0));
}

}  // namespace

void apply_silhouette_noise(const sim::NoiseSpec& noise, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                            std::mt19937_64& rng) {
  Box box{width, height, -1, -1};
  for (int32_t y = 0; y < height; ++y)
    for (int32_t x = 0; x < width; ++x)
      if (mask[static_cast<size_t>(y) * width + x]) {
        box.x0 = std::min(box.x0, x);
        box.y0 = std::min(box.y0, y);
        box.x1 = std::max(box.x1, x);
        box.y1 = std::max(box.y1, y);
      }
  if (box.x1 < 0) return;  // empty: preprocessing reports it
  const int32_t grow = noise.dilate_px;
  const Box grown{std::max(0, box.x0 - grow), std::max(0, box.y0 - grow), std::min(width - 1, box.x1 + grow),
                  std::min(height - 1, box.y1 + grow)};
  on_crop(mask, width, grown, [&](std::vector<uint8_t>& crop, int32_t w, int32_t h) {
    if (noise.blob_count > 0) sim::remove_blobs(crop, w, h, noise.blob_count, noise.blob_radius_px, rng);
    if (noise.erode_px > 0) sim::erode(crop, w, h, noise.erode_px);
    if (noise.dilate_px > 0) sim::dilate(crop, w, h, noise.dilate_px);
  });
  if (noise.flip_fraction > 0)
    on_crop(mask, width, box, [&](std::vector<uint8_t>& crop, int32_t, int32_t) {
      sim::flip_pixels(crop, noise.flip_fraction, rng);
    });
}

void flip_tile_bits(uint64_t* packed, int32_t bits, double fraction, std::mt19937_64& rng) {
  std::bernoulli_distribution flip(fraction);
  for (int32_t b = 0; b < bits; ++b)
    if (flip(rng)) packed[b / 64] ^= uint64_t{1} << (b % 64);
}

TrainingSet render_training_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                int32_t threads, bool progress, const sim::NoiseSpec* noise, NoiseTarget flips_on) {
  TrainingSet set;
  set.n = static_cast<int32_t>(pose_set.poses.size());
  set.cameras = static_cast<int32_t>(rig.cameras.size());
  if (set.n < 1) throw sim::Error("pose set '" + pose_set.spec + "' is empty");
  if (set.cameras < 1 || set.cameras > kMaxCameras)
    throw sim::error_at(rig.source_path, 0, "the rig has " + std::to_string(set.cameras) +
                                                " cameras; the firmware takes 1.." + std::to_string(kMaxCameras));
  set.words_per_image = words_per_image(set.cameras);
  for (const std::string& name : pose_set.active_joints)
    set.active_joints.push_back(body.skeleton.require(name, pose_set.spec));
  if (set.active_joints.empty()) throw sim::Error("pose set '" + pose_set.spec + "' has no active joint");
  set.images.assign(static_cast<size_t>(set.n) * set.words_per_image, 0);
  set.poses.resize(set.n, 6 * static_cast<Eigen::Index>(set.active_joints.size()));
  for (int32_t i = 0; i < set.n; ++i)
    set.poses.row(i) = pose_vector(pose_set.poses[static_cast<size_t>(i)], set.active_joints).transpose();

  const sim::PositionsFn positions = [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
    sim::skin(body, pose_set.poses[static_cast<size_t>(frame)], out);
  };
  const sim::FrameFn preprocess = [&](int32_t frame, std::vector<sim::CameraImage>& images) {
    FrameView views[kMaxCameras];
    sim::NoiseSpec frame_noise = noise ? *noise : sim::NoiseSpec{};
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
    const Status status = preprocess_frames(views, set.cameras, 1,
                                            set.images.data() + static_cast<size_t>(frame) * set.words_per_image);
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
  sim::RenderRunOptions run;
  run.threads = threads;
  run.progress = progress;
  run.label = "render";
  set.render_s = sim::render_frames(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), body.triangle_part,
                                    sim::RenderOptions{}, set.n, positions, preprocess, {}, run);
  return set;
}

LleProblem lle_problem(const TrainingSet& set) {
  LleProblem problem;
  problem.images = set.images.data();
  problem.n = set.n;
  problem.words_per_image = set.words_per_image;
  problem.cameras = set.cameras;
  problem.poses = set.poses;
  return problem;
}

}  // namespace mocap::offline
