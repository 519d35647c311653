#include <doctest/doctest.h>
#include <mocap/sim/error.h>
#include <mocap/sim/noise.h>

#include <cmath>

using namespace mocap::sim;

namespace {

constexpr int32_t kW = 640, kH = 480;

std::vector<uint8_t> disc_mask(double cx, double cy, double radius_px) {
  std::vector<uint8_t> mask(static_cast<size_t>(kW * kH), 0);
  for (int32_t y = 0; y < kH; ++y) {
    for (int32_t x = 0; x < kW; ++x) {
      if (std::hypot(x - cx, y - cy) <= radius_px) mask[static_cast<size_t>(y * kW + x)] = 255;
    }
  }
  return mask;
}

int64_t area(const std::vector<uint8_t>& mask) {
  int64_t n = 0;
  for (uint8_t p : mask) n += p ? 1 : 0;
  return n;
}

int64_t differences(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  int64_t n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

}  // namespace

TEST_SUITE("noise") {
  TEST_CASE("5 percent flips change 5 percent of the pixels, the same ones for the same seed") {
    const std::vector<uint8_t> clean = disc_mask(320, 240, 100);
    std::vector<uint8_t> a = clean, b = clean, c = clean;
    std::mt19937_64 rng_a = noise_rng(7, 3, 1), rng_b = noise_rng(7, 3, 1), rng_c = noise_rng(7, 4, 1);
    flip_pixels(a, 0.05, rng_a);
    flip_pixels(b, 0.05, rng_b);
    flip_pixels(c, 0.05, rng_c);
    const double fraction = static_cast<double>(differences(clean, a)) / (kW * kH);
    // Binomial standard deviation at n = 307200: 0.04 percentage points; allow 5 sigma.
    CHECK(fraction == doctest::Approx(0.05).epsilon(0.04));
    CHECK(a == b);
    CHECK(differences(a, c) > 10000);
  }

  TEST_CASE("erosion and dilation by r move a disc's edge by r pixels") {
    const double radius = 80;
    const std::vector<uint8_t> clean = disc_mask(320.3, 240.6, radius);
    for (int32_t r : {1, 3, 6}) {
      std::vector<uint8_t> eroded = clean, dilated = clean;
      erode(eroded, kW, kH, r);
      dilate(dilated, kW, kH, r);
      INFO("r = ", r);
      // Equivalent radii: the edge moves by r (discrete disc structuring element, within 0.5 px).
      CHECK(std::sqrt(area(eroded) / M_PI) == doctest::Approx(radius - r).epsilon(0.5 / (radius - r)));
      CHECK(std::sqrt(area(dilated) / M_PI) == doctest::Approx(radius + r).epsilon(0.5 / (radius + r)));
      // Erosion then keeps only pixels of the original; dilation keeps all of them.
      for (size_t i = 0; i < clean.size(); ++i) {
        if (eroded[i] && !clean[i]) FAIL("eroded pixel outside the original");
        if (clean[i] && !dilated[i]) FAIL("dilation lost a pixel");
      }
    }
  }

  TEST_CASE("erosion removes silhouette pixels at the image border") {
    std::vector<uint8_t> full(static_cast<size_t>(kW * kH), 255);
    erode(full, kW, kH, 2);
    CHECK(area(full) == static_cast<int64_t>(kW - 4) * (kH - 4));
  }

  TEST_CASE("missing blobs cut holes of the asked size out of the person only") {
    const std::vector<uint8_t> clean = disc_mask(320, 240, 120);
    std::vector<uint8_t> holed = clean;
    std::mt19937_64 rng = noise_rng(1, 0, 0);
    remove_blobs(holed, kW, kH, 5, 15, rng);
    const int64_t removed = area(clean) - area(holed);
    // Each blob removes between a 7.5 px disc and a 30×30 px square; they may overlap.
    CHECK(removed >= static_cast<int64_t>(M_PI * 7.5 * 7.5));
    CHECK(removed <= static_cast<int64_t>(5 * 31 * 31));
    for (size_t i = 0; i < clean.size(); ++i) {
      if (holed[i] && !clean[i]) FAIL("a blob added a pixel");
    }
    std::vector<uint8_t> empty(static_cast<size_t>(kW * kH), 0);
    remove_blobs(empty, kW, kH, 5, 15, rng);
    CHECK(area(empty) == 0);
  }

  TEST_CASE("camera jitter rotates and moves the camera by exactly the asked amounts") {
    Camera camera;
    camera.camera_from_world = Eigen::Translation3d(0.1, 0.3, 3.2) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY());
    std::mt19937_64 rng = noise_rng(5, ~uint64_t{0}, 0);
    const Camera jittered = jitter_camera(camera, 0.5, 5.0, rng);
    const Eigen::Isometry3d delta = jittered.camera_from_world * camera.camera_from_world.inverse();
    CHECK(Eigen::AngleAxisd(delta.linear()).angle() * 180 / M_PI == doctest::Approx(0.5).epsilon(1e-9));
    CHECK(delta.translation().norm() == doctest::Approx(0.005).epsilon(1e-9));
    std::mt19937_64 same = noise_rng(5, ~uint64_t{0}, 0);
    CHECK(jitter_camera(camera, 0.5, 5.0, same).camera_from_world.matrix() == jittered.camera_from_world.matrix());
  }

  TEST_CASE("noise specs parse every key and reject unknown ones") {
    const NoiseSpec spec = parse_noise_spec("flips=0.05,erode=2,dilate=1,blobs=3,blob_radius=10,jitter_deg=0.5,jitter_mm=5,seed=7");
    CHECK(spec.flip_fraction == 0.05);
    CHECK(spec.erode_px == 2);
    CHECK(spec.dilate_px == 1);
    CHECK(spec.blob_count == 3);
    CHECK(spec.blob_radius_px == 10);
    CHECK(spec.jitter_rotation_deg == 0.5);
    CHECK(spec.jitter_translation_mm == 5);
    CHECK(spec.seed == 7);
    CHECK_FALSE(parse_noise_spec("none").any_image_noise());
    CHECK_THROWS_WITH_AS(parse_noise_spec("flops=0.1"), doctest::Contains("unknown key 'flops'"), Error);
    CHECK_THROWS_WITH_AS(parse_noise_spec("flips=2"), doctest::Contains("'flips' is a fraction"), Error);
    CHECK_THROWS_WITH_AS(parse_noise_spec("erode=1.5"), doctest::Contains("'erode' needs a whole number"), Error);
    CHECK_THROWS_WITH_AS(parse_noise_spec("erode"), doctest::Contains("expected key=value"), Error);
  }
}
