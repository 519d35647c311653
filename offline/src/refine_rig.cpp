// The camera search of mocap-refine-rig (refine_rig.h).
//
// A correction is six numbers per camera: a rotation vector a about the pivot P (the body's centre
// in the believed camera's frame) and a translation t, x_corrected = R(a)·(x − P) + P + t. About
// the pivot, a pan or tilt orbits the camera around the actor and barely moves the silhouette,
// while t shifts and scales it: the axes of the search are then nearly independent, where a
// rotation about the camera centre and a sideways move shift the silhouette alike.
//
// The search is a direct search per camera, all cameras at once: each iteration renders ± one
// and ± three steps along six directions (the axes first, then a random orthonormal basis each
// iteration, so that no valley stays oblique to every direction tried; the longer steps get over
// the small bumps a pixel grid leaves in the counts) and along the recent moves, over the
// level's frames; it moves to the candidate with the fewest XOR pixels if that lowers the count
// and doubles the step, or else halves it, until the step is below the level's last. Levels go
// from a quarter of the resolution on a few frames to the full resolution on all of them.
//
// Later rounds estimate the poses again from the captured masks mapped into the believed cameras
// (the corrections' homography through the plane of the pivot, perpendicular to the optical axis):
// the model was trained on what the believed cameras see, so its poses improve with the cameras.
#include "mocap/offline/refine_rig.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <random>
#include <thread>

#include "mocap/capacity.h"
#include "mocap/estimator.h"
#include "mocap/frame_stream.h"
#include "mocap/offline/exr_frames.h"
#include "mocap/offline/silhouette_agreement.h"
#include "mocap/preprocess.h"
#include "mocap/sim/error.h"
#include "mocap/sim/exr.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/skinning.h"

namespace mocap::offline {

namespace {

constexpr double kDeg = M_PI / 180.0;
// The search's last step at full resolution, as a fraction of the first.
constexpr double kLastStep = 0.004;

// The correction of parameters x (a: rad, t: m) about the pivot P (camera frame, m).
Eigen::Isometry3d correction_of(const std::array<double, 6>& x, const Eigen::Vector3d& pivot) {
  const Eigen::Vector3d a(x[0], x[1], x[2]);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = sim::rotation_from_rodrigues(a);
  out.translation() = pivot - out.linear() * pivot + Eigen::Vector3d(x[3], x[4], x[5]);
  return out;
}

// One resolution level: the believed cameras and the captured masks at 1/scale, on some frames.
struct Level {
  int32_t scale = 1;
  std::vector<int32_t> frames;                        // indices into the estimated frames
  std::vector<sim::Camera> cameras;                   // believed, scaled
  std::vector<std::vector<std::vector<uint8_t>>> masks;  // [level frame][camera]
  std::vector<std::vector<int64_t>> person_px;        // [level frame][camera]
};

// Renders every candidate correction of every camera over a level's frames and counts each one's
// XOR and union with the captured masks. candidates[c][k] is applied as correction · believed.
class Scorer {
 public:
  /// `moving_part[id]`: body part `id` moves with the estimated joints; pixels where such a part
  /// is rendered are left out of the counts (a wrong limb estimate would pull the camera).
  Scorer(const sim::Rig& believed, const sim::Body& body, std::vector<bool> moving_part, int32_t threads)
      : believed_(believed), body_(body), moving_part_(std::move(moving_part)), threads_(threads) {}

  void set_level(const Level* level) {
    level_ = level;
    renderers_.clear();
    renderers_.resize(static_cast<size_t>(threads_));
    images_.assign(static_cast<size_t>(threads_), sim::CameraImage{});
  }

