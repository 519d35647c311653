// The clip sets: BVH clips retargeted onto the body, their upper body (also mirrored), and the
// joint selection.
#include "pose_set_kinds.h"

#include <mocap/sim/error.h>
#include <mocap/sim/retarget.h>
#include <mocap/sim/skeleton.h>

#include <filesystem>

namespace mocap::sim {
namespace {

// FILE, or every file matching a '*' pattern in its last path component, in name order.
std::vector<std::string> clip_files(const std::string& spec, const std::string& file) {
  const std::filesystem::path path(file);
  const std::string pattern = path.filename().string();
  if (file.find('*') < file.size() - pattern.size()) throw Error("spec '" + spec + "': '*' only in the last path component");
  const size_t star = pattern.find('*');
  if (star == std::string::npos) return {file};
  if (pattern.find('*', star + 1) != std::string::npos) throw Error("spec '" + spec + "': at most one '*' in a file name");
  const std::string prefix = pattern.substr(0, star), suffix = pattern.substr(star + 1);
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  std::vector<std::string> files;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() >= prefix.size() + suffix.size() && name.compare(0, prefix.size(), prefix) == 0 &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 && it->is_regular_file())
      files.push_back((dir / name).string());
  }
  if (ec) throw Error("spec '" + spec + "': cannot list " + dir.string() + ": " + ec.message());
  if (files.empty()) throw Error("spec '" + spec + "': no file matches '" + file + "'");
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

PoseSet bvh_set(const std::string& spec, const std::string& rest, const Body& body) {
  std::string file = rest;
  int32_t stride = 1;
  const size_t colon = rest.find_last_of(':');
  if (colon != std::string::npos) {
    uint64_t s = 0;
    const std::string stride_text = rest.substr(colon + 1);
    if (!parse_unsigned(stride_text, s) || s == 0 || s > 1'000'000) {
      throw Error("spec '" + spec + "': stride must be a positive integer, got '" + stride_text + "'");
    }
    stride = static_cast<int32_t>(s);
    file = rest.substr(0, colon);
  }
  if (file.empty()) throw Error("spec '" + spec + "': no BVH file named");
  RetargetOptions options;
  options.pin_root_translation = true;
  options.pin_root_rotation = true;
  PoseSet set;
  set.spec = spec;
  bool first = true;
  for (const std::string& path : clip_files(spec, file)) {
    const Retargeter retargeter(read_bvh(path), body, options);
    const double frame_time_s = retargeter.frame_time_s() * stride;
    set.frame_time_s = first || set.frame_time_s == frame_time_s ? frame_time_s : 0.0;
    for (int32_t f = 0; f < retargeter.frame_count(); f += stride) set.poses.push_back(retargeter.pose(f));
    if (first) {
      for (int32_t j : retargeter.mapped_body_joints()) {
        if (body.skeleton.parent[static_cast<size_t>(j)] >= 0) set.active_joints.push_back(body.skeleton.names[static_cast<size_t>(j)]);
      }
    }
    first = false;
  }
  return set;
}

PoseSet bvh_upper_body_set(const std::string& spec, const std::string& rest, const Body& body) {
  PoseSet set = select_joints(bvh_set(spec, rest, body), upper_body_joints(), body);
  set.spec = spec;
  return set;
}

PoseSet bvh_upper_body_mirrored_set(const std::string& spec, const std::string& rest, const Body& body) {
  PoseSet set = bvh_upper_body_set(spec, rest, body);
  // At rest the joint frames are world-aligned and +X is the body's left, so the mirror image of a
  // rotation in the x = 0 plane is M R M with M = diag(-1, 1, 1): its axis (a pseudovector) keeps
  // x and flips y and z. Each side takes the other's reflected rotation.
  const auto reflected = [](const Eigen::Quaterniond& q) { return Eigen::Quaterniond(q.w(), q.x(), -q.y(), -q.z()); };
  const std::string context = "spec '" + spec + "': body " + body.source_path;
  for (const char* joint : {"upperarm01.", "lowerarm01."}) {
    const size_t left = static_cast<size_t>(body.skeleton.require(std::string(joint) + "L", context));
    const size_t right = static_cast<size_t>(body.skeleton.require(std::string(joint) + "R", context));
    for (Pose& pose : set.poses) {
      const Eigen::Quaterniond l = pose.local_rotation[left];
      pose.local_rotation[left] = reflected(pose.local_rotation[right]);
      pose.local_rotation[right] = reflected(l);
    }
  }
  return set;
}

const std::vector<std::string>& upper_body_joints() {
  static const std::vector<std::string> joints = {"upperarm01.L", "lowerarm01.L", "upperarm01.R", "lowerarm01.R"};
  return joints;
}

PoseSet select_joints(const PoseSet& set, const std::vector<std::string>& joints, const Body& body) {
  std::vector<bool> keep(static_cast<size_t>(body.skeleton.joint_count()), false);
  for (const std::string& name : joints) {
    if (std::find(set.active_joints.begin(), set.active_joints.end(), name) == set.active_joints.end())
      throw Error("spec '" + set.spec + "': joint '" + name + "' is not active in the set");
    keep[static_cast<size_t>(body.skeleton.require(name, "body " + body.source_path))] = true;
  }
  PoseSet out = set;
  out.active_joints = joints;
  const Pose rest = rest_pose(body.skeleton);
  for (Pose& pose : out.poses) {
    pose.root_translation_m = rest.root_translation_m;
    for (size_t j = 0; j < pose.local_rotation.size(); ++j)
      if (!keep[j]) pose.local_rotation[j] = rest.local_rotation[j];
  }
  return out;
}

}  // namespace mocap::sim
