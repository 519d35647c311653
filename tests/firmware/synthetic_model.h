// Synthetic silhouettes and a model built from them, for testing the core end to end without the
// simulator or the trainer: a bar drawn at angle θ in camera 0 and at θ/2 + 20° in camera 1; its
// "pose" is the rotation about z by θ (rot6d, one joint), its embedding (cos θ, sin θ).
#pragma once

#include <cstdint>
#include <vector>

#include "blob_writer.h"
#include "mocap/preprocess.h"

namespace mocap::test {

struct Mask {
  int32_t width = 0;
  int32_t height = 0;
  std::vector<uint8_t> pixels;  ///< row-major, stride = width
  FrameView view() const { return FrameView{pixels.data(), width, height, width}; }
};

Mask blank_mask(int32_t width, int32_t height);
/// Sets the pixels of an axis-aligned rectangle [x0, x1] × [y0, y1] (inclusive) to `value`.
void fill_rect(Mask& mask, int32_t x0, int32_t y0, int32_t x1, int32_t y1, uint8_t value = 255);
/// Sets the pixels within a filled ellipse.
void fill_ellipse(Mask& mask, double cx, double cy, double rx, double ry, uint8_t value = 255);
/// Sets the pixels of a bar of `length` × `thickness` pixels centred at (cx, cy), at `angle_rad`
/// counter-clockwise from +x as seen in the image (y down).
void fill_bar(Mask& mask, double cx, double cy, double angle_rad, double length, double thickness,
              uint8_t value = 255);

/// The two masks of the bar scene at angle θ (W × H each).
std::vector<Mask> bar_scene(double angle_rad, int32_t width = 200, int32_t height = 160);
/// rot6d of the rotation about z by θ.
void rot6d_about_z(double angle_rad, float* six_out);

/// A model over n angles evenly spaced in [lo, hi] (radians), from the bar scene: packed images
/// by preprocess_frames, kernel_weights = training_embedding = (cos θ, sin θ), rot6d poses.
/// The training frames are width × height (the queries may be any size: the crop normalises it).
BlobContents bar_model(int32_t n, double lo_rad, double hi_rad, int32_t k = 8, int32_t k_out = 4,
                       int32_t width = 200, int32_t height = 160);

/// Random packed images with zero pad bits, seeded.
std::vector<uint64_t> random_images(int32_t n, int32_t m, uint64_t seed, double density = 0.5);

}  // namespace mocap::test
