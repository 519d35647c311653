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

}  // namespace mocap::sim
