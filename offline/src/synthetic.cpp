#include "mocap/offline/synthetic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "mocap/capacity.h"
#include "mocap/sim/error.h"

namespace mocap::offline {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Uniform in [0, 1) from the portable 64-bit Mersenne twister (std distributions differ between
// standard libraries; this does not).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

void draw_tile(const std::array<double, 3>& u, double yaw_rad, uint8_t* tile) {
  constexpr int32_t S = kTileSide;
  const double right[3] = {std::cos(yaw_rad), 0.0, -std::sin(yaw_rad)};
  const double depth[3] = {std::sin(yaw_rad), 0.0, std::cos(yaw_rad)};
  const double ux = u[0] * right[0] + u[2] * right[2];
  const double uy = -u[1];  // image y points down
  const double towards = u[0] * depth[0] + u[2] * depth[2];
  const double sx = 30.0, sy = 21.0, length = 24.0;
  const double half_width = 2.6 * (1.0 + 0.18 * towards);
  const double ex = sx + length * ux, ey = sy + length * uy;
  for (int32_t r = 0; r < S; ++r)
    for (int32_t c = 0; c < S; ++c) {
      const double px = c + 0.5, py = r + 0.5;
      const double tx = (px - 25.0) / 8.0, ty = (py - 40.0) / 19.0;
      bool on = tx * tx + ty * ty <= 1.0;
      const double dx = ex - sx, dy = ey - sy;
      const double len2 = dx * dx + dy * dy;
      const double t = len2 > 0 ? std::clamp(((px - sx) * dx + (py - sy) * dy) / len2, 0.0, 1.0) : 0.0;
      const double qx = sx + t * dx - px, qy = sy + t * dy - py;
      on = on || qx * qx + qy * qy <= half_width * half_width;
      tile[r * S + c] = on ? 1 : 0;
    }
}

}  // namespace

SyntheticArmSet make_synthetic_arm_set(int32_t n, int32_t cameras, uint64_t seed) {
  if (n < 1 || cameras < 1 || cameras > kMaxCameras) throw sim::Error("make_synthetic_arm_set: bad n or cameras");
  SyntheticArmSet set;
  set.n = n;
  set.cameras = cameras;
  set.words_per_image = (cameras * kTileBits + 63) / 64;
  set.images.assign(static_cast<size_t>(n) * set.words_per_image, 0);
  set.directions.resize(static_cast<size_t>(n) * 3);
  set.poses.resize(static_cast<size_t>(n) * kSyntheticPoseDim);
  std::mt19937_64 rng(seed);
  std::vector<uint8_t> tiles(static_cast<size_t>(cameras) * kTileBits);
  for (int32_t i = 0; i < n; ++i) {
    std::array<double, 3> u{};
    do {
      const double z = 2.0 * uniform01(rng) - 1.0, phi = 2.0 * kPi * uniform01(rng);
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      u = {r * std::cos(phi), z, r * std::sin(phi)};  // u[1] is the vertical component
    } while (u[0] < -0.3 || u[1] > 0.8);               // not into the torso, not straight up
    std::copy(u.begin(), u.end(), set.directions.begin() + static_cast<ptrdiff_t>(i) * 3);
    for (int32_t c = 0; c < cameras; ++c) {
      const double yaw = cameras == 1 ? 0.0 : (-45.0 + 90.0 * c / (cameras - 1)) * kPi / 180.0;
      draw_tile(u, yaw, tiles.data() + static_cast<size_t>(c) * kTileBits);
    }
    // Layout of DESIGN §4.1: an S-row × (m·S)-column strip, row-major, LSB first.
    uint64_t* words = set.images.data() + static_cast<size_t>(i) * set.words_per_image;
    for (int32_t r = 0; r < kTileSide; ++r)
      for (int32_t c = 0; c < cameras; ++c)
        for (int32_t x = 0; x < kTileSide; ++x)
          if (tiles[static_cast<size_t>(c) * kTileBits + r * kTileSide + x]) {
            const int32_t bit = r * cameras * kTileSide + c * kTileSide + x;
            words[bit / 64] |= uint64_t{1} << (bit % 64);
          }
    // Swing rotation taking e = (0, −1, 0) to u (Rodrigues); its first two columns are the pose.
    const double e[3] = {0.0, -1.0, 0.0};
    double axis[3] = {e[1] * u[2] - e[2] * u[1], e[2] * u[0] - e[0] * u[2], e[0] * u[1] - e[1] * u[0]};
    const double s = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    const double c = e[0] * u[0] + e[1] * u[1] + e[2] * u[2];
    double rot[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    if (s > 1e-12) {
      for (double& a : axis) a /= s;
      const double k[3][3] = {{0, -axis[2], axis[1]}, {axis[2], 0, -axis[0]}, {-axis[1], axis[0], 0}};
      for (int32_t a = 0; a < 3; ++a)
        for (int32_t b = 0; b < 3; ++b) {
          double kk = 0;
          for (int32_t q = 0; q < 3; ++q) kk += k[a][q] * k[q][b];
          rot[a][b] += s * k[a][b] + (1.0 - c) * kk;
        }
    }
    double* pose = set.poses.data() + static_cast<size_t>(i) * kSyntheticPoseDim;
    for (int32_t a = 0; a < 3; ++a) {
      pose[a] = rot[a][0];
      pose[3 + a] = rot[a][1];
    }
  }
  return set;
}

void arm_direction_from_pose(const double* pose6, double* direction_out) {
  double c1[3] = {pose6[0], pose6[1], pose6[2]}, c2[3] = {pose6[3], pose6[4], pose6[5]};
  const double n1 = std::sqrt(c1[0] * c1[0] + c1[1] * c1[1] + c1[2] * c1[2]);
  for (double& v : c1) v /= n1;
  const double dot = c1[0] * c2[0] + c1[1] * c2[1] + c1[2] * c2[2];
  for (int32_t a = 0; a < 3; ++a) c2[a] -= dot * c1[a];
  const double n2 = std::sqrt(c2[0] * c2[0] + c2[1] * c2[1] + c2[2] * c2[2]);
  // R·(0, −1, 0) is minus the second column.
  for (int32_t a = 0; a < 3; ++a) direction_out[a] = -c2[a] / n2;
}

double angle_between_deg(const double* a, const double* b) {
  const double na = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  const double nb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  const double c = std::clamp((a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb), -1.0, 1.0);
  return std::acos(c) * 180.0 / kPi;
}

}  // namespace mocap::offline
