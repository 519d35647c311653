// The actor: a skinned triangle mesh with its skeleton, loaded from glTF 2.0.
#pragma once
#include <mocap/sim/skeleton.h>

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mocap::sim {

struct Body {
  std::string source_path;
  Skeleton skeleton;
  std::vector<Eigen::Vector3f> rest_positions_m;       ///< bind-pose vertex positions (m)
  std::vector<std::array<uint32_t, 3>> triangles;       ///< counter-clockwise vertex indices
  std::vector<std::array<uint16_t, 4>> skin_joints;     ///< skeleton joint indices per vertex
  std::vector<std::array<float, 4>> skin_weights;       ///< per vertex, sum to 1
  /// Body-part id per triangle (>= 1): the part with the most skin weight over its vertices.
  std::vector<uint8_t> triangle_part;
  /// Index = part id; [0] = "background" (not a part). For MakeHuman's rig: head, torso (pelvis
  /// included), upper_arm/forearm/hand/thigh/shin/foot each .L and .R — 14 parts.
  std::vector<std::string> part_names;
  /// Per joint: mesh (bind) space -> the joint's rest frame, from the skin's inverse bind matrices.
  /// Skinning matrix of joint j = world_from_joint(pose)[j] * joint_from_mesh[j].
  std::vector<Eigen::Affine3d> joint_from_mesh;
  /// Rest tail (m) of each joint where the file gives one (glTF node extras "tail"), else its head.
  std::vector<Eigen::Vector3d> rest_tail_m;
  std::vector<uint8_t> joint_part_id;                   ///< per joint, body-part id (>= 1)

  int32_t vertex_count() const { return static_cast<int32_t>(rest_positions_m.size()); }
  /// Part id of each vertex (its dominant joint's part).
  std::vector<uint8_t> vertex_part() const;
  /// Unit outward normal of each bind-pose vertex: the area-weighted sum of its triangles'
  /// (counter-clockwise) normals; zero for a vertex in no triangle.
  std::vector<Eigen::Vector3d> rest_normals() const;
};

/// Loads a glTF 2.0 file (.gltf or .glb) holding one skinned mesh (triangles, POSITION, JOINTS_0,
/// WEIGHTS_0, one skin). Throws Error "FILE: field: what" on anything it cannot use.
Body load_body(const std::string& path);

/// The shipped MakeHuman body: MOCAP_DATA_DIR "/mesh/makehuman_body_default_rig.glb".
std::string default_body_path();

/// Part id by name; 0 if there is no such part.
uint8_t find_part(const Body& body, std::string_view name);

}  // namespace mocap::sim