  // result[c][k] for candidates[c][k]; positions[f] are the skinned vertices of estimated frame f.
  std::vector<std::vector<Agreement>> score(const std::vector<std::vector<Eigen::Isometry3d>>& candidates,
                                            const std::vector<std::vector<Eigen::Vector3f>>& positions) {
    const Level& level = *level_;
    const size_t m = level.cameras.size();
    std::vector<std::vector<std::vector<Agreement>>> per_thread(
        static_cast<size_t>(threads_), std::vector<std::vector<Agreement>>(m));
    for (auto& t : per_thread)
      for (size_t c = 0; c < m; ++c) t[c].assign(candidates[c].size(), Agreement{});
    parallel_for(threads_, static_cast<int32_t>(level.frames.size()), [&](int32_t thread, int32_t i) {
      std::unique_ptr<sim::Renderer>& renderer = renderers_[static_cast<size_t>(thread)];
      if (!renderer) {
        sim::Rig rig = believed_;
        rig.cameras = level.cameras;
        sim::RenderOptions render;
        render.parts = true;
        renderer = std::make_unique<sim::Renderer>(rig, body_.triangles, static_cast<uint32_t>(body_.vertex_count()),
                                                   body_.triangle_part, render);
      }
      renderer->update_geometry(positions[static_cast<size_t>(level.frames[static_cast<size_t>(i)])]);
      sim::CameraImage& image = images_[static_cast<size_t>(thread)];
      for (size_t c = 0; c < m; ++c) {
        const std::vector<uint8_t>& captured = level.masks[static_cast<size_t>(i)][c];
        const int64_t captured_px = level.person_px[static_cast<size_t>(i)][c];
        for (size_t k = 0; k < candidates[c].size(); ++k) {
          sim::Camera camera = level.cameras[c];
          camera.camera_from_world = candidates[c][k] * camera.camera_from_world;
          renderer->set_camera(static_cast<int32_t>(c), camera);
          renderer->render_camera(static_cast<int32_t>(c), image);
          per_thread[static_cast<size_t>(thread)][c][k] += agreement(image, captured, captured_px, &moving_part_);
        }
      }
      for (size_t c = 0; c < m; ++c) renders_ += static_cast<int64_t>(candidates[c].size());
    });
    std::vector<std::vector<Agreement>> out = per_thread[0];
    for (size_t t = 1; t < per_thread.size(); ++t)
      for (size_t c = 0; c < m; ++c)
        for (size_t k = 0; k < out[c].size(); ++k) out[c][k] += per_thread[t][c][k];
    return out;
  }

  int64_t renders() const { return renders_; }

