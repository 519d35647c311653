#include <mocap/sim/retarget.h>

#include <mocap/sim/error.h>

#include <algorithm>

namespace mocap::sim {
namespace {

bool is_cgspeed_file(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return path.find("_cgspeed", slash == std::string::npos ? 0 : slash) != std::string::npos;
}

// Rest direction of a clip bone: towards its mapped child, else the first descendant (or End
// Site) that is away from the joint, since CMU puts zero-length joints (LeftFingerBase) in chains.
Eigen::Vector3d clip_rest_direction(const BvhClip& clip, int32_t joint, int32_t mapped_child) {
  if (mapped_child >= 0) return clip.joints[static_cast<size_t>(mapped_child)].offset;
  for (int32_t j = joint; j >= 0;) {
    const BvhJoint& jt = clip.joints[static_cast<size_t>(j)];
    if (jt.has_end_site && jt.end_site_offset.norm() > 1e-9) return jt.end_site_offset;
    int32_t next = -1;
    for (int32_t c = j + 1; c < clip.joint_count(); ++c) {
      if (clip.joints[static_cast<size_t>(c)].parent != j) continue;
      if (clip.joints[static_cast<size_t>(c)].offset.norm() > 1e-9) return clip.joints[static_cast<size_t>(c)].offset;
      if (next < 0) next = c;
    }
    j = next;
  }
  return Eigen::Vector3d::Zero();
}

bool in_subtree(const Skeleton& sk, int32_t joint, int32_t root) {
  for (int32_t j = joint; j >= 0; j = sk.parent[static_cast<size_t>(j)]) {
    if (j == root) return true;
  }
  return false;
}

// Rest direction of a body bone: towards the head of its mapped child; for the last bone of a
// chain (hand, toe), towards the centroid of the skin it drives, which follows the shape of the
// hand better than MakeHuman's short wrist bone.
Eigen::Vector3d body_rest_direction(const Body& body, const std::vector<Eigen::Vector3d>& heads, int32_t joint,
                                    int32_t mapped_child) {
  const size_t j = static_cast<size_t>(joint);
  if (mapped_child >= 0) return heads[static_cast<size_t>(mapped_child)] - heads[j];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (size_t v = 0; v < body.rest_positions_m.size(); ++v) {
    const auto& w = body.skin_weights[v];
    const size_t k = static_cast<size_t>(std::max_element(w.begin(), w.end()) - w.begin());
    if (in_subtree(body.skeleton, body.skin_joints[v][k], joint)) {
      sum += body.rest_positions_m[v].cast<double>();
      ++count;
    }
  }
  if (count >= 10) return sum / count - heads[j];
  return body.rest_tail_m[j] - heads[j];
}

double chain_length(const std::vector<Eigen::Vector3d>& points) {
  double length = 0;
  for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

}  // namespace

const std::vector<RetargetBone>& cmu_to_makehuman_bones() {
  static const std::vector<RetargetBone> bones = {
      {"Hips", "root", false},
      {"LHipJoint", "pelvis.L", false},     {"RHipJoint", "pelvis.R", false},
      {"LeftUpLeg", "upperleg01.L", true},  {"LeftLeg", "lowerleg01.L", true},
      {"LeftFoot", "foot.L", true},         {"LeftToeBase", "toe1-1.L", true},
      {"RightUpLeg", "upperleg01.R", true}, {"RightLeg", "lowerleg01.R", true},
      {"RightFoot", "foot.R", true},        {"RightToeBase", "toe1-1.R", true},
      {"LowerBack", "spine05", false},      {"Spine", "spine03", false},          {"Spine1", "spine01", false},
      {"Neck", "neck01", false},            {"Neck1", "neck02", false},           {"Head", "head", false},
      {"LeftShoulder", "clavicle.L", false}, {"LeftArm", "upperarm01.L", true},
      {"LeftForeArm", "lowerarm01.L", true}, {"LeftHand", "wrist.L", true},
      {"RightShoulder", "clavicle.R", false}, {"RightArm", "upperarm01.R", true},
      {"RightForeArm", "lowerarm01.R", true}, {"RightHand", "wrist.R", true},
  };
  return bones;
}

Retargeter::Retargeter(const BvhClip& clip, const Body& body, const RetargetOptions& options)
    : clip_(clip), body_skeleton_(body.skeleton), options_(options) {
  const std::string clip_context = clip.source_path.empty() ? std::string("clip") : clip.source_path;
  const std::string body_context = body.source_path.empty() ? std::string("body") : body.source_path;
  if (clip.joint_count() == 0 || clip.joints[0].parent != -1) throw error_at(clip_context, 0, "clip has no root joint");
  first_frame_ = options.first_frame >= 0 ? options.first_frame : (is_cgspeed_file(clip.source_path) ? 1 : 0);
  if (first_frame_ >= clip.frame_count()) {
    throw error_at(clip_context, 0, "no frames left after skipping the first " + std::to_string(first_frame_));
  }
  if (!(options.metres_per_unit > 0)) throw error_at(clip_context, 0, "metres_per_unit must be positive");

  const auto& table = cmu_to_makehuman_bones();
  std::vector<int32_t> clip_of_body(static_cast<size_t>(body.skeleton.joint_count()), -1);
  std::vector<int32_t> body_of_clip(static_cast<size_t>(clip.joint_count()), -1);
  std::vector<bool> align_of_body(clip_of_body.size(), false);
  for (const RetargetBone& bone : table) {
    const int32_t c = clip.find(bone.clip_joint);
    if (c < 0) throw error_at(clip_context, 0, "unknown joint '" + bone.clip_joint + "'");
    const int32_t b = body.skeleton.require(bone.body_joint, body_context);
    clip_of_body[static_cast<size_t>(b)] = c;
    body_of_clip[static_cast<size_t>(c)] = b;
    align_of_body[static_cast<size_t>(b)] = bone.align;
  }
  if (clip_of_body[0] != clip.find(table[0].clip_joint)) {
    throw error_at(body_context, 0, "joint '" + table[0].body_joint + "' is not the skeleton's root");
  }

  const std::vector<Eigen::Vector3d> heads = rest_heads_m(body.skeleton);
  // Clip rest heads in file units, for leg lengths.
  std::vector<Eigen::Vector3d> clip_heads(static_cast<size_t>(clip.joint_count()));
  for (size_t j = 0; j < clip_heads.size(); ++j) {
    const int32_t p = clip.joints[j].parent;
    clip_heads[j] = clip.joints[j].offset + (p < 0 ? Eigen::Vector3d::Zero() : clip_heads[static_cast<size_t>(p)]);
  }

  for (int32_t b = 0; b < body.skeleton.joint_count(); ++b) {
    const int32_t c = clip_of_body[static_cast<size_t>(b)];
    if (c < 0) continue;
    Bone bone{c, b, Eigen::Quaterniond::Identity()};
    if (align_of_body[static_cast<size_t>(b)]) {
      // The mapped child: the clip child whose body joint descends from b.
      int32_t clip_child = -1;
      int32_t body_child = -1;
      for (int32_t cc = c + 1; cc < clip.joint_count(); ++cc) {
        if (clip.joints[static_cast<size_t>(cc)].parent != c || body_of_clip[static_cast<size_t>(cc)] < 0) continue;
        clip_child = cc;
        body_child = body_of_clip[static_cast<size_t>(cc)];
        break;
      }
      const Eigen::Vector3d from = body_rest_direction(body, heads, b, body_child);
      const Eigen::Vector3d to = clip_rest_direction(clip, c, clip_child);
      if (from.norm() < 1e-9 || to.norm() < 1e-9) {
        throw error_at(body_context, 0, "joint '" + body.skeleton.names[static_cast<size_t>(b)] + "': zero-length rest bone, cannot align");
      }
      bone.align = Eigen::Quaterniond::FromTwoVectors(from, to);
    }
    bones_.push_back(bone);
    mapped_body_joints_.push_back(b);
  }

  // Root motion scaled by the leg-length ratio, so the mesh's steps match its legs.
  translation_scale_ = options.metres_per_unit;
  const int32_t clip_hip = clip.find("LeftUpLeg"), clip_knee = clip.find("LeftLeg"), clip_ankle = clip.find("LeftFoot");
  const int32_t body_hip = body.skeleton.find("upperleg01.L"), body_knee = body.skeleton.find("lowerleg01.L"),
                body_ankle = body.skeleton.find("foot.L");
  const double clip_leg_m = options.metres_per_unit * chain_length({clip_heads[static_cast<size_t>(clip_hip)],
                                                                     clip_heads[static_cast<size_t>(clip_knee)],
                                                                     clip_heads[static_cast<size_t>(clip_ankle)]});
  const double body_leg_m = chain_length({heads[static_cast<size_t>(body_hip)], heads[static_cast<size_t>(body_knee)],
                                          heads[static_cast<size_t>(body_ankle)]});
  if (clip_leg_m > 1e-6) translation_scale_ *= body_leg_m / clip_leg_m;
}

int32_t Retargeter::frame_count() const { return clip_.frame_count() - first_frame_; }

double Retargeter::frame_time_s() const { return clip_.frame_time_s; }

Pose Retargeter::pose(int32_t frame) const {
  if (frame < 0 || frame >= frame_count()) {
    throw error_at(clip_.source_path, 0, "frame " + std::to_string(frame) + " out of range (0.." + std::to_string(frame_count() - 1) + ")");
  }
  const int32_t f = first_frame_ + frame;
  // World rotations of the clip joints.
  std::vector<Eigen::Quaterniond> clip_world(static_cast<size_t>(clip_.joint_count()));
  for (int32_t j = 0; j < clip_.joint_count(); ++j) {
    const int32_t p = clip_.joints[static_cast<size_t>(j)].parent;
    if (p < 0) {
      clip_world[static_cast<size_t>(j)] = options_.pin_root_rotation ? Eigen::Quaterniond::Identity() : bvh_local_rotation(clip_, f, j);
    } else {
      clip_world[static_cast<size_t>(j)] = clip_world[static_cast<size_t>(p)] * bvh_local_rotation(clip_, f, j);
    }
  }
  // World rotations of the body joints: mapped ones from the clip, the others follow their parent.
  const Skeleton& sk = body_skeleton_;
  std::vector<Eigen::Quaterniond> body_world(static_cast<size_t>(sk.joint_count()), Eigen::Quaterniond::Identity());
  std::vector<const Bone*> bone_of_body(body_world.size(), nullptr);
  for (const Bone& bone : bones_) bone_of_body[static_cast<size_t>(bone.body_joint)] = &bone;
  Pose pose = rest_pose(sk);
  for (int32_t b = 0; b < sk.joint_count(); ++b) {
    const size_t bi = static_cast<size_t>(b);
    const int32_t p = sk.parent[bi];
    const Eigen::Quaterniond parent_world = p < 0 ? Eigen::Quaterniond::Identity() : body_world[static_cast<size_t>(p)];
    if (const Bone* bone = bone_of_body[bi]) {
      body_world[bi] = (clip_world[static_cast<size_t>(bone->clip_joint)] * bone->align).normalized();
      pose.local_rotation[bi] = (parent_world.conjugate() * body_world[bi]).normalized();
    } else {
      body_world[bi] = parent_world;
    }
  }
  if (!options_.pin_root_translation) {
    // The root joint's position channels, relative to the first used frame.
    const std::vector<int32_t> offsets = clip_.channel_offsets();
    Eigen::Vector3d now = Eigen::Vector3d::Zero();
    Eigen::Vector3d start = Eigen::Vector3d::Zero();
    const BvhJoint& root = clip_.joints[0];
    for (size_t c = 0; c < root.channels.size(); ++c) {
      const int axis = static_cast<int>(root.channels[c]);  // x/y/z_position are 0/1/2
      if (axis > 2) continue;
      now[axis] = clip_.frames[static_cast<size_t>(f)][static_cast<size_t>(offsets[0]) + c];
      start[axis] = clip_.frames[static_cast<size_t>(first_frame_)][static_cast<size_t>(offsets[0]) + c];
    }
    pose.root_translation_m = (now - start) * translation_scale_;
  }
  return pose;
}

}  // namespace mocap::sim
