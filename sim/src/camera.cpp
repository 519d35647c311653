#include <mocap/sim/camera.h>
#include <mocap/sim/error.h>

namespace mocap::sim {

Eigen::Vector3d Camera::centre_world() const { return camera_from_world.inverse().translation(); }

Eigen::Vector2d Camera::distort(const Eigen::Vector2d& n) const {
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d Camera::undistort(const Eigen::Vector2d& d) const {
  bool none = true;
  for (double c : distortion) none = none && c == 0.0;
  if (none) return d;
  // OpenCV's fixed-point scheme: x = (d - tangential(x)) / radial(x), converging for lenses whose
  // distortion is monotonic over the image.
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  Eigen::Vector2d x = d;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double r2 = x.squaredNorm();
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2.0 * p1 * x.x() * x.y() + p2 * (r2 + 2.0 * x.x() * x.x());
    const double dy = p1 * (r2 + 2.0 * x.y() * x.y()) + 2.0 * p2 * x.x() * x.y();
    const Eigen::Vector2d next((d.x() - dx) / radial, (d.y() - dy) / radial);
    const double step = (next - x).norm();
    x = next;
    if (step < 1e-12) break;
  }
  return x;
}

bool Camera::project(const Eigen::Vector3d& point_world, Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d p = camera_from_world * point_world;
  if (!(p.z() > 1e-9)) return false;
  const Eigen::Vector2d d = distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  pixel = {intrinsics(0, 0) * d.x() + intrinsics(0, 1) * d.y() + intrinsics(0, 2),
           intrinsics(1, 1) * d.y() + intrinsics(1, 2)};
  return true;
}

Eigen::Vector2d Camera::project(const Eigen::Vector3d& point_world) const {
  Eigen::Vector2d pixel;
  if (!project(point_world, pixel)) {
    throw Error("camera '" + name + "': point is behind the camera");
  }
  return pixel;
}

Eigen::Vector3d Camera::ray_camera(const Eigen::Vector2d& pixel) const {
  const double fx = intrinsics(0, 0), skew = intrinsics(0, 1), cx = intrinsics(0, 2);
  const double fy = intrinsics(1, 1), cy = intrinsics(1, 2);
  const double yd = (pixel.y() - cy) / fy;
  const double xd = (pixel.x() - cx - skew * yd) / fx;
  const Eigen::Vector2d n = undistort(Eigen::Vector2d(xd, yd));
  return {n.x(), n.y(), 1.0};
}

std::vector<float> Camera::ray_table_camera() const {
  std::vector<float> table(static_cast<size_t>(width_px) * static_cast<size_t>(height_px) * 3);
  size_t i = 0;
  for (int32_t v = 0; v < height_px; ++v) {
    for (int32_t u = 0; u < width_px; ++u) {
      const Eigen::Vector3d ray = ray_camera(Eigen::Vector2d(u, v));
      table[i++] = static_cast<float>(ray.x());
      table[i++] = static_cast<float>(ray.y());
      table[i++] = static_cast<float>(ray.z());
    }
  }
  return table;
}

}  // namespace mocap::sim
