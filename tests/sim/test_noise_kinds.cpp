// The noise kinds of the robustness sweep (docs/robustness.md) through apply_image_noise, the
// entry the evaluator uses: seeded, and the amount applied grows with the amount asked.
#include <doctest/doctest.h>
#include <mocap/sim/noise.h>

#include <cmath>

using namespace mocap::sim;

namespace {

constexpr int32_t kW = 320, kH = 240;

// A person-like silhouette: a 60×160 px body with a 12 px wide arm sticking out to the right.
std::vector<uint8_t> person_mask() {
  std::vector<uint8_t> mask(static_cast<size_t>(kW * kH), 0);
  for (int32_t y = 40; y < 200; ++y)
    for (int32_t x = 130; x < 190; ++x) mask[static_cast<size_t>(y * kW + x)] = 255;
  for (int32_t y = 70; y < 82; ++y)
    for (int32_t x = 190; x < 280; ++x) mask[static_cast<size_t>(y * kW + x)] = 255;
  return mask;
}

int64_t area(const std::vector<uint8_t>& mask) {
  int64_t n = 0;
  for (uint8_t p : mask) n += p ? 1 : 0;
  return n;
}

std::vector<uint8_t> noisy(const std::string& spec_text, uint64_t frame) {
  const NoiseSpec spec = parse_noise_spec(spec_text);
  std::vector<uint8_t> mask = person_mask();
  std::mt19937_64 rng = noise_rng(spec.seed, frame, 0);
  apply_image_noise(spec, mask, kW, kH, rng);
  return mask;
}

}  // namespace

TEST_SUITE("noise kinds") {
  TEST_CASE("every noise kind of the sweep gives the same mask for the same seed and frame") {
    for (const char* spec : {"flips=0.05,seed=3", "erode=2,seed=3", "dilate=3,seed=3", "blobs=2,blob_radius=20,seed=3"}) {
      CAPTURE(spec);
      CHECK(noisy(spec, 7) == noisy(spec, 7));
      CHECK(noisy(spec, 7) != person_mask());
    }
    // The random kinds draw again for another frame; the morphological ones do not depend on it.
    CHECK(noisy("flips=0.05,seed=3", 7) != noisy("flips=0.05,seed=3", 8));
    CHECK(noisy("blobs=2,blob_radius=20,seed=3", 7) != noisy("blobs=2,blob_radius=20,seed=3", 8));
    CHECK(noisy("erode=2,seed=3", 7) == noisy("erode=2,seed=4", 8));
  }

  TEST_CASE("the sweep's levels remove or add more of the silhouette as they grow") {
    const int64_t clean = area(person_mask());
    int64_t previous_eroded = clean, previous_dilated = clean;
    for (int32_t r = 1; r <= 3; ++r) {
      CAPTURE(r);
      const int64_t eroded = area(noisy("erode=" + std::to_string(r), 0));
      const int64_t dilated = area(noisy("dilate=" + std::to_string(r), 0));
      CHECK(eroded < previous_eroded);
      CHECK(dilated > previous_dilated);
      // The boundary moves by r: about r × perimeter (2 × (60 + 160) + 2 × 90 px), within 25 %.
      const double perimeter = 2.0 * (60 + 160) + 2.0 * 90;
      CHECK(static_cast<double>(clean - eroded) == doctest::Approx(r * perimeter).epsilon(0.25));
      previous_eroded = eroded;
      previous_dilated = dilated;
    }
    // Blobs: the mean removed area over frames grows with the radius (10, 20, 40 px).
    double previous_removed = 0;
    for (int32_t radius : {10, 20, 40}) {
      double removed = 0;
      for (uint64_t frame = 0; frame < 20; ++frame)
        removed += static_cast<double>(clean - area(noisy("blobs=2,blob_radius=" + std::to_string(radius), frame)));
      CAPTURE(radius);
      CHECK(removed > 1.5 * previous_removed);
      previous_removed = removed;
    }
  }
}
