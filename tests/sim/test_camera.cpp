#include <doctest/doctest.h>
#include <mocap/sim/camera.h>
#include <mocap/sim/error.h>

using mocap::sim::Camera;

namespace {

Camera distorted_camera() {
  Camera camera;
  camera.name = "test";
  camera.width_px = 640;
  camera.height_px = 480;
  camera.intrinsics << 600, 0, 320.25, 0, 610, 241.5, 0, 0, 1;
  // Pose2Sim's first camera plus a k3 term: a real phone lens.
  camera.distortion = {-0.0531, 0.151, -0.00012, 0.00065, -0.02};
  return camera;
}

}  // namespace

TEST_SUITE("camera") {
  TEST_CASE("a point on a camera without distortion projects by the pinhole formula") {
    Camera camera;
    camera.width_px = 640;
    camera.height_px = 480;
    camera.intrinsics << 600, 0, 319.5, 0, 600, 239.5, 0, 0, 1;
    const Eigen::Vector2d pixel = camera.project(Eigen::Vector3d(0.1, 0.2, 2.0));
    CHECK(pixel.x() == doctest::Approx(319.5 + 30.0).epsilon(1e-12));
    CHECK(pixel.y() == doctest::Approx(239.5 + 60.0).epsilon(1e-12));
  }

  TEST_CASE("a point behind the camera does not project") {
    Camera camera;
    Eigen::Vector2d pixel(-7, -7);
    CHECK_FALSE(camera.project(Eigen::Vector3d(0, 0, -1), pixel));
    CHECK(pixel == Eigen::Vector2d(-7, -7));
    CHECK_THROWS_AS(camera.project(Eigen::Vector3d(0, 0, -1)), mocap::sim::Error);
  }

  TEST_CASE("undistort inverts distort over the whole image") {
    const Camera camera = distorted_camera();
    double worst = 0;
    for (double x = -0.6; x <= 0.6; x += 0.05) {
      for (double y = -0.45; y <= 0.45; y += 0.05) {
        const Eigen::Vector2d n(x, y);
        worst = std::max(worst, (camera.undistort(camera.distort(n)) - n).norm());
      }
    }
    CHECK(worst < 1e-10);
  }

  TEST_CASE("the ray through a pixel projects back onto that pixel") {
    const Camera camera = distorted_camera();
    double worst_px = 0;
    for (int v = 0; v < 480; v += 37) {
      for (int u = 0; u < 640; u += 41) {
        const Eigen::Vector3d ray = camera.ray_camera(Eigen::Vector2d(u, v));
        CHECK(ray.z() == 1.0);
        worst_px = std::max(worst_px, (camera.project(2.5 * ray) - Eigen::Vector2d(u, v)).norm());
      }
    }
    CHECK(worst_px < 1e-8);
  }

  TEST_CASE("distortion moves an off-centre point by the expected amount") {
    Camera camera = distorted_camera();
    camera.distortion = {-0.2, 0, 0, 0, 0};
    // Normalised (0.4, 0): radial factor 1 - 0.2 · 0.16 = 0.968.
    const Eigen::Vector2d pixel = camera.project(Eigen::Vector3d(0.4, 0, 1));
    CHECK(pixel.x() == doctest::Approx(320.25 + 600 * 0.4 * 0.968).epsilon(1e-12));
    CHECK(pixel.y() == doctest::Approx(241.5).epsilon(1e-12));
  }

  TEST_CASE("the ray table holds every pixel's ray in row-major order") {
    Camera camera = distorted_camera();
    camera.width_px = 16;
    camera.height_px = 8;
    const std::vector<float> table = camera.ray_table_camera();
    REQUIRE(table.size() == 16 * 8 * 3);
    const Eigen::Vector3d ray = camera.ray_camera(Eigen::Vector2d(5, 3));
    const size_t i = (3 * 16 + 5) * 3;
    CHECK(table[i] == doctest::Approx(ray.x()).epsilon(1e-6));
    CHECK(table[i + 1] == doctest::Approx(ray.y()).epsilon(1e-6));
    CHECK(table[i + 2] == 1.0f);
  }

  TEST_CASE("the camera centre inverts camera_from_world") {
    Camera camera;
    camera.camera_from_world = Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 2).normalized());
    const Eigen::Vector3d centre = camera.centre_world();
    CHECK((camera.camera_from_world * centre).norm() < 1e-12);
  }
}
