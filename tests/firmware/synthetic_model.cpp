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

std::vector<BlobJoint> makehuman_body_joints(const std::vector<std::string>& active) {
  struct Row {
    const char* name;
    int32_t parent;
    double head[3], tail[3];
  };
  static const Row kRows[] = {
    {"root", -1, {0.00000, 0.05639, -0.07609}, {0.00000, 0.07268, 0.01445}},
    {"pelvis.L", 0, {0.00000, 0.07268, 0.01445}, {0.11037, 0.04862, 0.01229}},
    {"upperleg01.L", 1, {0.11037, 0.04862, 0.01229}, {0.10819, -0.03170, 0.02294}},
    {"upperleg02.L", 2, {0.10819, -0.03170, 0.02294}, {0.15812, -0.36948, 0.03202}},
    {"lowerleg01.L", 3, {0.15812, -0.36948, 0.03202}, {0.18887, -0.55713, 0.01556}},
    {"lowerleg02.L", 4, {0.18887, -0.55713, 0.01556}, {0.21962, -0.74479, -0.00091}},
    {"foot.L", 5, {0.21962, -0.74479, -0.00091}, {0.21974, -0.77747, 0.05997}},
    {"pelvis.R", 0, {0.00000, 0.07268, 0.01445}, {-0.11037, 0.04862, 0.01229}},
    {"upperleg01.R", 7, {-0.11037, 0.04862, 0.01229}, {-0.10819, -0.03170, 0.02294}},
    {"upperleg02.R", 8, {-0.10819, -0.03170, 0.02294}, {-0.15812, -0.36948, 0.03202}},
    {"lowerleg01.R", 9, {-0.15812, -0.36948, 0.03202}, {-0.18887, -0.55713, 0.01556}},
    {"lowerleg02.R", 10, {-0.18887, -0.55713, 0.01556}, {-0.21962, -0.74479, -0.00091}},
    {"foot.R", 11, {-0.21962, -0.74479, -0.00091}, {-0.21974, -0.77747, 0.05997}},
    {"spine05", 0, {0.00000, 0.07268, 0.01445}, {0.00000, 0.11868, -0.00963}},
    {"spine04", 13, {0.00000, 0.11868, -0.00963}, {0.00000, 0.18666, 0.01486}},
    {"spine03", 14, {0.00000, 0.18666, 0.01486}, {0.00000, 0.27966, 0.02595}},
    {"spine02", 15, {0.00000, 0.27966, 0.02595}, {0.00000, 0.43285, -0.00713}},
    {"spine01", 16, {0.00000, 0.43285, -0.00713}, {0.00000, 0.58903, 0.00681}},
    {"clavicle.L", 17, {0.02656, 0.51914, 0.06943}, {0.11833, 0.55224, 0.05074}},
    {"shoulder01.L", 18, {0.11833, 0.55224, 0.05074}, {0.16771, 0.52458, 0.01460}},
    {"upperarm01.L", 19, {0.16771, 0.52458, 0.01460}, {0.20594, 0.47645, 0.01245}},
    {"upperarm02.L", 20, {0.20594, 0.47645, 0.01245}, {0.31294, 0.34932, 0.01320}},
    {"lowerarm01.L", 21, {0.31294, 0.34932, 0.01320}, {0.37206, 0.29725, 0.09443}},
    {"lowerarm02.L", 22, {0.37206, 0.29725, 0.09443}, {0.43118, 0.24518, 0.17566}},
    {"wrist.L", 23, {0.43118, 0.24518, 0.17566}, {0.42912, 0.22262, 0.19686}},
    {"clavicle.R", 17, {-0.02656, 0.51914, 0.06943}, {-0.11833, 0.55224, 0.05074}},
    {"shoulder01.R", 25, {-0.11833, 0.55224, 0.05074}, {-0.16771, 0.52458, 0.01460}},
    {"upperarm01.R", 26, {-0.16771, 0.52458, 0.01460}, {-0.20594, 0.47645, 0.01245}},
    {"upperarm02.R", 27, {-0.20594, 0.47645, 0.01245}, {-0.31294, 0.34932, 0.01320}},
    {"lowerarm01.R", 28, {-0.31294, 0.34932, 0.01320}, {-0.37206, 0.29725, 0.09443}},
    {"lowerarm02.R", 29, {-0.37206, 0.29725, 0.09443}, {-0.43118, 0.24518, 0.17566}},
    {"wrist.R", 30, {-0.43118, 0.24518, 0.17566}, {-0.42912, 0.22262, 0.19686}},
    {"neck01", 17, {0.00000, 0.58903, 0.00681}, {0.00000, 0.62681, 0.02249}},
    {"neck02", 32, {0.00000, 0.62681, 0.02249}, {0.00000, 0.66203, 0.03411}},
    {"neck03", 33, {0.00000, 0.66203, 0.03411}, {0.00000, 0.69750, 0.01607}},
    {"head", 34, {0.00000, 0.69750, 0.01607}, {0.00000, 0.84044, 0.00825}},
  };
  std::vector<BlobJoint> joints;
  size_t next_active = 0;
  for (const Row& row : kRows) {
    const bool is_active = next_active < active.size() && active[next_active] == row.name;
    next_active += is_active;
    float offset[3], direction[3];
    double norm = 0;
    for (int c = 0; c < 3; ++c) norm += (row.tail[c] - row.head[c]) * (row.tail[c] - row.head[c]);
    for (int c = 0; c < 3; ++c) {
      offset[c] = static_cast<float>(row.head[c] - (row.parent >= 0 ? kRows[row.parent].head[c] : 0.0));
      direction[c] = static_cast<float>((row.tail[c] - row.head[c]) / std::sqrt(norm));
    }
    joints.push_back(make_blob_joint(row.name, row.parent, is_active, offset, direction));
  }
  if (next_active != active.size()) throw std::runtime_error("makehuman_body_joints: an active joint is not in the table (or out of order)");
  return joints;
}

BlobContents makehuman_two_bar_model(int32_t n, uint64_t seed) {
  BlobContents c = two_bar_model(n, 0.1, 1.5, seed);
  c.joints = makehuman_body_joints({"upperarm02.L", "lowerarm01.R"});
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
