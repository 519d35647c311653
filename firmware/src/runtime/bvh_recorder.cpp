#include "mocap/runtime/bvh_recorder.h"

#include <cerrno>
#include <cmath>
#include <cstring>

#include "mocap/pose.h"

namespace mocap {

namespace {

constexpr double kCmPerM = 100.0;
constexpr double kEndSiteCm = 10.0;
/// The frame count placeholder: wide enough for any uint64_t, trailing blanks are whitespace.
constexpr int kFramesFieldWidth = 20;

void indent(std::FILE* f, int depth) {
  for (int i = 0; i < depth; ++i) std::fputc('\t', f);
}

// Writes joint j and its subtree (children are the later joints whose parent is j), appending
// the joints in file order — the order of the MOTION channels — to `order`.
void write_joint(std::FILE* f, const BlobView& blob, int32_t j, int depth, int32_t* order,
                 int32_t& ordered) {
  order[ordered++] = j;
  const BlobJoint& joint = blob.joints[j];
  indent(f, depth);
  std::fprintf(f, "%s %s\n", joint.parent < 0 ? "ROOT" : "JOINT", joint.name);
  indent(f, depth);
  std::fputs("{\n", f);
  indent(f, depth + 1);
  std::fprintf(f, "OFFSET %.6f %.6f %.6f\n", joint.offset_from_parent_m[0] * kCmPerM,
               joint.offset_from_parent_m[1] * kCmPerM, joint.offset_from_parent_m[2] * kCmPerM);
  indent(f, depth + 1);
  std::fputs(joint.parent < 0 ? "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                              : "CHANNELS 3 Zrotation Xrotation Yrotation\n",
             f);
  bool leaf = true;
  for (int32_t c = j + 1; c < blob.joint_count; ++c) {
    if (blob.joints[c].parent != j) continue;
    leaf = false;
    write_joint(f, blob, c, depth + 1, order, ordered);
  }
  if (leaf) {
    const float* d = joint.rest_bone_direction;
    const double norm = std::sqrt(double{d[0]} * d[0] + double{d[1]} * d[1] + double{d[2]} * d[2]);
    const double s = norm > 0 ? kEndSiteCm / norm : 0.0;
    indent(f, depth + 1);
    std::fputs("End Site\n", f);
    indent(f, depth + 1);
    std::fputs("{\n", f);
    indent(f, depth + 2);
    // A zero rest direction (unknown) still needs a visible bone: along +y.
    if (norm > 0)
      std::fprintf(f, "OFFSET %.6f %.6f %.6f\n", d[0] * s, d[1] * s, d[2] * s);
    else
      std::fprintf(f, "OFFSET 0 %.6f 0\n", kEndSiteCm);
    indent(f, depth + 1);
    std::fputs("}\n", f);
  }
  indent(f, depth);
  std::fputs("}\n", f);
}

}  // namespace

void zxy_degrees_from_quaternion(const float* q, double& z_deg, double& x_deg, double& y_deg) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (n > 0) {
    w /= n;
    x /= n;
    y /= n;
    z /= n;
  } else {
    w = 1;
  }
  // The rotation matrix entries needed for R = Rz·Rx·Ry:
  //   R21 = sin x, R20 = −cos x sin y, R22 = cos x cos y, R01 = −sin z cos x, R11 = cos z cos x.
  const double r01 = 2 * (x * y - w * z);
  const double r11 = 1 - 2 * (x * x + z * z);
  const double r20 = 2 * (x * z - w * y);
  const double r21 = 2 * (y * z + w * x);
  const double r22 = 1 - 2 * (x * x + y * y);
  x_deg = std::asin(std::fmax(-1.0, std::fmin(1.0, r21))) * kDegreesPerRadian;
  y_deg = std::atan2(-r20, r22) * kDegreesPerRadian;
  z_deg = std::atan2(-r01, r11) * kDegreesPerRadian;
}

BvhRecorder::~BvhRecorder() {
  if (file_ != nullptr) (void)close();
}