 private:
  const sim::Rig& believed_;
  const sim::Body& body_;
  std::vector<bool> moving_part_;
  int32_t threads_;
  const Level* level_ = nullptr;
  std::vector<std::unique_ptr<sim::Renderer>> renderers_;
  std::vector<sim::CameraImage> images_;
  std::atomic<int64_t> renders_{0};
};

Level make_level(const sim::Rig& believed, const std::vector<std::vector<std::vector<uint8_t>>>& masks,
                 const std::vector<int32_t>& frames, int32_t scale) {
  Level level;
  level.scale = scale;
  level.frames = frames;
  for (const sim::Camera& camera : believed.cameras) level.cameras.push_back(scaled_camera(camera, scale));
  for (int32_t f : frames) {
    std::vector<std::vector<uint8_t>> row;
    std::vector<int64_t> counts;
    for (size_t c = 0; c < believed.cameras.size(); ++c) {
      const sim::Camera& camera = believed.cameras[c];
      row.push_back(scaled_mask(masks[static_cast<size_t>(f)][c], camera.width_px, camera.height_px, scale));
      counts.push_back(std::count_if(row.back().begin(), row.back().end(), [](uint8_t v) { return v != 0; }));
    }
    level.masks.push_back(std::move(row));
    level.person_px.push_back(std::move(counts));
  }
  return level;
}

// The estimated poses of the frames that give one, as skinned vertex positions; `used` receives
// which captured frames those are.
std::vector<std::vector<Eigen::Vector3f>> estimate_poses(const BlobView& blob, const sim::Body& body,
                                                         const std::vector<std::vector<std::vector<uint8_t>>>& masks,
                                                         const std::vector<int32_t>& width, const std::vector<int32_t>& height,
                                                         std::vector<int32_t>& used) {
  if (blob.model.pose_encoding != kPoseEncodingRot6d)
    throw sim::Error("blob pose_encoding = " + std::to_string(blob.model.pose_encoding) +
                     ": the refinement renders joint rotations, which only the 6-D encoding gives");
  std::vector<int32_t> joints;
  for (int32_t j = 0; j < blob.joint_count; ++j)
    if (blob.joints[j].active) joints.push_back(body.skeleton.require(blob.joints[j].name, "the blob's skeleton"));
  const auto estimator = std::make_unique<Estimator>();
  EstimatorConfig config;
  config.method = Estimator::default_method(blob);
  config.filter = false;
  if (const Status s = estimator->init(blob, config); !s.ok()) {
    char message[160];
    throw sim::Error(std::string("estimator: ") + s.format(message, sizeof message));
  }
  const auto estimate = std::make_unique<Estimate>();
  std::vector<std::vector<Eigen::Vector3f>> positions;
  used.clear();
  const int32_t m = static_cast<int32_t>(width.size());
  for (size_t f = 0; f < masks.size(); ++f) {
    FrameView views[kMaxCameras];
    for (int32_t c = 0; c < m; ++c)
      views[c] = FrameView{masks[f][static_cast<size_t>(c)].data(), width[static_cast<size_t>(c)],
                           height[static_cast<size_t>(c)], width[static_cast<size_t>(c)]};
    // Sequence numbers two apart: every frame is a track of its own (no continuity prior).
    if (!estimator->estimate(views, m, 2 * f, 0, *estimate).ok()) continue;
    sim::Pose pose = sim::rest_pose(body.skeleton);
    for (size_t a = 0; a < joints.size(); ++a) {
      const float* q = estimate->joint_rotations[a];
      pose.local_rotation[static_cast<size_t>(joints[a])] = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    }
    positions.emplace_back();
    sim::skin(body, pose, positions.back());
    used.push_back(static_cast<int32_t>(f));
  }
  return positions;
}

// For each pixel of the believed camera, the captured (true) camera's pixel that sees the same
// point of the pivot's plane (z = depth in the believed camera's frame), or −1 outside its image.
std::vector<int32_t> pixel_map(const sim::Camera& believed, const Eigen::Isometry3d& correction, double depth_m) {
  sim::Camera camera_frame = believed;
  camera_frame.camera_from_world = Eigen::Isometry3d::Identity();
  const std::vector<float> rays = believed.ray_table_camera();
  const size_t pixels = static_cast<size_t>(believed.width_px) * static_cast<size_t>(believed.height_px);
  std::vector<int32_t> out(pixels, -1);
  for (size_t i = 0; i < pixels; ++i) {
    const Eigen::Vector3d point = correction * (depth_m * Eigen::Vector3d(rays[3 * i], rays[3 * i + 1], rays[3 * i + 2]));
    Eigen::Vector2d pixel;
    if (!camera_frame.project(point, pixel)) continue;
    const long x = std::lround(pixel.x()), y = std::lround(pixel.y());
    if (x < 0 || y < 0 || x >= believed.width_px || y >= believed.height_px) continue;
    out[i] = static_cast<int32_t>(y * believed.width_px + x);
  }
  return out;
}

}  // namespace

CapturedFrames read_exr_frames(const std::string& dir, int32_t max_frames) {
  const auto [n, m] = exr_frame_grid(dir);
  CapturedFrames out;
  out.source = dir;
  out.cameras = m;
  for (int32_t f : spread(n, max_frames)) {
    std::vector<std::vector<uint8_t>> row;
    for (int32_t c = 0; c < m; ++c) {
      const std::string path = sim::exr_frame_path(dir, f, static_cast<size_t>(c));
      sim::ExrFrame frame = sim::read_exr(path);
      if (out.width_px.size() < static_cast<size_t>(m)) {
        out.width_px.push_back(frame.image.width_px);
        out.height_px.push_back(frame.image.height_px);
      } else if (frame.image.width_px != out.width_px[static_cast<size_t>(c)] ||
                 frame.image.height_px != out.height_px[static_cast<size_t>(c)]) {
        throw sim::error_at(path, 0, "size " + std::to_string(frame.image.width_px) + "x" +
                                         std::to_string(frame.image.height_px) + " differs from the first frame's " +
                                         std::to_string(out.width_px[static_cast<size_t>(c)]) + "x" +
                                         std::to_string(out.height_px[static_cast<size_t>(c)]));
      }
      row.push_back(std::move(frame.image.mask));
    }
    out.masks.push_back(std::move(row));
  }
  return out;
}

CapturedFrames read_frame_stream(const std::string& path, int32_t max_frames) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw sim::error_at(path, 0, "cannot open the frame stream");
  FrameStreamHeader header{};
  if (!in.read(reinterpret_cast<char*>(&header), sizeof header)) throw sim::error_at(path, 0, "truncated frame stream header");
  if (std::memcmp(header.magic, kFrameStreamMagic, sizeof header.magic) != 0)
    throw sim::error_at(path, 0, "magic is not \"MOCAPSTR\" (not a frame stream)");
  if (header.version != kFrameStreamVersion)
    throw sim::error_at(path, 0, "version = " + std::to_string(header.version) + ", this build reads " +
                                     std::to_string(kFrameStreamVersion));
  if (header.camera_count < 1 || header.camera_count > 4)
    throw sim::error_at(path, 0, "camera_count = " + std::to_string(header.camera_count) + " (1..4)");
  CapturedFrames out;
  out.source = path;
  out.cameras = static_cast<int32_t>(header.camera_count);
  size_t image_bytes = 0;
  for (int32_t c = 0; c < out.cameras; ++c) {
    if (header.width[c] == 0 || header.height[c] == 0)
      throw sim::error_at(path, 0, "camera " + std::to_string(c) + ": size " + std::to_string(header.width[c]) + "x" +
                                       std::to_string(header.height[c]));
    out.width_px.push_back(header.width[c]);
    out.height_px.push_back(header.height[c]);
    image_bytes += size_t(header.width[c]) * header.height[c];
  }
  // First pass: where each record starts (a record's pose length is its own).
  std::vector<std::streamoff> starts;
  for (;;) {
    const std::streamoff at = in.tellg();
    FrameSetRecordHeader record{};
    if (!in.read(reinterpret_cast<char*>(&record), sizeof record)) {
      if (in.gcount() == 0) break;
      throw sim::error_at(path, 0, "record " + std::to_string(starts.size()) + ": truncated header");
    }
    if (std::memcmp(record.magic, kFrameSetMagic, sizeof record.magic) != 0)
      throw sim::error_at(path, 0, "record " + std::to_string(starts.size()) + ": magic is not \"FSET\"");
    if (record.pose_floats > kFrameStreamMaxPoseFloats)
      throw sim::error_at(path, 0, "record " + std::to_string(starts.size()) + ": pose_floats = " +
                                       std::to_string(record.pose_floats) + " (at most " +
                                       std::to_string(kFrameStreamMaxPoseFloats) + ")");
    in.seekg(static_cast<std::streamoff>(4 * size_t(record.pose_floats) + image_bytes), std::ios::cur);
    starts.push_back(at);
  }
  in.clear();
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (starts.empty()) throw sim::error_at(path, 0, "no frame records");
  for (int32_t r : spread(static_cast<int32_t>(starts.size()), max_frames)) {
    FrameSetRecordHeader record{};
    in.seekg(starts[static_cast<size_t>(r)]);
    in.read(reinterpret_cast<char*>(&record), sizeof record);
    const std::streamoff images_at = starts[static_cast<size_t>(r)] + std::streamoff(sizeof record) +
                                     std::streamoff(4 * size_t(record.pose_floats));
    if (images_at + std::streamoff(image_bytes) > size)
      throw sim::error_at(path, 0, "record " + std::to_string(r) + ": truncated masks");
    in.seekg(images_at);
    std::vector<std::vector<uint8_t>> row;
    for (int32_t c = 0; c < out.cameras; ++c) {
      row.emplace_back(size_t(out.width_px[static_cast<size_t>(c)]) * size_t(out.height_px[static_cast<size_t>(c)]));
      if (!in.read(reinterpret_cast<char*>(row.back().data()), static_cast<std::streamsize>(row.back().size())))
        throw sim::error_at(path, 0, "record " + std::to_string(r) + ": truncated masks");
    }
    out.masks.push_back(std::move(row));
  }
  return out;
}

