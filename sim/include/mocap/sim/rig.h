// A camera rig: cameras loaded from a `calibration.toml` and placed in the actor frame.
//
// File format: aniposelib's (Anipose, FreeMoCap, Pose2Sim): one table per camera with `name`,
// `size = [w, h]`, `matrix` (3×3 K), `distortions` (k1 k2 p1 p2 [k3]), `rotation` (Rodrigues) and
// `translation`, giving camera_from_world of the calibration's world; plus an optional `[metadata]`
// table. Any table other than `metadata` is a camera, in file order. A `fisheye = true` camera is
// refused (the model is pinhole).
//
// Unit rule for `translation` (first that applies):
//   1. the caller's override (RigUnit::kMetre / kMillimetre; `mocap-sim --rig-unit`);
//   2. `[metadata] unit = "m"` or `"mm"` (our own rig files say it);
//   3. Pose2Sim's writer (a `fisheye` key or 4 distortions): metres;
//   4. otherwise aniposelib's convention: millimetres.
// `[metadata] facing = [x, y, z]` is the facing when the caller gives none (rig_file_with_poses
// writes it, so moved cameras load back into the actor frame they were refined in).
//
// Placement: the calibration's world is arbitrary (a board on the floor sets it). The user says
// where the actor stands and which way is up there; the loader turns every camera_from_world into
// the actor frame of DESIGN §3: +Y up, metres, actor at the origin facing +Z.
#pragma once
#include <mocap/sim/camera.h>

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace mocap::sim {

enum class RigUnit { kFromFile, kMetre, kMillimetre };

/// Parses "auto", "m" or "mm"; throws Error otherwise.
RigUnit parse_rig_unit(const std::string& text);

struct RigPlacement {
  Eigen::Vector3d actor_position_world = Eigen::Vector3d::Zero();  ///< m, calibration world axes
  Eigen::Vector3d up_world = Eigen::Vector3d::UnitY();             ///< any length, not zero
  /// Where the actor faces, in the calibration world (made perpendicular to up). If absent: the
  /// horizontal direction from the actor to the centroid of the cameras (the actor faces the rig),
  /// or, when the cameras surround the actor (centroid within 10 cm of the vertical through the
  /// actor), the world's +Z made horizontal (+X if up is along Z).
  std::optional<Eigen::Vector3d> facing_world;
};

struct Rig {
  std::string source_path;
  std::vector<Camera> cameras;  ///< camera_from_world maps the actor frame (m) to each camera
  double file_unit_m = 1.0;     ///< metres per translation unit of the file (after the unit rule)
  /// The placement's transform (load_rig): the file's camera_from_world, in metres, is each
  /// camera's camera_from_world · actor_from_world. Identity for a rig not loaded from a file.
  Eigen::Isometry3d actor_from_world = Eigen::Isometry3d::Identity();
  bool facing_from_cameras = false;  ///< the facing came from the cameras' centroid (no facing given)
};

/// Loads a calibration file and applies `placement`. Throws Error "FILE:LINE: what" for a
/// malformed file (toml++'s line), "FILE:LINE: section.field: what" for a bad or missing field.
Rig load_rig(const std::string& path, const RigPlacement& placement = {},
             RigUnit unit = RigUnit::kFromFile);

/// actor_from_world for `placement`, given the camera centres in the calibration world (m) for
/// the default facing. Throws Error for a zero up vector or a facing parallel to up.
Eigen::Isometry3d actor_from_world(const RigPlacement& placement,
                                   const std::vector<Eigen::Vector3d>& camera_centres_world);

/// Rodrigues vector <-> rotation matrix (angle = norm, axis = direction).
Eigen::Matrix3d rotation_from_rodrigues(const Eigen::Vector3d& rodrigues);
Eigen::Vector3d rodrigues_from_rotation(const Eigen::Matrix3d& rotation);

/// The rig as a calibration.toml in metres (`[metadata] unit = "m"`), cameras as `cam_N`.
std::string rig_to_toml(const Rig& rig);

/// The text of `rig`'s calibration file (rig.source_path, as load_rig read it) with each camera's
/// `rotation` and `translation` replaced by `cameras`' camera_from_world (the actor frame, as in
/// Rig::cameras; same count and order), taken back to the file's world (rig.actor_from_world)
/// and unit (rig.file_unit_m). Every other byte stays: names, sizes, K, distortions, comments,
/// metadata; when rig's facing came from the cameras (facing_from_cameras), which the new poses
/// would move, `[metadata] facing` is set to the one it was loaded with. Throws Error
/// "FILE:LINE: what" if the file no longer holds rig's cameras.
std::string rig_file_with_poses(const Rig& rig, const std::vector<Camera>& cameras);

}  // namespace mocap::sim
