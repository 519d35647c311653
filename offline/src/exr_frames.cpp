#include "mocap/offline/exr_frames.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <regex>
#include <thread>

#include "mocap/capacity.h"
#include "mocap/offline/pose_features.h"
#include "mocap/offline/progress.h"
#include "mocap/preprocess.h"
#include "mocap/sim/error.h"
#include "mocap/sim/exr.h"

namespace mocap::offline {

std::pair<int32_t, int32_t> exr_frame_grid(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw sim::error_at(dir, 0, "not a directory of EXR frames");
  const std::regex name(R"(frame_(\d{6})_cam(\d+)\.exr)");
  int32_t frames = 0, cameras = 0;
  int64_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string file = entry.path().filename().string();
    if (!std::regex_match(file, m, name)) continue;
    frames = std::max(frames, std::stoi(m[1].str()) + 1);
    cameras = std::max(cameras, std::stoi(m[2].str()) + 1);
    ++files;
  }
  if (ec) throw sim::error_at(dir, 0, "cannot list: " + ec.message());
  if (files == 0) throw sim::error_at(dir, 0, "no frame_NNNNNN_camC.exr files");
  if (cameras > kMaxCameras)
    throw sim::error_at(dir, 0, std::to_string(cameras) + " cameras; the firmware takes 1.." + std::to_string(kMaxCameras));
  if (files != int64_t(frames) * cameras)
    for (int32_t f = 0; f < frames; ++f)
      for (int32_t c = 0; c < cameras; ++c)
        if (!std::filesystem::exists(sim::exr_frame_path(dir, f, static_cast<size_t>(c))))
          throw sim::error_at(sim::exr_frame_path(dir, f, static_cast<size_t>(c)), 0,
                              "missing (the directory holds " + std::to_string(frames) + " frames x " +
                                  std::to_string(cameras) + " cameras)");
  return {frames, cameras};
}

namespace {

// The first field in which camera `b` differs from `a`, or "" when they are the same camera.
std::string camera_difference(const sim::Camera& a, const sim::Camera& b) {
  if (a.name != b.name) return "camera_name '" + b.name + "' (frame 0: '" + a.name + "')";
  if (a.width_px != b.width_px || a.height_px != b.height_px) return "image size";
  if (!a.intrinsics.isApprox(b.intrinsics, 1e-9)) return "intrinsics";
  for (size_t i = 0; i < a.distortion.size(); ++i)
    if (a.distortion[i] != b.distortion[i]) return "distortion";
  if (!a.camera_from_world.matrix().isApprox(b.camera_from_world.matrix(), 1e-9)) return "camera_from_world";
  return "";
}

// The pose of an EXR header (pose_floats layout: root translation, then one w x y z quaternion per
// joint of `joints`) on the body's skeleton.
sim::Pose pose_from_floats(const sim::Skeleton& skeleton, const std::vector<float>& floats,
                           const std::vector<int32_t>& joints, const std::string& path) {
  if (floats.size() != 3 + 4 * joints.size())
    throw sim::error_at(path, 0, "pose: " + std::to_string(floats.size()) + " floats for " + std::to_string(joints.size()) +
                                     " joints (expected 3 + 4 per joint)");
  sim::Pose pose = sim::rest_pose(skeleton);
  pose.root_translation_m = Eigen::Vector3d(floats[0], floats[1], floats[2]);
  for (size_t j = 0; j < joints.size(); ++j) {
    Eigen::Quaterniond q(floats[3 + 4 * j], floats[4 + 4 * j], floats[5 + 4 * j], floats[6 + 4 * j]);
    if (!(std::abs(q.norm() - 1.0) < 1e-3)) throw sim::error_at(path, 0, "pose: joint " + std::to_string(j) + " quaternion is not unit");
    pose.local_rotation[static_cast<size_t>(joints[j])] = q.normalized();
  }
  return pose;
}

}  // namespace

