#include "synthetic_model.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace mocap::test {

Mask blank_mask(int32_t width, int32_t height) {
  Mask mask;
  mask.width = width;
  mask.height = height;
  mask.pixels.assign(static_cast<size_t>(width) * height, 0);
  return mask;
}

void fill_rect(Mask& mask, int32_t x0, int32_t y0, int32_t x1, int32_t y1, uint8_t value) {
  for (int32_t y = y0; y <= y1; ++y)
    for (int32_t x = x0; x <= x1; ++x)
      if (x >= 0 && y >= 0 && x < mask.width && y < mask.height)
        mask.pixels[static_cast<size_t>(y) * mask.width + x] = value;
}

void fill_ellipse(Mask& mask, double cx, double cy, double rx, double ry, uint8_t value) {
  for (int32_t y = 0; y < mask.height; ++y)
    for (int32_t x = 0; x < mask.width; ++x) {
      const double u = (x + 0.5 - cx) / rx, v = (y + 0.5 - cy) / ry;
      if (u * u + v * v <= 1.0) mask.pixels[static_cast<size_t>(y) * mask.width + x] = value;
    }
}

void fill_bar(Mask& mask, double cx, double cy, double angle_rad, double length, double thickness,
              uint8_t value) {
  const double ux = std::cos(angle_rad), uy = -std::sin(angle_rad);  // image y points down
  for (int32_t y = 0; y < mask.height; ++y)
    for (int32_t x = 0; x < mask.width; ++x) {
      const double px = x + 0.5 - cx, py = y + 0.5 - cy;
      const double along = px * ux + py * uy;
      const double across = -px * uy + py * ux;
      if (std::abs(along) <= length / 2 && std::abs(across) <= thickness / 2)
        mask.pixels[static_cast<size_t>(y) * mask.width + x] = value;
    }
}

std::vector<Mask> bar_scene(double angle_rad, int32_t width, int32_t height) {
  std::vector<Mask> masks;
  masks.push_back(blank_mask(width, height));
  masks.push_back(blank_mask(width, height));
  // A bar plus a fixed disc, so the crop keeps the bar's position information.
  fill_bar(masks[0], width * 0.5, height * 0.5, angle_rad, height * 0.8, height * 0.08);
  fill_ellipse(masks[0], width * 0.5, height * 0.5, height * 0.1, height * 0.1);
  fill_bar(masks[1], width * 0.5, height * 0.5, angle_rad / 2 + 0.35, height * 0.7, height * 0.1);
  return masks;
}

void rot6d_about_z(double angle_rad, float* six_out) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  // First column (c, s, 0), second (−s, c, 0).
  six_out[0] = static_cast<float>(c);
  six_out[1] = static_cast<float>(s);
  six_out[2] = 0.0f;
  six_out[3] = static_cast<float>(-s);
  six_out[4] = static_cast<float>(c);
  six_out[5] = 0.0f;
}

BlobContents bar_model(int32_t n, double lo_rad, double hi_rad, int32_t k, int32_t k_out, int32_t width,
                       int32_t height) {
  BlobContents c;
  c.n = n;
  c.m = 2;
  c.d = 2;
  c.pose_dim = 6;
  c.k = k;
  c.k_out = k_out;
  c.reg = 1e-3;
  c.pose_encoding = kPoseEncodingRot6d;
  const int32_t words = words_per_image(c.m);
  c.packed_images.resize(static_cast<size_t>(n) * words);
  for (int32_t i = 0; i < n; ++i) {
    const double a = n == 1 ? lo_rad : lo_rad + (hi_rad - lo_rad) * i / (n - 1);
    const std::vector<Mask> masks = bar_scene(a, width, height);
    const FrameView frames[2] = {masks[0].view(), masks[1].view()};
    const Status st = preprocess_frames(frames, 2, 1, c.packed_images.data() + static_cast<size_t>(i) * words);
    if (!st.ok()) throw std::runtime_error("bar_model: preprocessing a synthetic scene failed");
    c.kernel_weights.push_back(static_cast<float>(std::cos(a)));
    c.kernel_weights.push_back(static_cast<float>(std::sin(a)));
    float six[6];
    rot6d_about_z(a, six);
    c.training_poses.insert(c.training_poses.end(), six, six + 6);
  }
  c.training_embedding = c.kernel_weights;
  const double k_matrix[9] = {600, 0, 100, 0, 600, 80, 0, 0, 1};
  const double distortions[5] = {0, 0, 0, 0, 0};
  const double pose0[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 3.2};
  const double pose1[12] = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 3.2};
  c.cameras.push_back(make_blob_camera("cam_0", 200, 160, k_matrix, distortions, pose0));
  c.cameras.push_back(make_blob_camera("cam_1", 200, 160, k_matrix, distortions, pose1));
  const float zero[3] = {0, 0, 0};
  const float x_axis[3] = {1, 0, 0};
  c.joints.push_back(make_blob_joint("root", -1, false, zero, zero));
  c.joints.push_back(make_blob_joint("bar", 0, true, zero, x_axis));
  c.eigenvalues = {1e-6, 2e-6};
  c.metadata = make_blob_metadata("synthetic-bar", "test", 42, 1.0);
  return c;
}

std::vector<uint64_t> random_images(int32_t n, int32_t m, uint64_t seed, double density) {
  const int32_t words = words_per_image(m);
  std::vector<uint64_t> images(static_cast<size_t>(n) * words, 0);
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution bit(density);
  const int32_t bits = m * kTileBits;
  for (int32_t j = 0; j < n; ++j)
    for (int32_t b = 0; b < bits; ++b)
      if (bit(rng)) images[static_cast<size_t>(j) * words + b / 64] |= uint64_t(1) << (b % 64);
  return images;
}

}  // namespace mocap::test