bool BvhRecorder::open(const char* path, const BlobView& blob, double frame_time_s, int32_t smoothing_lag) {
  std::snprintf(path_, sizeof path_, "%s", path);
  error_.clear();  // a refused open before this one says nothing about this one
  if (smoothing_lag < 0 || smoothing_lag > kMaxSmoothingLag) {
    error_.set("--bvh %s: smoothing lag %d is outside 0..%d", path_, smoothing_lag, kMaxSmoothingLag);
    return false;
  }
  smoothing_lag_ = smoothing_lag;
  pending_first_ = pending_count_ = 0;
  if (blob.header->pose_encoding != kPoseEncodingRot6d) {
    error_.set("--bvh %s: the blob's poses are bone directions, not joint rotations", path_);
    return false;
  }
  if (blob.joint_count < 1 || blob.joint_count > kMaxBvhJoints) {
    error_.set("--bvh %s: the blob has %d joints (1..%d supported)", path_, blob.joint_count, kMaxBvhJoints);
    return false;
  }
  if (!(frame_time_s > 0)) {
    error_.set("--bvh %s: frame time %g s must be positive", path_, frame_time_s);
    return false;
  }
  joint_count_ = blob.joint_count;
  // The pose's joints are the active ones in blob order.
  int32_t active = 0;
  int32_t active_of_blob_joint[kMaxBvhJoints];
  for (int32_t j = 0; j < joint_count_; ++j) active_of_blob_joint[j] = blob.joints[j].active != 0 ? active++ : -1;
  file_ = std::fopen(path, "w");
  if (file_ == nullptr) {
    error_.set("--bvh %s: cannot create: %s", path_, std::strerror(errno));
    return false;
  }
  std::fputs("HIERARCHY\n", file_);
  int32_t ordered = 0;
  for (int32_t j = 0; j < joint_count_; ++j)
    if (blob.joints[j].parent < 0) write_joint(file_, blob, j, 0, order_, ordered);
  joint_count_ = ordered;  // open_blob guarantees parents first, so every joint is reached
  for (int32_t i = 0; i < ordered; ++i) {
    is_root_[i] = blob.joints[order_[i]].parent < 0;
    active_index_[i] = active_of_blob_joint[order_[i]];
  }
  for (int c = 0; c < 3; ++c) root_offset_m_[c] = blob.joints[order_[0]].offset_from_parent_m[c];
  std::fputs("MOTION\nFrames: ", file_);
  frames_field_offset_ = std::ftell(file_);
  std::fprintf(file_, "%-*d\nFrame Time: %.9f\n", kFramesFieldWidth, 0, frame_time_s);
  if (std::fflush(file_) != 0 || std::ferror(file_) || frames_field_offset_ < 0) {
    error_.set("--bvh %s: write failed: %s", path_, std::strerror(errno));
    std::fclose(file_);
    file_ = nullptr;
    return false;
  }
  return true;
}

bool BvhRecorder::record(const Estimate& estimate) {
  if (file_ == nullptr) {
    error_.set("--bvh %s: not open", path_);
    return false;
  }
  if (smoothing_lag_ == 0)
    return write_frame(estimate.joint_rotations, estimate.joint_count,
                       root_of(estimate.root_valid, estimate.root_position_m, estimate.root_yaw_rad));
  constexpr int32_t kSlots = kMaxSmoothingLag + 1;
  // A new track: its predecessor's last frames will never be smoothed.
  if (estimate.filter_reset && !flush_pending()) return false;
  if (estimate.smoothed_valid && pending_count_ > 0) {
    // The oldest pending frame is the one smoothed now; anything older (it cannot be, within a
    // track) goes out as it was, so that the file keeps one frame per pose, in order.
    while (pending_count_ > 0 && pending_[pending_first_].sequence < estimate.smoothed_sequence)
      if (!write_oldest_pending(nullptr)) return false;
    if (pending_count_ > 0 && pending_[pending_first_].sequence == estimate.smoothed_sequence &&
        !write_oldest_pending(&estimate))
      return false;
  }
  // More frames than the lag without a smoothed one (the filter is not smoothing): as they are.
  if (pending_count_ == kSlots && !write_oldest_pending(nullptr)) return false;
  Pending& p = pending_[(pending_first_ + pending_count_) % kSlots];
  p.sequence = estimate.sequence;
  pose_joints_ = estimate.joint_count < kMaxActiveJoints ? estimate.joint_count : kMaxActiveJoints;
  for (int32_t j = 0; j < pose_joints_; ++j)
    for (int32_t c = 0; c < 4; ++c) p.rotations[j][c] = estimate.joint_rotations[j][c];
  p.root = root_of(estimate.root_valid, estimate.root_position_m, estimate.root_yaw_rad);
  ++pending_count_;
  return true;
}

