#include "synthetic_model.h"

#include <cmath>
#include <initializer_list>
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

namespace {

// What both synthetic models share: 2 cameras, d = 2, rot6d, reg 1e-3, room for n images.
BlobContents two_camera_contents(int32_t n, int32_t pose_dim, int32_t k, int32_t k_out) {
  BlobContents c;
  c.n = n;
  c.m = 2;
  c.d = 2;
  c.pose_dim = pose_dim;
  c.k = k;
  c.k_out = k_out;
  c.reg = 1e-3;
  c.pose_encoding = kPoseEncodingRot6d;
  c.packed_images.resize(static_cast<size_t>(n) * words_per_image(c.m));
  c.eigenvalues = {1e-6, 2e-6};
  return c;
}

// Cameras 0 and 1 of `sizes` pixels, 3.2 m from the origin along +z and −x, focal length f px,
// principal point (cx, cy); a root and, below it, one active joint of each name (rest bone +x).
void add_rig_and_skeleton(BlobContents& c, const uint32_t (&sizes)[2][2], double f, double cx, double cy,
                          std::initializer_list<const char*> active_joints) {
  const double k_matrix[9] = {f, 0, cx, 0, f, cy, 0, 0, 1};
  const double distortions[5] = {0, 0, 0, 0, 0};
  const double pose0[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 3.2};
  const double pose1[12] = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 3.2};
  c.cameras.push_back(make_blob_camera("cam_0", sizes[0][0], sizes[0][1], k_matrix, distortions, pose0));
  c.cameras.push_back(make_blob_camera("cam_1", sizes[1][0], sizes[1][1], k_matrix, distortions, pose1));
  const float zero[3] = {0, 0, 0};
  const float x_axis[3] = {1, 0, 0};
  c.joints.push_back(make_blob_joint("root", -1, false, zero, zero));
  for (const char* name : active_joints) c.joints.push_back(make_blob_joint(name, 0, true, zero, x_axis));
}

}  // namespace

BlobContents bar_model(int32_t n, double lo_rad, double hi_rad, int32_t k, int32_t k_out, int32_t width,
                       int32_t height) {
  BlobContents c = two_camera_contents(n, 6, k, k_out);
  const int32_t words = words_per_image(c.m);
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
  add_rig_and_skeleton(c, {{200, 160}, {200, 160}}, 600, 100, 80, {"bar"});
  c.metadata = make_blob_metadata("synthetic-bar", "test", 42, 1.0);
  return c;
}

std::vector<uint64_t> tile_columns_mask(int32_t m, int32_t c0, int32_t c1) {
  std::vector<uint64_t> mask(static_cast<size_t>(words_per_image(m)), 0);
  // Bit r·(m·S) + cam·S + c (pack_tiles' order).
  for (int32_t r = 0; r < kTileSide; ++r)
    for (int32_t cam = 0; cam < m; ++cam)
      for (int32_t c = c0; c < c1; ++c) {
        const int64_t bit = int64_t(r) * m * kTileSide + cam * kTileSide + c;
        mask[static_cast<size_t>(bit / 64)] |= uint64_t(1) << (bit % 64);
      }
  return mask;
}

std::vector<Mask> two_bar_scene(double a_rad, double b_rad) {
  std::vector<Mask> masks;
  const double angles[2][2] = {{a_rad, b_rad}, {a_rad / 2 + 0.35, b_rad / 2 + 0.35}};
  const int32_t sizes[2][2] = {{200, 100}, {240, 120}};
  for (int cam = 0; cam < 2; ++cam) {
    masks.push_back(blank_mask(sizes[cam][0], sizes[cam][1]));
    const double x0 = kTwoBarCrops[cam][0], y0 = kTwoBarCrops[cam][1];
    // Each bar at the centre of its 100 × 100 half: at most 45 px from it, whatever the angle.
    fill_bar(masks.back(), x0 + 50, y0 + 50, angles[cam][0], 80, 10);
    fill_bar(masks.back(), x0 + 150, y0 + 50, angles[cam][1], 80, 10);
  }
  return masks;
}

void two_bar_crops(PixelBox* out) {
  for (int cam = 0; cam < 2; ++cam) {
    const uint16_t* c = kTwoBarCrops[cam];
    out[cam] = PixelBox{c[0], c[1], c[2] - 1, c[3] - 1};
  }
}

BlobContents two_bar_model(int32_t n, double lo_rad, double hi_rad, uint64_t seed, int32_t k, int32_t k_out,
                           std::vector<double>* angles_out) {
  BlobContents c = two_camera_contents(n, 12, k, k_out);
  const int32_t words = words_per_image(c.m);
  PixelBox crops[2];
  two_bar_crops(crops);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(lo_rad, hi_rad);
  for (int32_t i = 0; i < n; ++i) {
    const double a = angle(rng);
    const double b = angle(rng);
    if (angles_out != nullptr) angles_out->insert(angles_out->end(), {a, b});
    const std::vector<Mask> masks = two_bar_scene(a, b);
    const FrameView frames[2] = {masks[0].view(), masks[1].view()};
    const Status st =
        preprocess_frames(frames, 2, 1, c.packed_images.data() + static_cast<size_t>(i) * words, crops);
    if (!st.ok()) throw std::runtime_error("two_bar_model: preprocessing a synthetic scene failed");
    c.kernel_weights.push_back(static_cast<float>(a));
    c.kernel_weights.push_back(static_cast<float>(b));
    float six[12];
    rot6d_about_z(a, six);
    rot6d_about_z(b, six + 6);
    c.training_poses.insert(c.training_poses.end(), six, six + 12);
  }
  c.training_embedding = c.kernel_weights;
  add_rig_and_skeleton(c, {{200, 100}, {240, 120}}, 300, 100, 50, {"left", "right"});
  for (int cam = 0; cam < 2; ++cam)
    for (int i = 0; i < 4; ++i) c.cameras[static_cast<size_t>(cam)].crop[i] = kTwoBarCrops[cam][i];
  c.metadata = make_blob_metadata("synthetic-two-bar", "test", seed, 1.0);
  c.metadata.default_method = 2;  // part-knn
  BlobPart left{}, right{};
  left.first_joint = 0;
  left.joint_count = 1;
  right.first_joint = 1;
  right.joint_count = 1;
  c.parts = {left, right};
  c.part_masks = tile_columns_mask(c.m, 0, kTileSide / 2);
  const std::vector<uint64_t> right_mask = tile_columns_mask(c.m, kTileSide / 2, kTileSide);
  c.part_masks.insert(c.part_masks.end(), right_mask.begin(), right_mask.end());
  return c;
}

void join_two_bar_parts(BlobContents& c, bool chain) {
  BlobPart both{};
  both.first_joint = 0;
  both.joint_count = 2;
  c.parts = {both};
  c.part_masks = tile_columns_mask(c.m, 0, kTileSide);
  if (chain) {
    const float zero[3] = {0, 0, 0}, x_axis[3] = {1, 0, 0};
    c.joints = {c.joints[0], c.joints[1], make_blob_joint("mid", 1, false, zero, x_axis), c.joints[2]};
    c.joints[3].parent = 2;
  }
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
