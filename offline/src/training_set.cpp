#include "mocap/offline/training_set.h"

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

TrainingSet render_training_set(const sim::Rig& rig, const sim::Body& body, const sim::PoseSet& pose_set,
                                int32_t threads, bool progress) {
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
  };
  sim::RenderRunOptions run;
  run.threads = threads;
  run.progress = progress;
  run.label = "render";
  set.render_s = sim::render_frames(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()), body.triangle_part,
                                    sim::RenderOptions{}, set.n, positions, preprocess, {}, run);
  return set;
}

}  // namespace mocap::offline