TrainingSet load_training_set(const std::string& dir, const sim::Body& body, const sim::PoseSet* poses,
                              int32_t threads, bool progress, sim::Rig& rig_out, uint32_t mask_cleanup) {
  if (!known_mask_cleanup(mask_cleanup))
    throw sim::Error("load_training_set: unknown mask clean-up " + std::to_string(mask_cleanup));
  const auto [n, m] = exr_frame_grid(dir);
  if (poses != nullptr && static_cast<int64_t>(poses->poses.size()) != n)
    throw sim::error_at(dir, 0, std::to_string(n) + " frames, but the pose set '" + poses->spec + "' has " +
                                    std::to_string(poses->poses.size()) + " poses");
  // Frame 0 defines the rig and, without a pose set, the active joints.
  std::vector<sim::ExrFrame> first(static_cast<size_t>(m));
  rig_out = sim::Rig{};
  rig_out.source_path = dir;
  for (int32_t c = 0; c < m; ++c) {
    first[static_cast<size_t>(c)] = sim::read_exr(sim::exr_frame_path(dir, 0, static_cast<size_t>(c)));
    rig_out.cameras.push_back(first[static_cast<size_t>(c)].camera);
  }
  std::vector<std::string> joint_names = poses ? poses->active_joints : first[0].pose_joints;
  if (joint_names.empty())
    throw sim::error_at(sim::exr_frame_path(dir, 0, 0), 0, "pose_joints: none (give the poses with --poses)");
  TrainingSet set;
  set.mask_cleanup = mask_cleanup;
  set.n = n;
  set.cameras = m;
  set.words_per_image = words_per_image(m);
  for (const std::string& name : joint_names) set.active_joints.push_back(body.skeleton.require(name, dir));
  set.images.assign(static_cast<size_t>(n) * set.words_per_image, 0);
  set.poses.resize(n, 6 * static_cast<Eigen::Index>(set.active_joints.size()));
  if (poses != nullptr)
    for (int32_t i = 0; i < n; ++i)
      set.poses.row(i) = pose_vector(poses->poses[static_cast<size_t>(i)], set.active_joints).transpose();

  const auto t0 = std::chrono::steady_clock::now();
  Progress bar("read + preprocess", n, progress);
  std::atomic<int32_t> next{0};
  std::mutex error_mutex;
  std::string first_error;
  const auto worker = [&] {
    for (int32_t f = next++; f < n; f = next++) {
      try {
        FrameView views[kMaxCameras];
        std::vector<sim::ExrFrame> frames(static_cast<size_t>(m));
        for (int32_t c = 0; c < m; ++c) {
          const std::string path = sim::exr_frame_path(dir, f, static_cast<size_t>(c));
          sim::ExrFrame& frame = frames[static_cast<size_t>(c)];
          frame = sim::read_exr(path);
          const std::string diff = camera_difference(rig_out.cameras[static_cast<size_t>(c)], frame.camera);
          if (!diff.empty()) throw sim::error_at(path, 0, diff + " differs from frame 0's camera " + std::to_string(c));
          views[c] = FrameView{frame.image.mask.data(), frame.image.width_px, frame.image.height_px, frame.image.width_px};
          if (poses == nullptr) {
            if (frame.pose_joints != joint_names)
              throw sim::error_at(path, 0, "pose_joints differ from frame 0's");
            if (c == 0)
              set.poses.row(f) = pose_vector(pose_from_floats(body.skeleton, frame.pose, set.active_joints, path),
                                             set.active_joints).transpose();
            else if (frame.pose != frames[0].pose)
              throw sim::error_at(path, 0, "pose differs from camera 0's file of the same frame");
          }
        }
        const Status status = preprocess_frames(views, m, 1, set.images.data() + static_cast<size_t>(f) * set.words_per_image,
                                                nullptr, nullptr, static_cast<MaskCleanup>(mask_cleanup));
        if (!status.ok()) {
          char message[160];
          throw sim::error_at(sim::exr_frame_path(dir, f, 0), 0, std::string("preprocessing failed: ") + status.format(message, sizeof message));
        }
        bar.advance();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (first_error.empty()) first_error = e.what();
        next = n;  // stop the others: one error is enough
      }
    }
  };
  const int32_t count = std::max<int32_t>(1, threads > 0 ? threads : static_cast<int32_t>(std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int32_t t = 0; t < count; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  if (!first_error.empty()) throw sim::Error(first_error);
  bar.finish();
  set.pose_features = segment_end_features(body, set.active_joints, set.poses);
  set.render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return set;
}

}  // namespace mocap::offline
