// Synthetic silhouettes and a model built from them, for testing the core end to end without the
// simulator or the trainer: a bar drawn at angle θ in camera 0 and at θ/2 + 20° in camera 1; its
// "pose" is the rotation about z by θ (rot6d, one joint), its embedding (cos θ, sin θ).
#pragma once

#include <cstdint>
#include <string>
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

/// The image bits of tile columns [c0, c1) of every camera of an m-camera image (pad bits zero).
std::vector<uint64_t> tile_columns_mask(int32_t m, int32_t c0, int32_t c1);

/// The two-limb scene of part-knn: each of 2 cameras sees two bars, one in each half of its fixed
/// crop, so tile columns 0..29 show the left limb and 30..59 the right one. Camera 0 (200 × 100,
/// the crop is the whole frame) draws them at angles a and b; camera 1 (240 × 120, crop
/// [20, 220) × [10, 110)) at a/2 + 0.35 and b/2 + 0.35.
std::vector<Mask> two_bar_scene(double a_rad, double b_rad);
/// The cameras' crops, half-open (x0, y0, x1, y1) as in BlobCamera::crop.
inline constexpr uint16_t kTwoBarCrops[2][4] = {{0, 0, 200, 100}, {20, 10, 220, 110}};
/// kTwoBarCrops as preprocess takes them (inclusive boxes), for cameras 0 and 1.
void two_bar_crops(PixelBox* out);

/// A model of n samples of the two-bar scene whose angle pairs are drawn independently and
/// uniformly from [lo, hi] (seeded): two active joints, rot6d about z by a and by b; two parts
/// (joint 0 with tile columns 0..29, joint 1 with 30..59); the cameras' fixed crops; embedding
/// (a, b); default method part-knn. `angles_out` (optional) receives the n pairs.
BlobContents two_bar_model(int32_t n, double lo_rad, double hi_rad, uint64_t seed, int32_t k = 8,
                           int32_t k_out = 4, std::vector<double>* angles_out = nullptr);

/// Puts the two-bar model's two joints into one part (every tile bit in its mask). With `chain`
/// the second joint also hangs off the first through an inactive joint "mid" (joints root, left,
/// mid, right), which makes the part a limb (Estimator::limb_parts); without, they stay siblings.
void join_two_bar_parts(BlobContents& c, bool chain);

/// The 36 joints of the MakeHuman default rig that VMC's bones span (root, legs, spine, arms,
/// neck, head; mocap/runtime/vmc_output.h), rest heads and tails as in
/// data/mesh/makehuman_body_default_rig_joints.json, parents first; the joints named in `active`
/// (which must be listed in this order) are the pose's.
std::vector<BlobJoint> makehuman_body_joints(const std::vector<std::string>& active);
/// The two-bar model on that skeleton: its two joints are upperarm02.L (angle a) and
/// lowerarm01.R (angle b).
BlobContents makehuman_two_bar_model(int32_t n, uint64_t seed);

/// Random packed images with zero pad bits, seeded.
std::vector<uint64_t> random_images(int32_t n, int32_t m, uint64_t seed, double density = 0.5);

}  // namespace mocap::test
