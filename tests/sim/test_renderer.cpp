#include <doctest/doctest.h>
#include <mocap/sim/body.h>
#include <mocap/sim/error.h>
#include <mocap/sim/renderer.h>
#include <mocap/sim/skinning.h>

#include <cmath>
#include <map>
#include <mutex>

using namespace mocap::sim;

namespace {

struct Mesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<uint32_t, 3>> triangles;
};

// Icosahedron subdivided `levels` times, vertices on the unit sphere.
Mesh unit_icosphere(int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<uint32_t, 3>> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                            {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                            {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                            {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoints;
    const auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const uint32_t index = static_cast<uint32_t>(v.size() - 1);
      midpoints[key] = index;
      return index;
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (const auto& tri : f) {
      const uint32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = next;
  }
  Mesh mesh;
  for (const auto& p : v) mesh.positions.push_back(p.cast<float>());
  mesh.triangles = f;
  return mesh;
}

// Smallest distance from the centre to a face plane, as a fraction of the radius: the inscribed
// polyhedron's silhouette lies between the spheres of this radius and of the full radius.
double inradius_fraction(const Mesh& mesh) {
  double smallest = 1;
  for (const auto& tri : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[tri[0]].cast<double>(), b = mesh.positions[tri[1]].cast<double>(),
                          c = mesh.positions[tri[2]].cast<double>();
    smallest = std::min(smallest, std::abs((b - a).cross(c - a).normalized().dot(a)));
  }
  return smallest;
}

Mesh sphere(const Eigen::Vector3d& centre, double radius_m, int levels = 5) {
  Mesh mesh = unit_icosphere(levels);
  for (auto& p : mesh.positions) p = (centre + radius_m * p.cast<double>()).cast<float>();
  return mesh;
}

Rig one_camera_rig(const std::array<double, 5>& distortion = {}) {
  Camera camera;
  camera.name = "axis";
  camera.width_px = 640;
  camera.height_px = 480;
  camera.intrinsics << 600, 0, 320, 0, 600, 240, 0, 0, 1;
  camera.distortion = distortion;
  Rig rig;
  rig.cameras.push_back(camera);
  return rig;
}

struct Stats {
  int64_t area = 0;
  int32_t x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;  // inclusive extent of person pixels
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};

Stats stats(const CameraImage& image) {
  Stats s;
  for (int32_t y = 0; y < image.height_px; ++y) {
    for (int32_t x = 0; x < image.width_px; ++x) {
      if (!image.mask[static_cast<size_t>(y * image.width_px + x)]) continue;
      ++s.area;
      s.x0 = std::min(s.x0, x), s.x1 = std::max(s.x1, x), s.y0 = std::min(s.y0, y), s.y1 = std::max(s.y1, y);
      s.centroid += Eigen::Vector2d(x, y);
    }
  }
  if (s.area) s.centroid /= static_cast<double>(s.area);
  return s;
}

CameraImage render_one(const Rig& rig, const Mesh& mesh, const RenderOptions& options = {},
                       const std::vector<uint8_t>& parts = {}) {
  Renderer renderer(rig, mesh.triangles, static_cast<uint32_t>(mesh.positions.size()), parts, options);
  std::vector<CameraImage> images;
  renderer.render(mesh.positions, images);
  return images.at(0);
}

}  // namespace

TEST_SUITE("renderer") {
  TEST_CASE("a sphere on the optical axis renders as the closed-form disc") {
    const double radius_m = 0.5, distance_m = 3.0, f = 600;
    const Mesh mesh = sphere({0, 0, distance_m}, radius_m);
    const double inradius = inradius_fraction(unit_icosphere(5));
    const double rho = f * radius_m / std::sqrt(distance_m * distance_m - radius_m * radius_m);  // 101.4 px
    const double r_in = radius_m * inradius;
    const double rho_in = f * r_in / std::sqrt(distance_m * distance_m - r_in * r_in);
    REQUIRE(rho - rho_in < 0.05);  // the tessellation costs less than 0.05 px of radius
    const CameraImage image = render_one(one_camera_rig(), mesh);
    const Stats s = stats(image);
    // Every pixel centre well inside the inscribed disc is set, every one outside the sphere's is clear.
    int64_t wrong = 0;
    for (int32_t y = 0; y < 480; ++y) {
      for (int32_t x = 0; x < 640; ++x) {
        const double r = std::hypot(x - 320.0, y - 240.0);
        const bool set = image.mask[static_cast<size_t>(y * 640 + x)] != 0;
        if ((r < rho_in - 1e-3 && !set) || (r > rho + 1e-3 && set)) ++wrong;
      }
    }
    CHECK(wrong == 0);
    const double equivalent_radius = std::sqrt(s.area / M_PI);
    CHECK(equivalent_radius > rho_in - 1.0);
    CHECK(equivalent_radius < rho + 1.0);
    CHECK(std::abs(equivalent_radius - rho) < 0.1);
    CHECK(std::abs(s.x0 - (320 - rho)) <= 1.0);
    CHECK(std::abs(s.x1 - (320 + rho)) <= 1.0);
    CHECK(std::abs(s.y0 - (240 - rho)) <= 1.0);
    CHECK(std::abs(s.y1 - (240 + rho)) <= 1.0);
  }

  TEST_CASE("an off-axis sphere's bounding box matches its tangent planes") {
    const Eigen::Vector3d centre(0.8, -0.5, 3.5);
    const double radius_m = 0.3;
    const CameraImage image = render_one(one_camera_rig(), sphere(centre, radius_m));
    const Stats s = stats(image);
    // Extreme columns: planes x = k z through the camera centre tangent to the sphere.
    const auto extent = [&](double lateral, double principal, int side) {
      const double angle = std::atan2(lateral, centre.z()) + side * std::asin(radius_m / std::hypot(lateral, centre.z()));
      return principal + 600 * std::tan(angle);
    };
    CHECK(std::abs(s.x0 - extent(centre.x(), 320, -1)) <= 1.0);
    CHECK(std::abs(s.x1 - extent(centre.x(), 320, +1)) <= 1.0);
    CHECK(std::abs(s.y0 - extent(centre.y(), 240, -1)) <= 1.0);
    CHECK(std::abs(s.y1 - extent(centre.y(), 240, +1)) <= 1.0);
  }

  TEST_CASE("a small sphere at a point lands where the distorted camera model projects it") {
    const Rig rig = one_camera_rig({-0.2, 0.05, 0.001, -0.002, 0.0});
    const Eigen::Vector3d point(0.9, 0.5, 3.0);
    const CameraImage image = render_one(rig, sphere(point, 0.04, 4));
    const Stats s = stats(image);
    REQUIRE(s.area > 100);
    const Eigen::Vector2d projected = rig.cameras[0].project(point);
    const Eigen::Vector2d pinhole(320 + 600 * point.x() / point.z(), 240 + 600 * point.y() / point.z());
    CHECK((s.centroid - projected).norm() < 0.25);
    CHECK((pinhole - projected).norm() > 4.0);  // the distortion is real and was applied
  }

  TEST_CASE("a body joint projects inside the rendered silhouette in both paper cameras") {
    const Body body = load_body(default_body_path());
    const Rig rig = load_rig(std::string(MOCAP_DATA_DIR) + "/rigs/paper_2cam.toml");
    std::vector<Eigen::Vector3f> positions;
    skin(body, rest_pose(body.skeleton), positions);
    Renderer renderer(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()));
    std::vector<CameraImage> images;
    renderer.render(positions, images);
    const std::vector<Eigen::Isometry3d> joints = world_from_joint(body.skeleton, rest_pose(body.skeleton));
    for (const char* name : {"spine01", "head", "upperleg01.L", "lowerleg01.R"}) {
      const Eigen::Vector3d joint = joints[static_cast<size_t>(body.skeleton.require(name, "test"))].translation();
      for (size_t c = 0; c < 2; ++c) {
        const Eigen::Vector2d pixel = rig.cameras[c].project(joint);
        const size_t index = static_cast<size_t>(std::lround(pixel.y())) * 640 + static_cast<size_t>(std::lround(pixel.x()));
        INFO(name, " camera ", c);
        CHECK(images[c].mask.at(index) == 255);
      }
    }
    // The body fills most of the frame's height (about 330 of 480 px) and stays inside it.
    for (const CameraImage& image : images) {
      const Stats s = stats(image);
      CHECK(s.y1 - s.y0 > 300);
      CHECK(s.y1 - s.y0 < 360);
      CHECK(s.y0 > 0);
      CHECK(s.y1 < 479);
    }
  }

  TEST_CASE("rays are cast only inside the projected bounding box") {
    const Mesh mesh = sphere({0.3, 0.2, 4.0}, 0.25);
    Renderer renderer(one_camera_rig(), mesh.triangles, static_cast<uint32_t>(mesh.positions.size()));
    std::vector<CameraImage> images;
    renderer.render(mesh.positions, images);
    const PixelBox box = images[0].rendered_box;
    CHECK(box.area() < 640 * 480 / 10);
    CHECK(renderer.rays_cast() > 0);
    CHECK(renderer.rays_cast() <= static_cast<uint64_t>(box.area()));
    const Stats s = stats(images[0]);
    REQUIRE(s.area > 0);
    CHECK(s.x0 >= box.x0 + 1);
    CHECK(s.x1 < box.x1 - 1);
    CHECK(s.y0 >= box.y0 + 1);
    CHECK(s.y1 < box.y1 - 1);
  }

  TEST_CASE("two distant spheres skip the empty tiles between them and lose no pixel") {
    const Mesh left = sphere({-0.8, 0.3, 3.0}, 0.1, 3), right = sphere({0.8, -0.3, 3.0}, 0.1, 3);
    Mesh both = left;
    const uint32_t offset = static_cast<uint32_t>(left.positions.size());
    both.positions.insert(both.positions.end(), right.positions.begin(), right.positions.end());
    for (auto tri : right.triangles) both.triangles.push_back({tri[0] + offset, tri[1] + offset, tri[2] + offset});
    Renderer renderer(one_camera_rig(), both.triangles, static_cast<uint32_t>(both.positions.size()));
    std::vector<CameraImage> images;
    renderer.render(both.positions, images);
    CHECK(renderer.rays_cast() * 10 < static_cast<uint64_t>(images[0].rendered_box.area()));
    const CameraImage a = render_one(one_camera_rig(), left), b = render_one(one_camera_rig(), right);
    std::vector<uint8_t> expected(a.mask.size());
    for (size_t i = 0; i < expected.size(); ++i) expected[i] = a.mask[i] | b.mask[i];
    CHECK(stats(images[0]).area > 2000);
    CHECK(images[0].mask == expected);
  }

  TEST_CASE("a mesh outside the view casts no rays and one reaching behind the camera casts all") {
    const Mesh outside = sphere({5.0, 0, 2.0}, 0.2, 2);
    Renderer renderer(one_camera_rig(), outside.triangles, static_cast<uint32_t>(outside.positions.size()));
    std::vector<CameraImage> images;
    renderer.render(outside.positions, images);
    CHECK(renderer.rays_cast() == 0);
    CHECK(stats(images[0]).area == 0);
    const Mesh around = sphere({0, 0, 0.5}, 1.0, 2);  // contains the camera centre
    renderer.render(around.positions, images);
    CHECK(renderer.rays_cast() == 640u * 480u);
  }

  TEST_CASE("depth is the camera z of the surface and part ids follow the front triangle") {
    Mesh front = sphere({0, 0, 3.0}, 0.5, 4), back = sphere({0.5, 0, 4.0}, 0.5, 4);
    Mesh both = front;
    const uint32_t offset = static_cast<uint32_t>(front.positions.size());
    both.positions.insert(both.positions.end(), back.positions.begin(), back.positions.end());
    for (auto tri : back.triangles) both.triangles.push_back({tri[0] + offset, tri[1] + offset, tri[2] + offset});
    std::vector<uint8_t> parts(front.triangles.size(), 3);
    parts.resize(both.triangles.size(), 7);
    RenderOptions options;
    options.depth = true;
    options.parts = true;
    const CameraImage image = render_one(one_camera_rig(), both, options, parts);
    REQUIRE(image.depth_m.size() == 640u * 480u);
    REQUIRE(image.part.size() == 640u * 480u);
    const auto at = [](int x, int y) { return static_cast<size_t>(y * 640 + x); };
    CHECK(image.depth_m[at(320, 240)] == doctest::Approx(2.5).epsilon(1e-3));
    CHECK(image.part[at(320, 240)] == 3);
    // Right of the front sphere's disc (radius ~101 px), the back sphere is seen.
    const size_t back_pixel = at(320 + 130, 240);
    CHECK(image.part[back_pixel] == 7);
    CHECK(image.depth_m[back_pixel] > 3.4f);
    CHECK(image.part[at(5, 5)] == 0);
    CHECK(image.depth_m[at(5, 5)] == 0.0f);
    // The hit test and the occlusion test agree on the mask.
    CHECK(render_one(one_camera_rig(), both).mask == image.mask);
  }

  TEST_CASE("refitting and rebuilding the acceleration structure give the same silhouettes") {
    const Mesh first = sphere({0, 0, 3.0}, 0.5, 4);
    Mesh moved = first;
    for (size_t i = 0; i < moved.positions.size(); ++i) {
      // A non-rigid change: squash and shift.
      moved.positions[i] = Eigen::Vector3f(1.4f * first.positions[i].x() + 0.2f, 0.6f * first.positions[i].y(), first.positions[i].z());
    }
    RenderOptions refit, rebuild;
    rebuild.accel_update = AccelUpdate::kRebuildLow;
    Renderer a(one_camera_rig(), first.triangles, static_cast<uint32_t>(first.positions.size()), {}, refit);
    Renderer b(one_camera_rig(), first.triangles, static_cast<uint32_t>(first.positions.size()), {}, rebuild);
    std::vector<CameraImage> ia, ib;
    a.render(first.positions, ia);
    a.render(moved.positions, ia);
    b.render(moved.positions, ib);
    CHECK(stats(ia[0]).area > 0);
    CHECK(ia[0].mask == ib[0].mask);
  }

  TEST_CASE("a camera replaced after the geometry renders as a renderer built with it") {
    const Mesh mesh = sphere({0.1, -0.05, 3.0}, 0.5, 4);
    const Rig rig = one_camera_rig();
    Camera moved = rig.cameras[0];
    moved.camera_from_world = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 1, 0).normalized()) * moved.camera_from_world;
    moved.camera_from_world.translation() += Eigen::Vector3d(0.04, -0.02, 0.1);
    Rig moved_rig = rig;
    moved_rig.cameras[0] = moved;
    Renderer replaced(rig, mesh.triangles, static_cast<uint32_t>(mesh.positions.size()));
    Renderer fresh(moved_rig, mesh.triangles, static_cast<uint32_t>(mesh.positions.size()));
    std::vector<CameraImage> before, expected;
    replaced.render(mesh.positions, before);
    replaced.set_camera(0, moved);
    CameraImage after;
    replaced.render_camera(0, after);
    fresh.render(mesh.positions, expected);
    CHECK(stats(after).area > 0);
    CHECK(after.mask != before[0].mask);
    CHECK(after.mask == expected[0].mask);
    CHECK(replaced.projected_box(0).x0 == fresh.projected_box(0).x0);
    CHECK(replaced.projected_box(0).y1 == fresh.projected_box(0).y1);
    Camera wider = moved;
    wider.width_px += 2;
    CHECK_THROWS_WITH_AS(replaced.set_camera(0, wider), doctest::Contains("changes the image size"), Error);
  }

  TEST_CASE("a wrong vertex count or an out-of-range index is refused") {
    const Mesh mesh = sphere({0, 0, 3.0}, 0.5, 1);
    Renderer renderer(one_camera_rig(), mesh.triangles, static_cast<uint32_t>(mesh.positions.size()));
    std::vector<CameraImage> images;
    std::vector<Eigen::Vector3f> short_positions(mesh.positions.begin(), mesh.positions.end() - 1);
    CHECK_THROWS_AS(renderer.render(short_positions, images), Error);
    CHECK_THROWS_WITH_AS(Renderer(one_camera_rig(), mesh.triangles, 3), doctest::Contains("triangle 0 uses vertex"), Error);
  }

  TEST_CASE("a multi-threaded run gives the serial images and calls the in-order stage in order") {
    const Mesh base = sphere({0, 0, 3.0}, 0.3, 3);
    const int32_t frames = 12;
    const auto positions = [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
      out = base.positions;
      for (auto& p : out) p.x() += 0.05f * static_cast<float>(frame);
    };
    std::vector<int64_t> areas(frames, -1);
    std::vector<int32_t> order;
    std::mutex mutex;
    RenderRunOptions run;
    run.threads = 2;
    run.progress = false;
    render_frames(one_camera_rig(), base.triangles, static_cast<uint32_t>(base.positions.size()), {}, {}, frames, positions,
                  [&](int32_t frame, std::vector<CameraImage>& images) {
                    std::lock_guard<std::mutex> lock(mutex);
                    areas[static_cast<size_t>(frame)] = stats(images[0]).area;
                  },
                  [&](int32_t frame, std::vector<CameraImage>&) { order.push_back(frame); }, run);
    std::vector<int32_t> expected_order(frames);
    for (int32_t i = 0; i < frames; ++i) expected_order[static_cast<size_t>(i)] = i;
    CHECK(order == expected_order);
    Renderer serial(one_camera_rig(), base.triangles, static_cast<uint32_t>(base.positions.size()));
    std::vector<Eigen::Vector3f> p;
    std::vector<CameraImage> images;
    for (int32_t frame = 0; frame < frames; ++frame) {
      positions(frame, p);
      serial.render(p, images);
      CHECK(areas[static_cast<size_t>(frame)] == stats(images[0]).area);
    }
  }

  TEST_CASE("an exception in a worker stops the run and reaches the caller") {
    const Mesh base = sphere({0, 0, 3.0}, 0.3, 2);
    RenderRunOptions run;
    run.threads = 2;
    run.progress = false;
    CHECK_THROWS_WITH_AS(
        render_frames(one_camera_rig(), base.triangles, static_cast<uint32_t>(base.positions.size()), {}, {}, 50,
                      [&](int32_t frame, std::vector<Eigen::Vector3f>& out) {
                        if (frame == 7) throw Error("frame 7 failed");
                        out = base.positions;
                      },
                      {}, [](int32_t, std::vector<CameraImage>&) {}, run),
        "frame 7 failed", Error);
  }
}