void check_frames(const CapturedFrames& frames, const sim::Rig& rig, const std::string& rig_path, const BlobView& blob,
                  const std::string& blob_path) {
  const int32_t rig_m = static_cast<int32_t>(rig.cameras.size());
  if (static_cast<int32_t>(blob.model.m) != rig_m)
    throw sim::error_at(blob_path, 0, "m = " + std::to_string(blob.model.m) + " cameras, but the rig " + rig_path +
                                          " has " + std::to_string(rig_m));
  check_frames(frames, rig, rig_path);
}

void check_frames(const CapturedFrames& frames, const sim::Rig& rig, const std::string& rig_path) {
  const int32_t rig_m = static_cast<int32_t>(rig.cameras.size());
  if (frames.cameras != rig_m)
    throw sim::error_at(frames.source, 0, std::to_string(frames.cameras) + " cameras, but the rig " + rig_path +
                                              " has " + std::to_string(rig_m));
  for (int32_t c = 0; c < rig_m; ++c) {
    const sim::Camera& camera = rig.cameras[static_cast<size_t>(c)];
    const size_t at = static_cast<size_t>(c);
    if (frames.width_px[at] != camera.width_px || frames.height_px[at] != camera.height_px)
      throw sim::error_at(frames.source, 0, "camera " + std::to_string(c) + " frame size " +
                                                std::to_string(frames.width_px[at]) + "x" +
                                                std::to_string(frames.height_px[at]) + ", but " + rig_path + " " +
                                                camera.name + ".size = [" + std::to_string(camera.width_px) + ", " +
                                                std::to_string(camera.height_px) + "]");
  }
  if (frames.frames() == 0) throw sim::error_at(frames.source, 0, "no frames");
  std::string empty;
  for (int32_t c = 0; c < rig_m; ++c) {
    bool seen = false;
    for (const auto& row : frames.masks) {
      const std::vector<uint8_t>& mask = row[static_cast<size_t>(c)];
      if (std::any_of(mask.begin(), mask.end(), [](uint8_t v) { return v != 0; })) {
        seen = true;
        break;
      }
    }
    if (!seen) empty += (empty.empty() ? "" : ", ") + rig.cameras[static_cast<size_t>(c)].name + " (camera " + std::to_string(c) + ")";
  }
  if (!empty.empty())
    throw sim::error_at(frames.source, 0, "no person in any of the " + std::to_string(frames.frames()) +
                                              " frames of " + empty);
}

