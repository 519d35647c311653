// One calibrated camera: OpenCV pinhole with radial-tangential distortion (k1 k2 p1 p2 k3).
//
// Pixel convention (OpenCV): pixel (u, v) = column u, row v, y down; integer coordinates are pixel
// centres, so the image spans [-0.5, w - 0.5] × [-0.5, h - 0.5].
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mocap::sim {

struct Camera {
  std::string name;
  int32_t width_px = 0;
  int32_t height_px = 0;
  Eigen::Matrix3d intrinsics = Eigen::Matrix3d::Identity();  ///< K: fx, fy, cx, cy in pixels
  std::array<double, 5> distortion{};                        ///< k1 k2 p1 p2 k3 (OpenCV order)
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();  ///< world in metres

  /// Camera centre in world coordinates (m).
  Eigen::Vector3d centre_world() const;

  /// Applies the lens distortion to undistorted normalised coordinates (x/z, y/z).
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  /// Inverse of distort() by fixed-point iteration (as OpenCV's undistortPoints), to 1e-12 or
  /// 50 iterations; exact for a camera without distortion.
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const;

  /// Projects a world point (m) to a pixel, with distortion. Returns false (and leaves `pixel`
  /// untouched) if the point is not in front of the camera (z <= 1e-9 m).
  bool project(const Eigen::Vector3d& point_world, Eigen::Vector2d& pixel) const;
  /// The same, throwing Error for a point behind the camera.
  Eigen::Vector2d project(const Eigen::Vector3d& point_world) const;

  /// Direction of the ray through `pixel` in the camera frame, scaled so that z = 1 (so a ray
  /// parameter t is the z-depth in metres).
  Eigen::Vector3d ray_camera(const Eigen::Vector2d& pixel) const;

  /// Per-pixel ray directions in the camera frame (z = 1), row-major, computed once per camera:
  /// 3 floats per pixel, x y z. Undistortion is iterative, so rendering reads this table.
  std::vector<float> ray_table_camera() const;
};

}  // namespace mocap::sim
