#include "mocap/pose.h"

#include <cmath>

#include "mocap/blob.h"

namespace mocap {
namespace {

constexpr float kDegenerateNorm = 1e-6f;

float dot3(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

bool normalise3(float* v) {
  const float norm = std::sqrt(dot3(v, v));
  if (!std::isfinite(norm) || norm < kDegenerateNorm) return false;
  for (int i = 0; i < 3; ++i) v[i] /= norm;
  return true;
}

bool rotation_from_rot6d(const float* six, float* r_out) {
  float b1[3] = {six[0], six[1], six[2]};
  if (!normalise3(b1)) return false;
  const float a2[3] = {six[3], six[4], six[5]};
  const float proj = dot3(b1, a2);
  float b2[3] = {a2[0] - proj * b1[0], a2[1] - proj * b1[1], a2[2] - proj * b1[2]};
  if (!normalise3(b2)) return false;
  const float b3[3] = {b1[1] * b2[2] - b1[2] * b2[1], b1[2] * b2[0] - b1[0] * b2[2],
                       b1[0] * b2[1] - b1[1] * b2[0]};
  // Columns b1 b2 b3 of a row-major matrix.
  for (int row = 0; row < 3; ++row) {
    r_out[row * 3 + 0] = b1[row];
    r_out[row * 3 + 1] = b2[row];
    r_out[row * 3 + 2] = b3[row];
  }
  return true;
}

void rot6d_from_rotation(const float* r, float* six_out) {
  for (int row = 0; row < 3; ++row) {
    six_out[row] = r[row * 3 + 0];
    six_out[3 + row] = r[row * 3 + 1];
  }
}

bool orthonormalise_rot6d(float* six) {
  float r[9];
  if (!rotation_from_rot6d(six, r)) return false;
  rot6d_from_rotation(r, six);
  return true;
}

void quaternion_from_rotation(const float* r, float* q_out) {
  // Shepperd: pick the largest of 4w², 4x², 4y², 4z² to divide by, for accuracy near 180°.
  const float trace = r[0] + r[4] + r[8];
  float w, x, y, z;
  if (trace > r[0] && trace > r[4] && trace > r[8]) {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + trace, 0.0f));
    w = 0.25f * s;
    x = (r[7] - r[5]) / s;
    y = (r[2] - r[6]) / s;
    z = (r[3] - r[1]) / s;
  } else if (r[0] > r[4] && r[0] > r[8]) {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + r[0] - r[4] - r[8], 0.0f));
    w = (r[7] - r[5]) / s;
    x = 0.25f * s;
    y = (r[1] + r[3]) / s;
    z = (r[2] + r[6]) / s;
  } else if (r[4] > r[8]) {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + r[4] - r[0] - r[8], 0.0f));
    w = (r[2] - r[6]) / s;
    x = (r[1] + r[3]) / s;
    y = 0.25f * s;
    z = (r[5] + r[7]) / s;
  } else {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + r[8] - r[0] - r[4], 0.0f));
    w = (r[3] - r[1]) / s;
    x = (r[2] + r[6]) / s;
    y = (r[5] + r[7]) / s;
    z = 0.25f * s;
  }
  const float sign = w < 0 ? -1.0f : 1.0f;
  const float norm = std::sqrt(w * w + x * x + y * y + z * z);
  q_out[0] = sign * w / norm;
  q_out[1] = sign * x / norm;
  q_out[2] = sign * y / norm;
  q_out[3] = sign * z / norm;
}

void rotation_from_quaternion(const float* q, float* r_out) {
  const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const float w = q[0] / norm, x = q[1] / norm, y = q[2] / norm, z = q[3] / norm;
  r_out[0] = 1 - 2 * (y * y + z * z);
  r_out[1] = 2 * (x * y - w * z);
  r_out[2] = 2 * (x * z + w * y);
  r_out[3] = 2 * (x * y + w * z);
  r_out[4] = 1 - 2 * (x * x + z * z);
  r_out[5] = 2 * (y * z - w * x);
  r_out[6] = 2 * (x * z - w * y);
  r_out[7] = 2 * (y * z + w * x);
  r_out[8] = 1 - 2 * (x * x + y * y);
}

float geodesic_angle_rad(const float* r_a, const float* r_b) {
  // trace(R_aᵀ R_b) = Σ_ij a_ij b_ij; clamp for rounding, so acos never sees |c| > 1.
  double tr = 0;
  for (int i = 0; i < 9; ++i) tr += double(r_a[i]) * double(r_b[i]);
  const double c = std::fmax(-1.0, std::fmin(1.0, (tr - 1.0) / 2.0));
  return static_cast<float>(std::acos(c));
}

float direction_angle_rad(const float* a, const float* b) {
  // atan2(|a×b|, a·b) is accurate at small angles, where acos of a dot product is not.
  const double cx = double(a[1]) * b[2] - double(a[2]) * b[1];
  const double cy = double(a[2]) * b[0] - double(a[0]) * b[2];
  const double cz = double(a[0]) * b[1] - double(a[1]) * b[0];
  const double d = double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2];
  return static_cast<float>(std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), d));
}

bool project_pose(uint32_t pose_encoding, int32_t pose_dim, float* pose) {
  const int32_t per_joint = pose_encoding_floats_per_joint(pose_encoding);
  if (per_joint == 0 || pose_dim < per_joint || pose_dim % per_joint != 0 || pose_dim > kMaxPoseDim)
    return false;
  for (int32_t j = 0; j < pose_dim; j += per_joint) {
    const bool ok = pose_encoding == kPoseEncodingRot6d ? orthonormalise_rot6d(pose + j)
                                                        : normalise3(pose + j);
    if (!ok) return false;
  }
  return true;
}

}  // namespace mocap