std::pair<double, double> camera_error(const sim::Camera& camera, const sim::Camera& truth) {
  const Eigen::Isometry3d e = camera.camera_from_world * truth.camera_from_world.inverse();
  return {Eigen::AngleAxisd(e.linear()).angle() / kDeg, 1e3 * e.translation().norm()};
}

RefineResult refine_rig(const sim::Rig& rig, const BlobView& blob, const sim::Body& body, const CapturedFrames& frames,
                        const RefineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int32_t m = static_cast<int32_t>(rig.cameras.size());
  const size_t mc = static_cast<size_t>(m);
  const int32_t threads =
      std::max<int32_t>(1, options.threads > 0 ? options.threads : static_cast<int32_t>(std::thread::hardware_concurrency()));
  // The pivot: the body's rest centre, in each believed camera's frame.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : body.rest_positions_m) centre += p.cast<double>();
  centre /= std::max<double>(1.0, static_cast<double>(body.rest_positions_m.size()));
  std::vector<Eigen::Vector3d> pivot;
  for (const sim::Camera& camera : rig.cameras) pivot.push_back(camera.camera_from_world * centre);

  std::vector<std::array<double, 6>> x(mc, std::array<double, 6>{});
  std::vector<Eigen::Isometry3d> correction(mc, Eigen::Isometry3d::Identity());
  std::vector<int32_t> used;
  std::vector<std::vector<Eigen::Vector3f>> positions =
      estimate_poses(blob, body, frames.masks, frames.width_px, frames.height_px, used);
  if (positions.empty())
    throw sim::error_at(frames.source, 0, "no frame gives a pose (every frame's estimate failed)");
  // The captured masks of the frames with a pose; the levels index them.
  std::vector<std::vector<std::vector<uint8_t>>> masks;
  for (int32_t f : used) masks.push_back(frames.masks[static_cast<size_t>(f)]);
  const int32_t n = static_cast<int32_t>(masks.size());

  // The parts that move with the estimated joints: each active joint's and its descendants'.
  std::vector<bool> moving_joint(body.skeleton.parent.size(), false);
  for (int32_t j = 0; j < blob.joint_count; ++j)
    if (blob.joints[j].active) moving_joint[static_cast<size_t>(body.skeleton.require(blob.joints[j].name, blob.joints[j].name))] = true;
  std::vector<bool> moving_part(256, false);
  for (size_t j = 0; j < moving_joint.size(); ++j) {
    const int32_t parent = body.skeleton.parent[j];
    if (parent >= 0 && moving_joint[static_cast<size_t>(parent)]) moving_joint[j] = true;  // parents come first
    if (moving_joint[j] && j < body.joint_part_id.size()) moving_part[body.joint_part_id[j]] = true;
  }
  Scorer scorer(rig, body, moving_part, threads);
  RefineResult result;
  result.cameras.resize(mc);
  const Level full = make_level(rig, masks, spread(n, 0), 1);
  const auto full_agreement = [&](const std::vector<Eigen::Isometry3d>& at) {
    scorer.set_level(&full);
    std::vector<std::vector<Eigen::Isometry3d>> candidates(mc);
    for (size_t c = 0; c < mc; ++c) candidates[c] = {at[c]};
    const std::vector<std::vector<Agreement>> a = scorer.score(candidates, positions);
    std::vector<Agreement> out;
    for (size_t c = 0; c < mc; ++c) out.push_back(a[c][0]);
    return out;
  };
  {
    const std::vector<Agreement> before = full_agreement(correction);
    for (size_t c = 0; c < mc; ++c) result.cameras[c].iou_before = before[c].iou();
    if (options.progress) {
      std::fprintf(stderr, "refine: %d of %d frames give a pose; IoU at the believed calibration:", n, frames.frames());
      for (size_t c = 0; c < mc; ++c) std::fprintf(stderr, " %s %.4f", rig.cameras[c].name.c_str(), before[c].iou());
      std::fprintf(stderr, "\n");
    }
  }
  // Per axis (a_x, a_y, a_z in rad; t_x, t_y, t_z in m), the first step; the full-resolution
  // level ends at kLastStep of it. One pixel at 600 px focal length and 3 m is about 0.1° of roll
  // at the silhouette's edge and 5 mm of shift; the orbit and the depth move it far less.
  const std::array<double, 6> first_step = {1.0 * kDeg, 1.0 * kDeg, 0.5 * kDeg, 0.016, 0.016, 0.032};
  struct LevelPlan {
    int32_t scale, frames;
  };
  const std::vector<LevelPlan> plans = {{4, 12}, {2, 24}, {1, 0}};
  const int32_t rounds = std::max(1, options.rounds);
  for (int32_t round = 0; round < rounds; ++round) {
    if (round > 0) {
      // The captured masks as the believed cameras would have seen them, for the estimator.
      std::vector<std::vector<int32_t>> maps;
      for (size_t c = 0; c < mc; ++c) maps.push_back(pixel_map(rig.cameras[c], correction[c], pivot[c].z()));
      std::vector<std::vector<std::vector<uint8_t>>> mapped(frames.masks.size());
      for (size_t f = 0; f < frames.masks.size(); ++f)
        for (size_t c = 0; c < mc; ++c) {
          std::vector<uint8_t> out(maps[c].size(), 0);
          for (size_t i = 0; i < out.size(); ++i)
            if (maps[c][i] >= 0) out[i] = frames.masks[f][c][static_cast<size_t>(maps[c][i])];
          mapped[f].push_back(std::move(out));
        }
      std::vector<int32_t> used_again;
      std::vector<std::vector<Eigen::Vector3f>> again =
          estimate_poses(blob, body, mapped, frames.width_px, frames.height_px, used_again);
      if (used_again == used) positions.swap(again);  // the same frames: keep the levels' masks
      if (options.progress)
        std::fprintf(stderr, "refine: round %d: poses estimated again on %zu frames\n", round + 1, positions.size());
    }
    for (size_t l = round == 0 ? 0 : plans.size() - 1; l < plans.size(); ++l) {
      const LevelPlan& plan = plans[l];
      const Level level = make_level(rig, masks, spread(n, plan.frames), plan.scale);
      scorer.set_level(&level);
      // Steps: from the first (or, in later rounds and levels, 32 times the last) down to the
      // level's last, which is the full resolution's times the scale.
      // One step per camera, in units of first_step on every axis: from 1 (or, in later rounds and
      // levels, 32 times the last) down to the level's last, the full resolution's times the scale.
      const double min_step = kLastStep * plan.scale;
      const double max_step = l == 0 && round == 0 ? 1.0 : 32 * min_step;
      std::vector<double> step(mc, max_step);
      std::vector<Agreement> current(mc);
      std::vector<bool> done(mc, false);
      std::vector<std::array<double, 6>> momentum(mc, std::array<double, 6>{});
      {
        std::vector<std::vector<Eigen::Isometry3d>> candidates(mc);
        for (size_t c = 0; c < mc; ++c) candidates[c] = {correction[c]};
        const auto a = scorer.score(candidates, positions);
        for (size_t c = 0; c < mc; ++c) current[c] = a[c][0];
      }
      const auto level_t0 = std::chrono::steady_clock::now();
      const int64_t renders0 = scorer.renders();
      for (int32_t iteration = 1; iteration <= 400; ++iteration) {
        std::vector<std::vector<Eigen::Isometry3d>> candidates(mc);
        std::vector<std::vector<std::array<double, 6>>> points(mc);
        for (size_t c = 0; c < mc; ++c) {
          if (done[c]) continue;
          // The poll directions: the axes first, then a random orthonormal basis each iteration,
          // so that no valley stays oblique to every direction tried (mesh adaptive direct search).
          Eigen::Matrix<double, 6, 6> basis = Eigen::Matrix<double, 6, 6>::Identity();
          if (iteration > 1) {
            std::mt19937_64 rng(0x5eed + 1000003 * c + static_cast<uint64_t>(iteration) + 7919 * static_cast<uint64_t>(l + 10 * round));
            std::normal_distribution<double> normal;
            Eigen::Matrix<double, 6, 6> random;
            for (int r = 0; r < 6; ++r)
              for (int k = 0; k < 6; ++k) random(r, k) = normal(rng);
            basis = Eigen::HouseholderQR<Eigen::Matrix<double, 6, 6>>(random).householderQ();
          }
          for (int j = 0; j < 6; ++j)
            for (const double sign : {1.0, -1.0, 3.0, -3.0}) {
              std::array<double, 6> y = x[c];
              for (size_t i = 0; i < 6; ++i) y[i] += sign * step[c] * first_step[i] * basis(static_cast<int>(i), j);
              points[c].push_back(y);
            }
          // Along the recent moves, once and twice: a valley the axes cross obliquely is
          // followed in a few iterations instead of a zigzag of axis steps.
          for (const double times : {1.0, 2.0}) {
            std::array<double, 6> y = x[c];
            for (size_t i = 0; i < 6; ++i) y[i] += times * momentum[c][i];
            points[c].push_back(y);
          }
          for (const std::array<double, 6>& y : points[c]) candidates[c].push_back(correction_of(y, pivot[c]));
        }
        const auto a = scorer.score(candidates, positions);
        bool all_done = true;
        for (size_t c = 0; c < mc; ++c) {
          if (done[c]) continue;
          result.cameras[c].evaluations += static_cast<int32_t>(candidates[c].size());
          const int64_t before = current[c].xor_px;
          int32_t best = -1;
          for (size_t k = 0; k < a[c].size(); ++k)
            if (a[c][k].xor_px < (best < 0 ? before : a[c][static_cast<size_t>(best)].xor_px))
              best = static_cast<int32_t>(k);
          for (size_t i = 0; i < 6; ++i) momentum[c][i] *= 0.5;
          if (best >= 0) {
            const std::array<double, 6>& y = points[c][static_cast<size_t>(best)];
            for (size_t i = 0; i < 6; ++i) momentum[c][i] += y[i] - x[c][i];
            x[c] = y;
            current[c] = a[c][static_cast<size_t>(best)];
            correction[c] = correction_of(x[c], pivot[c]);
          }
          step[c] = best >= 0 ? std::min(2 * step[c], max_step) : step[c] / 2;
          done[c] = step[c] < min_step;
          all_done = all_done && done[c];
        }
        if (options.progress) {
          const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - level_t0).count();
          const double rate = elapsed > 0 ? double(scorer.renders() - renders0) / elapsed : 0;
          // ETA: halvings left on the slowest camera's largest step, at this iteration's pace.
          double halvings = 0;
          for (size_t c = 0; c < mc; ++c)
            if (!done[c]) halvings = std::max(halvings, std::log2(step[c] / min_step));
          std::string line;
          char buf[160];
          for (size_t c = 0; c < mc; ++c) {
            std::snprintf(buf, sizeof buf, "  %s IoU %.4f%s", rig.cameras[c].name.c_str(), current[c].iou(), done[c] ? " done" : "");
            line += buf;
          }
          std::fprintf(stderr, "\rrefine round %d level %zu/%zu (1/%d, %zu frames) iteration %d:%s, %.0f renders/s, ETA %s   ",
                       round + 1, l + 1, plans.size(), plan.scale, level.frames.size(), iteration, line.c_str(), rate,
                       format_seconds(halvings * elapsed / iteration).c_str());
        }
        if (all_done) break;
      }
      if (options.progress) std::fprintf(stderr, "\n");
    }
  }
  const std::vector<Agreement> after = full_agreement(correction);
  result.rig = rig;
  for (size_t c = 0; c < mc; ++c) {
    CameraRefinement& r = result.cameras[c];
    r.name = rig.cameras[c].name;
    r.correction = correction[c];
    r.rotation_deg = Eigen::AngleAxisd(correction[c].linear()).angle() / kDeg;
    r.translation_mm = 1e3 * correction[c].translation().norm();
    r.iou_after = after[c].iou();
    result.rig.cameras[c].camera_from_world = correction[c] * rig.cameras[c].camera_from_world;
  }
  result.frames_used = n;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace mocap::offline
