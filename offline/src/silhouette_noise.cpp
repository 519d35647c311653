#include "mocap/offline/silhouette_noise.h"

#include <algorithm>
#include <cmath>

#include "mocap/sim/error.h"
#include "mocap/sim/noise.h"

namespace mocap::offline {

namespace {

struct Box {
  int32_t x0, y0, x1, y1;  // inclusive
};

// Copies the box of `mask` out, runs `f` on the crop, writes it back.
template <class F>
void on_crop(std::vector<uint8_t>& mask, int32_t width, const Box& b, F&& f) {
  const int32_t w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
  std::vector<uint8_t> crop(static_cast<size_t>(w) * h);
  for (int32_t y = 0; y < h; ++y)
    std::copy_n(mask.begin() + (static_cast<ptrdiff_t>(b.y0 + y) * width + b.x0), w, crop.begin() + static_cast<ptrdiff_t>(y) * w);
  f(crop, w, h);
  for (int32_t y = 0; y < h; ++y)
    std::copy_n(crop.begin() + static_cast<ptrdiff_t>(y) * w, w, mask.begin() + (static_cast<ptrdiff_t>(b.y0 + y) * width + b.x0));
}

}  // namespace

void apply_silhouette_noise(const sim::NoiseSpec& noise, std::vector<uint8_t>& mask, int32_t width, int32_t height,
                            std::mt19937_64& rng) {
  Box box{width, height, -1, -1};
  for (int32_t y = 0; y < height; ++y)
    for (int32_t x = 0; x < width; ++x)
      if (mask[static_cast<size_t>(y) * width + x]) {
        box.x0 = std::min(box.x0, x);
        box.y0 = std::min(box.y0, y);
        box.x1 = std::max(box.x1, x);
        box.y1 = std::max(box.y1, y);
      }
  if (box.x1 < 0) return;  // empty: preprocessing reports it
  const int32_t grow = noise.dilate_px + (noise.outline_flip_fraction > 0 ? noise.outline_px : 0);
  const Box grown{std::max(0, box.x0 - grow), std::max(0, box.y0 - grow), std::min(width - 1, box.x1 + grow),
                  std::min(height - 1, box.y1 + grow)};
  on_crop(mask, width, grown, [&](std::vector<uint8_t>& crop, int32_t w, int32_t h) {
    if (noise.blob_count > 0) sim::remove_blobs(crop, w, h, noise.blob_count, noise.blob_radius_px, rng);
    if (noise.hole_count > 0) sim::punch_holes(crop, w, h, noise.hole_count, noise.hole_radius_px, rng);
    if (noise.erode_px > 0) sim::erode(crop, w, h, noise.erode_px);
    if (noise.dilate_px > 0) sim::dilate(crop, w, h, noise.dilate_px);
    if (noise.outline_flip_fraction > 0) sim::flip_outline(crop, w, h, noise.outline_flip_fraction, noise.outline_px, rng);
  });
  if (noise.flip_fraction > 0)
    on_crop(mask, width, box, [&](std::vector<uint8_t>& crop, int32_t, int32_t) {
      sim::flip_pixels(crop, noise.flip_fraction, rng);
    });
  if (noise.speckle_count > 0) sim::add_speckle(mask, width, height, noise.speckle_count, noise.speckle_radius_px, rng);
}

void flip_tile_bits(uint64_t* packed, int32_t bits, double fraction, std::mt19937_64& rng) {
  std::bernoulli_distribution flip(fraction);
  for (int32_t b = 0; b < bits; ++b)
    if (flip(rng)) packed[b / 64] ^= uint64_t{1} << (b % 64);
}

std::vector<sim::NoiseSpec> training_noise(const sim::NoiseSpec& spec, double fraction, int32_t n) {
  if (!(fraction > 0 && fraction <= 1)) throw sim::Error("--train-noise-fraction: " + std::to_string(fraction) + " is not in (0, 1]");
  if (spec.jitter_rotation_deg > 0 || spec.jitter_translation_mm > 0)
    throw sim::Error("--train-noise: camera jitter (jitter_deg, jitter_mm) is not a segmentation error");
  if (!spec.any_image_noise()) throw sim::Error("--train-noise: no image noise kind given");
  // One setter per kind the spec names; each keeps only its own key of `spec`.
  using Kind = void (*)(const sim::NoiseSpec&, sim::NoiseSpec&, std::mt19937_64&);
  std::vector<Kind> kinds;
  if (spec.erode_px > 0)
    kinds.push_back([](const sim::NoiseSpec& s, sim::NoiseSpec& o, std::mt19937_64& r) {
      o.erode_px = std::uniform_int_distribution<int32_t>(1, s.erode_px)(r);
    });
  if (spec.dilate_px > 0)
    kinds.push_back([](const sim::NoiseSpec& s, sim::NoiseSpec& o, std::mt19937_64& r) {
      o.dilate_px = std::uniform_int_distribution<int32_t>(1, s.dilate_px)(r);
    });
  if (spec.flip_fraction > 0)
    kinds.push_back([](const sim::NoiseSpec& s, sim::NoiseSpec& o, std::mt19937_64&) { o.flip_fraction = s.flip_fraction; });
  if (spec.blob_count > 0)
    kinds.push_back([](const sim::NoiseSpec& s, sim::NoiseSpec& o, std::mt19937_64&) { o.blob_count = s.blob_count; });
  if (spec.hole_count > 0)
    kinds.push_back([](const sim::NoiseSpec& s, sim::NoiseSpec& o, std::mt19937_64&) { o.hole_count = s.hole_count; });
  if (spec.speckle_count > 0)
    kinds.push_back([](const sim::NoiseSpec& s, sim::NoiseSpec& o, std::mt19937_64&) { o.speckle_count = s.speckle_count; });
  if (spec.outline_flip_fraction > 0)
    kinds.push_back([](const sim::NoiseSpec& s, sim::NoiseSpec& o, std::mt19937_64&) {
      o.outline_flip_fraction = s.outline_flip_fraction;
    });
  std::vector<sim::NoiseSpec> out(static_cast<size_t>(n));
  for (int32_t i = 0; i < n; ++i) {
    if (std::floor((i + 1) * fraction) <= std::floor(i * fraction)) continue;
    sim::NoiseSpec& o = out[static_cast<size_t>(i)];
    // The sizes and seed stay the spec's; only the kind and its level are drawn.
    o.blob_radius_px = spec.blob_radius_px;
    o.hole_radius_px = spec.hole_radius_px;
    o.speckle_radius_px = spec.speckle_radius_px;
    o.outline_px = spec.outline_px;
    o.seed = spec.seed;
    std::mt19937_64 rng = sim::noise_rng(spec.seed, static_cast<uint64_t>(i), ~uint64_t{0});
    kinds[std::uniform_int_distribution<size_t>(0, kinds.size() - 1)(rng)](spec, o, rng);
  }
  return out;
}

}  // namespace mocap::offline
