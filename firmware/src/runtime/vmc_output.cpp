#include "mocap/runtime/vmc_output.h"

#include <cmath>
#include <cstring>

namespace mocap {

const VmcBone kVmcBones[kVmcBoneCount] = {
    {"Hips", -1, {"root", nullptr, nullptr}, "spine05", 0},
    {"Spine", 0, {"spine05", "spine04", nullptr}, "spine04", 0},
    {"Chest", 1, {"spine03", nullptr, nullptr}, "spine03", 0},
    {"UpperChest", 2, {"spine02", "spine01", nullptr}, "spine02", 0},
    {"Neck", 3, {"neck01", "neck02", "neck03"}, "neck01", 0},
    {"Head", 4, {"head", nullptr, nullptr}, "head", 0},
    {"LeftShoulder", 3, {"clavicle.L", "shoulder01.L", nullptr}, "clavicle.L", +1},
    {"LeftUpperArm", 6, {"upperarm01.L", "upperarm02.L", nullptr}, "upperarm01.L", +1},
    {"LeftLowerArm", 7, {"lowerarm01.L", "lowerarm02.L", nullptr}, "lowerarm01.L", +1},
    {"LeftHand", 8, {"wrist.L", nullptr, nullptr}, "wrist.L", +1},
    {"RightShoulder", 3, {"clavicle.R", "shoulder01.R", nullptr}, "clavicle.R", -1},
    {"RightUpperArm", 10, {"upperarm01.R", "upperarm02.R", nullptr}, "upperarm01.R", -1},
    {"RightLowerArm", 11, {"lowerarm01.R", "lowerarm02.R", nullptr}, "lowerarm01.R", -1},
    {"RightHand", 12, {"wrist.R", nullptr, nullptr}, "wrist.R", -1},
    {"LeftUpperLeg", 0, {"pelvis.L", "upperleg01.L", "upperleg02.L"}, "upperleg01.L", 0},
    {"LeftLowerLeg", 14, {"lowerleg01.L", "lowerleg02.L", nullptr}, "lowerleg01.L", 0},
    {"LeftFoot", 15, {"foot.L", nullptr, nullptr}, "foot.L", 0},
    {"RightUpperLeg", 0, {"pelvis.R", "upperleg01.R", "upperleg02.R"}, "upperleg01.R", 0},
    {"RightLowerLeg", 17, {"lowerleg01.R", "lowerleg02.R", nullptr}, "lowerleg01.R", 0},
    {"RightFoot", 18, {"foot.R", nullptr, nullptr}, "foot.R", 0},
};

namespace {

// Quaternions (w, x, y, z).
void quaternion_multiply(const float* a, const float* b, float* out) {
  const float w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  const float x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  const float y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  const float z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  out[0] = w;
  out[1] = x;
  out[2] = y;
  out[3] = z;
}

void rotate(const float* q, const double* v, double* out) {
  // v' = v + 2w (u × v) + 2 u × (u × v), u = (x, y, z)
  const double w = q[0], ux = q[1], uy = q[2], uz = q[3];
  const double tx = 2 * (uy * v[2] - uz * v[1]), ty = 2 * (uz * v[0] - ux * v[2]), tz = 2 * (ux * v[1] - uy * v[0]);
  out[0] = v[0] + w * tx + (uy * tz - uz * ty);
  out[1] = v[1] + w * ty + (uz * tx - ux * tz);
  out[2] = v[2] + w * tz + (ux * ty - uy * tx);
}

// The least rotation taking unit `from` onto `to` (not opposite; an arm never rests pointing in).
void least_rotation(const double* from, const double* to, float* q) {
  const double w = 1 + from[0] * to[0] + from[1] * to[1] + from[2] * to[2];
  const double x = from[1] * to[2] - from[2] * to[1];
  const double y = from[2] * to[0] - from[0] * to[2];
  const double z = from[0] * to[1] - from[1] * to[0];
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  q[0] = static_cast<float>(w / n);
  q[1] = static_cast<float>(x / n);
  q[2] = static_cast<float>(y / n);
  q[3] = static_cast<float>(z / n);
}

void put_float(uint8_t* at, float v) {
  uint32_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  at[0] = static_cast<uint8_t>(bits >> 24);
  at[1] = static_cast<uint8_t>(bits >> 16);
  at[2] = static_cast<uint8_t>(bits >> 8);
  at[3] = static_cast<uint8_t>(bits);
}

// Appends OSC 1.0 data to a buffer, tracking overflow once; strings are NUL-terminated and
// padded with NULs to a multiple of 4 bytes, numbers big-endian.
class OscWriter {
 public:
  OscWriter(uint8_t* buf, size_t capacity) : buf_(buf), capacity_(capacity) {}
  void string(const char* s) {
    const size_t n = std::strlen(s) + 1;
    const size_t padded = (n + 3) & ~size_t{3};
    if (!room(padded)) return;
    std::memcpy(buf_ + length_, s, n);
    std::memset(buf_ + length_ + n, 0, padded - n);
    length_ += padded;
  }
  void int32(uint32_t v) {
    if (!room(4)) return;
    for (int i = 0; i < 4; ++i) buf_[length_ + i] = static_cast<uint8_t>(v >> (24 - 8 * i));
    length_ += 4;
  }
  /// A float; returns its offset.
  size_t float32(float v) {
    if (!room(4)) return 0;
    put_float(buf_ + length_, v);
    length_ += 4;
    return length_ - 4;
  }
  /// Starts a bundle element: a size field patched by end_element().
  void begin_element() {
    element_at_ = length_;
    int32(0);
  }
  void end_element() {
    if (overflow_) return;
    const uint32_t size = static_cast<uint32_t>(length_ - element_at_ - 4);
    for (int i = 0; i < 4; ++i) buf_[element_at_ + i] = static_cast<uint8_t>(size >> (24 - 8 * i));
  }
  [[nodiscard]] size_t length() const { return length_; }
  [[nodiscard]] bool overflow() const { return overflow_; }

