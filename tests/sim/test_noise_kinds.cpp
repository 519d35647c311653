// The noise kinds of the robustness sweep (docs/robustness.md) through apply_image_noise, the
// entry the evaluator uses: seeded, and the amount applied grows with the amount asked.
#include <doctest/doctest.h>
#include <mocap/sim/error.h>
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

  TEST_CASE("holes clear discs wholly inside the person, never its outline") {
    const std::vector<uint8_t> clean = person_mask();
    const std::vector<uint8_t> holed = noisy("holes=3,hole_radius=4,seed=5", 2);
    CHECK(holed == noisy("holes=3,hole_radius=4,seed=5", 2));
    int64_t cleared = 0;
    for (size_t i = 0; i < clean.size(); ++i) {
      CHECK_FALSE((holed[i] && !clean[i]));  // nothing added
      if (clean[i] && !holed[i]) {
        ++cleared;
        // A one-pixel ring of person stays between every hole and the background.
        const int32_t x = static_cast<int32_t>(i % kW), y = static_cast<int32_t>(i / kW);
        for (int32_t dy = -1; dy <= 1; ++dy)
          for (int32_t dx = -1; dx <= 1; ++dx) CHECK(clean[static_cast<size_t>((y + dy) * kW + x + dx)] != 0);
      }
    }
    // Three discs of radius 2..4: each 13..49 pixels (a 12 px arm has room only for small ones).
    CHECK(cleared >= 3 * 13);
    CHECK(cleared <= 3 * 49);
    // A mask with no room for a hole keeps every pixel.
    std::vector<uint8_t> thin(static_cast<size_t>(kW * kH), 0);
    for (int32_t x = 10; x < 300; ++x) thin[static_cast<size_t>(100 * kW + x)] = 255;
    const std::vector<uint8_t> before = thin;
    std::mt19937_64 rng = noise_rng(1, 0, 0);
    punch_holes(thin, kW, kH, 5, 4, rng);
    CHECK(thin == before);
  }

  TEST_CASE("speckle adds isolated specks on the background anywhere in the frame") {
    const std::vector<uint8_t> clean = person_mask();
    const std::vector<uint8_t> speckled = noisy("speckle=40,speckle_radius=1,seed=5", 3);
    CHECK(speckled == noisy("speckle=40,speckle_radius=1,seed=5", 3));
    CHECK(speckled != noisy("speckle=40,speckle_radius=1,seed=5", 4));
    int64_t added = 0, outside_box = 0;
    for (size_t i = 0; i < clean.size(); ++i) {
      CHECK_FALSE((clean[i] && !speckled[i]));  // nothing removed
      if (speckled[i] && !clean[i]) {
        ++added;
        const int32_t x = static_cast<int32_t>(i % kW), y = static_cast<int32_t>(i / kW);
        outside_box += x < 130 || x >= 280 || y < 40 || y >= 200;
      }
    }
    // 40 five-pixel crosses, minus overlaps and the parts on the person or off the frame.
    CHECK(added > 40 * 5 / 2);
    CHECK(added <= 40 * 5);
    // The person's box is a third of the frame: most specks land outside it.
    CHECK(outside_box > added / 2);
  }

  TEST_CASE("outline flips flip about that fraction of the band around the outline and nothing else") {
    const std::vector<uint8_t> clean = person_mask();
    std::vector<uint8_t> outer = clean, inner = clean;
    dilate(outer, kW, kH, 2);
    erode(inner, kW, kH, 2);
    int64_t band = 0, flipped_in_band = 0, flipped_elsewhere = 0;
    const std::vector<uint8_t> flipped = noisy("outline_flips=0.05,outline_px=2,seed=9", 0);
    CHECK(flipped == noisy("outline_flips=0.05,outline_px=2,seed=9", 0));
    for (size_t i = 0; i < clean.size(); ++i) {
      const bool in_band = outer[i] != inner[i];
      band += in_band;
      const bool changed = (flipped[i] != 0) != (clean[i] != 0);
      (in_band ? flipped_in_band : flipped_elsewhere) += changed;
    }
    CHECK(flipped_elsewhere == 0);
    // The band is 2 px on either side of the 620 px outline (about 2480 pixels); 5 % of it flipped,
    // within 4 sigma.
    CHECK(band == doctest::Approx(4 * 620).epsilon(0.05));
    const double expected = 0.05 * static_cast<double>(band);
    CHECK(std::abs(static_cast<double>(flipped_in_band) - expected) < 4 * std::sqrt(expected));
  }

  TEST_CASE("the new keys parse and reject values out of range") {
    const NoiseSpec spec = parse_noise_spec("holes=3,hole_radius=5,speckle=10,speckle_radius=2,outline_flips=0.05,outline_px=3");
    CHECK(spec.hole_count == 3);
    CHECK(spec.hole_radius_px == 5);
    CHECK(spec.speckle_count == 10);
    CHECK(spec.speckle_radius_px == 2);
    CHECK(spec.outline_flip_fraction == 0.05);
    CHECK(spec.outline_px == 3);
    CHECK(spec.any_image_noise());
    CHECK_THROWS_WITH_AS(parse_noise_spec("outline_flips=1.5"), doctest::Contains("'outline_flips' is a fraction"), Error);
    CHECK_THROWS_WITH_AS(parse_noise_spec("outline_px=0"), doctest::Contains("'outline_px' needs a whole number >= 1"), Error);
    CHECK_THROWS_WITH_AS(parse_noise_spec("holes=-1"), doctest::Contains("'holes' needs a whole number"), Error);
    CHECK_THROWS_WITH_AS(parse_noise_spec("hole_radius=0.5"), doctest::Contains("'hole_radius' is in [1, 10000]"), Error);
  }
}