bool BvhRecorder::flush_pending() {
  while (pending_count_ > 0)
    if (!write_oldest_pending(nullptr)) return false;
  return true;
}

bool BvhRecorder::write_oldest_pending(const Estimate* smoothed) {
  const bool ok = smoothed != nullptr
                      ? write_frame(smoothed->smoothed_joint_rotations, smoothed->joint_count,
                                    root_of(smoothed->root_valid, smoothed->smoothed_root_position_m,
                                            smoothed->smoothed_root_yaw_rad))
                      : write_frame(pending_[pending_first_].rotations, pose_joints_, pending_[pending_first_].root);
  pending_first_ = (pending_first_ + 1) % (kMaxSmoothingLag + 1);
  --pending_count_;
  return ok;
}

BvhRecorder::Root BvhRecorder::root_of(bool valid, const float* position_m, float yaw_rad) {
  Root root;
  root.valid = valid;
  if (!valid) return root;
  for (int c = 0; c < 3; ++c) root.position_m[c] = position_m[c];
  root.yaw_rad = yaw_rad;
  return root;
}

bool BvhRecorder::write_frame(const float (*rotations)[4], int32_t joint_count, const Root& root) {
  size_t used = 0;
  const size_t capacity = sizeof line_;
  auto add = [&](double v, const char* sep) {
    const int n = std::snprintf(line_ + used, capacity - used, "%.4f%s", v, sep);
    if (n > 0 && static_cast<size_t>(n) < capacity - used) used += static_cast<size_t>(n);
  };
  for (int32_t j = 0; j < joint_count_; ++j) {  // file order
    const bool last = j + 1 == joint_count_;
    // The estimated root moves and turns the skeleton's first root; a pinned root stays at its OFFSET.
    const bool moved = j == 0 && root.valid;
    if (is_root_[j])
      for (int c = 0; c < 3; ++c) add(moved ? (double{root.position_m[c]} - root_offset_m_[c]) * kCmPerM : 0.0, " ");
    const int32_t a = active_index_[j];
    const float identity[4] = {1.0f, 0.0f, 0.0f, 0.0f};
    const float* q = a >= 0 && a < joint_count ? rotations[a] : identity;
    float turned[4];
    if (moved) {  // Ry(yaw)·R: the yaw about +Y before the joint's own rotation
      const float cy = std::cos(0.5f * root.yaw_rad), sy = std::sin(0.5f * root.yaw_rad);
      turned[0] = cy * q[0] - sy * q[2];
      turned[1] = cy * q[1] + sy * q[3];
      turned[2] = cy * q[2] + sy * q[0];
      turned[3] = cy * q[3] - sy * q[1];
      q = turned;
    }
    double z = 0, x = 0, y = 0;
    zxy_degrees_from_quaternion(q, z, x, y);
    add(z, " ");
    add(x, " ");
    add(y, last ? "\n" : " ");
  }
  if (std::fwrite(line_, 1, used, file_) != used) {
    error_.set("--bvh %s: write failed: %s", path_, std::strerror(errno));
    return false;
  }
  ++frames_;
  return true;
}

bool BvhRecorder::close() {
  if (file_ == nullptr) return error_.empty();
  // The frames still waiting for a smoothed pose go out as they are (after a failed write there
  // is no point); the frame count is patched either way, so it matches the frames written.
  const bool flushed = !error_.empty() || flush_pending();
  pending_count_ = 0;
  bool ok = std::fflush(file_) == 0 && std::fseek(file_, frames_field_offset_, SEEK_SET) == 0 &&
            std::fprintf(file_, "%-*llu", kFramesFieldWidth, static_cast<unsigned long long>(frames_)) ==
                kFramesFieldWidth;
  if (std::fclose(file_) != 0) ok = false;
  file_ = nullptr;
  if (!ok) error_.set("--bvh %s: finishing the file failed: %s", path_, std::strerror(errno));
  return ok && flushed;
}

}  // namespace mocap