 private:
  bool room(size_t n) {
    if (!overflow_ && n > capacity_ - length_) overflow_ = true;
    return !overflow_;
  }
  uint8_t* buf_;
  size_t capacity_;
  size_t length_ = 0;
  size_t element_at_ = 0;
  bool overflow_ = false;
};

int32_t find_joint(const BlobView& blob, const char* name) {
  for (int32_t j = 0; j < blob.joint_count; ++j)
    if (std::strncmp(blob.joints[j].name, name, sizeof blob.joints[j].name) == 0) return j;
  return -1;
}

// A rest position in Unity's frame, local to a bone turned by `turn`: C⁻¹·v, then x mirrored.
void unity_local_position(const float* turn, const double* v, float* out) {
  const float inverse[4] = {turn[0], -turn[1], -turn[2], -turn[3]};
  double local[3];
  rotate(inverse, v, local);
  out[0] = static_cast<float>(-local[0]);
  out[1] = static_cast<float>(local[1]);
  out[2] = static_cast<float>(local[2]);
}

}  // namespace

bool VmcBundle::layout(const BlobView& blob) {
  error_.clear();
  size_ = 0;
  if (blob.header->pose_encoding != kPoseEncodingRot6d) {
    error_.set("the blob's poses are bone directions, not joint rotations");
    return false;
  }
  // The rest head of every joint (frames at rest are the world's: DESIGN §3, as in the BVH) and
  // the lowest one, which stands for the soles.
  constexpr int32_t kMaxJoints = 256;
  if (blob.joint_count > kMaxJoints) {
    error_.set("the blob has %d joints (at most %d)", blob.joint_count, kMaxJoints);
    return false;
  }
  double head[kMaxJoints][3];
  int32_t active_of[kMaxJoints];
  int32_t active = 0;
  double lowest_m = 0;
  for (int32_t j = 0; j < blob.joint_count; ++j) {
    const BlobJoint& joint = blob.joints[j];
    for (int c = 0; c < 3; ++c)
      head[j][c] = (joint.parent >= 0 ? head[joint.parent][c] : 0.0) + joint.offset_from_parent_m[c];
    active_of[j] = joint.active != 0 ? active++ : -1;
    if (j == 0 || head[j][1] < lowest_m) lowest_m = head[j][1];
  }
  int32_t head_of[kVmcBoneCount] = {}, last[kVmcBoneCount] = {};
  for (int32_t b = 0; b < kVmcBoneCount; ++b) {
    const VmcBone& row = kVmcBones[b];
    Bone& bone = bones_[b];
    bone = Bone{};
    int32_t previous = row.parent >= 0 ? last[row.parent] : -1;
    for (int32_t i = 0; i < 3 && row.joints[i] != nullptr; ++i) {
      const int32_t j = find_joint(blob, row.joints[i]);
      if (j < 0) {
        error_.set("the blob's skeleton has no joint %s (bone %s; VMC maps the MakeHuman default rig)",
                   row.joints[i], row.name);
        return false;
      }
      if (blob.joints[j].parent != previous) {
        error_.set("joint %s (bone %s) does not hang off %s", row.joints[i], row.name,
                   previous >= 0 ? blob.joints[previous].name : "nothing (a root)");
        return false;
      }
      bone.joints[bone.joint_count++] = active_of[j];
      last[b] = j;
      previous = j;
    }
    head_of[b] = find_joint(blob, row.head);
    if (head_of[b] < 0) {
      error_.set("the blob's skeleton has no joint %s (bone %s; VMC maps the MakeHuman default rig)", row.head,
                 row.name);
      return false;
    }
  }
  // An arm bone's rest direction: from its head to its child bone's head (the hand, without one:
  // its joint's own bone).
  for (int32_t b = 0; b < kVmcBoneCount; ++b) {
    const VmcBone& row = kVmcBones[b];
    if (row.t_pose_side == 0) continue;
    double rest[3];
    const float* d = blob.joints[last[b]].rest_bone_direction;
    for (int c = 0; c < 3; ++c) rest[c] = d[c];
    for (int32_t child = b + 1; child < kVmcBoneCount; ++child)
      if (kVmcBones[child].parent == b)
        for (int c = 0; c < 3; ++c) rest[c] = head[head_of[child]][c] - head[head_of[b]][c];
    const double n = std::sqrt(rest[0] * rest[0] + rest[1] * rest[1] + rest[2] * rest[2]);
    if (!(n > 0)) {
      error_.set("bone %s has no rest direction in the blob's skeleton", row.name);
      return false;
    }
    for (double& v : rest) v /= n;
    const double side[3] = {static_cast<double>(row.t_pose_side), 0, 0};
    least_rotation(side, rest, bones_[b].turn);
  }
  for (int c = 0; c < 3; ++c) root_rest_m_[c] = head[find_joint(blob, kVmcBones[0].joints[0])][c];

  OscWriter w(buffer_, sizeof buffer_);
  w.string("#bundle");
  w.int32(0);
  w.int32(1);  // time tag 1: immediately
  w.begin_element();
  w.string("/VMC/Ext/OK");
  w.string(",iii");
  w.int32(1);  // loaded
  w.int32(3);  // calibrated
  w.int32(0);  // normal mode
  w.end_element();
  w.begin_element();
  w.string("/VMC/Ext/T");
  w.string(",f");
  time_at_ = w.float32(0.0f);
  w.end_element();
  w.begin_element();
  w.string("/VMC/Ext/Root/Pos");
  w.string(",sfffffff");
  w.string("root");
  root_at_ = w.float32(0.0f);
  for (int i = 1; i < 7; ++i) w.float32(i == 6 ? 1.0f : 0.0f);
  w.end_element();
  for (int32_t b = 0; b < kVmcBoneCount; ++b) {
    const VmcBone& row = kVmcBones[b];
    // The offset from the parent bone's head at rest (Hips: above the soles).
    double offset[3];
    const float identity[4] = {1, 0, 0, 0};
    const float* parent_turn = identity;
    if (row.parent >= 0) {
      for (int c = 0; c < 3; ++c) offset[c] = head[head_of[b]][c] - head[head_of[row.parent]][c];
      parent_turn = bones_[row.parent].turn;
    } else {
      offset[0] = 0;
      offset[1] = head[head_of[b]][1] - lowest_m;
      offset[2] = 0;
    }
    float p[3];
    unity_local_position(parent_turn, offset, p);
    w.begin_element();
    w.string("/VMC/Ext/Bone/Pos");
    w.string(",sfffffff");
    w.string(row.name);
    for (int c = 0; c < 3; ++c) w.float32(p[c]);
    bones_[b].rotation_at = w.float32(0.0f);
    for (int i = 1; i < 4; ++i) w.float32(i == 3 ? 1.0f : 0.0f);
    w.end_element();
  }
  if (w.overflow() || w.length() > kUdpPayloadLimit) {
    error_.set("the bundle of %d bones needs more than the %zu bytes of one datagram", kVmcBoneCount,
               sizeof buffer_ < kUdpPayloadLimit ? sizeof buffer_ : kUdpPayloadLimit);
    return false;
  }
  size_ = w.length();
  return true;
}

void VmcBundle::encode(const Estimate& estimate, float time_s) {
  put_float(buffer_ + time_at_, time_s);
  // The root: displaced from its rest place and turned by the yaw about +Y; at rest without one.
  float p[3] = {0, 0, 0};
  float yaw[4] = {1, 0, 0, 0};
  if (estimate.root_valid) {
    for (int c = 0; c < 3; ++c) p[c] = estimate.root_position_m[c] - static_cast<float>(root_rest_m_[c]);
    yaw[0] = std::cos(0.5f * estimate.root_yaw_rad);
    yaw[2] = std::sin(0.5f * estimate.root_yaw_rad);
  }
  const float root[7] = {-p[0], p[1], p[2], yaw[1], -yaw[2], -yaw[3], yaw[0]};
  for (int i = 0; i < 7; ++i) put_float(buffer_ + root_at_ + 4 * i, root[i]);
  for (int32_t b = 0; b < kVmcBoneCount; ++b) {
    const Bone& bone = bones_[b];
    const int32_t parent = kVmcBones[b].parent;
    // local = C_parent⁻¹ · q_first ⋯ q_last · C_b
    float q[4] = {1, 0, 0, 0};
    if (parent >= 0) {
      const float* c = bones_[parent].turn;
      q[0] = c[0];
      q[1] = -c[1];
      q[2] = -c[2];
      q[3] = -c[3];
    }
    for (int32_t i = 0; i < bone.joint_count; ++i) {
      const int32_t a = bone.joints[i];
      if (a >= 0 && a < estimate.joint_count) quaternion_multiply(q, estimate.joint_rotations[a], q);
    }
    quaternion_multiply(q, bone.turn, q);
    const float unity[4] = {q[1], -q[2], -q[3], q[0]};
    for (int i = 0; i < 4; ++i) put_float(buffer_ + bone.rotation_at + 4 * i, unity[i]);
  }
}

bool VmcOutput::open(const BlobView& blob, const std::string& host, uint16_t port) {
  if (!bundle_.layout(blob)) {
    error_.set("output vmc:%s:%u: %s", host.c_str(), unsigned{port}, bundle_.error());
    return false;
  }
  if (!socket_.open(host, port, "vmc")) {
    error_.set("%s", socket_.error());
    return false;
  }
  return true;
}

bool VmcOutput::record(const Estimate& estimate) {
  if (!has_first_) {
    has_first_ = true;
    first_ns_ = estimate.timestamp_ns;
  }
  const uint64_t since_ns = estimate.timestamp_ns > first_ns_ ? estimate.timestamp_ns - first_ns_ : 0;
  bundle_.encode(estimate, static_cast<float>(static_cast<double>(since_ns) * 1e-9));
  if (!socket_.write_line(reinterpret_cast<const char*>(bundle_.data()), bundle_.size())) {
    error_.set("%s", socket_.error());
    return false;
  }
  return true;
}

}  // namespace mocap
