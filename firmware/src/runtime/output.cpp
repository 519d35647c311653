#include "mocap/runtime/output.h"

#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "mocap/pose.h"

namespace mocap {

bool pose_layout_from_blob(const BlobView& blob, PoseLayout& out) {
  PoseLayout layout;
  layout.pose_encoding = blob.model.pose_encoding;
  for (int32_t j = 0; j < blob.joint_count; ++j) {
    if (blob.joints[j].active == 0) continue;
    if (layout.joint_count >= kMaxActiveJoints) return false;
    layout.joint_names[layout.joint_count++] = blob.joints[j].name;
  }
  out = layout;
  return true;
}

namespace {

// Appends with snprintf, tracking overflow once so callers can chain without checks.
class LineBuilder {
 public:
  LineBuilder(char* buf, size_t capacity) : buf_(buf), capacity_(capacity) {
    if (capacity_ > 0) buf_[0] = '\0';
  }
  __attribute__((format(printf, 2, 3))) void add(const char* format, ...) {
    if (overflow_) return;
    va_list args;
    va_start(args, format);
    const int n = std::vsnprintf(buf_ + length_, capacity_ - length_, format, args);
    va_end(args);
    if (n < 0 || static_cast<size_t>(n) >= capacity_ - length_) {
      overflow_ = true;
      return;
    }
    length_ += static_cast<size_t>(n);
  }
  void add_float(float v) {
    // JSON has no NaN/Inf; the estimator never reports them with an ok status, but be safe.
    if (std::isfinite(v)) {
      add("%.6g", static_cast<double>(v));
    } else {
      add("null");
    }
  }
  // A JSON string body: quotes, backslashes and control characters escaped.
  void add_escaped(const char* s) {
    for (; *s != '\0' && !overflow_; ++s) {
      const unsigned char ch = static_cast<unsigned char>(*s);
      if (ch == '"' || ch == '\\') {
        add("\\%c", ch);
      } else if (ch < 0x20) {
        add("\\u%04x", ch);
      } else {
        add("%c", ch);
      }
    }
  }
  size_t finish() {
    add("\n");
    if (overflow_) {
      if (capacity_ > 0) buf_[0] = '\0';
      return 0;
    }
    return length_;
  }

 private:
  char* buf_;
  size_t capacity_;
  size_t length_ = 0;
  bool overflow_ = capacity_ == 0;
};

// `"joints":[{"name":…,"q"|"dir":[…]},…],"pose":[…]` of one pose.
void add_joints_and_pose(LineBuilder& line, const PoseLayout& layout, int32_t joint_count,
                         const float (*rotations)[4], const float (*directions)[3], const float* pose,
                         int32_t pose_dim) {
  const bool rot6d = layout.pose_encoding == kPoseEncodingRot6d;
  const int32_t joints = joint_count < layout.joint_count ? joint_count : layout.joint_count;
  line.add("\"joints\":[");
  for (int32_t j = 0; j < joints; ++j) {
    line.add("%s{\"name\":\"", j == 0 ? "" : ",");
    line.add_escaped(layout.joint_names[j]);
    const float* v = rot6d ? rotations[j] : directions[j];
    const int32_t count = rot6d ? 4 : 3;
    line.add("\",\"%s\":[", rot6d ? "q" : "dir");
    for (int32_t i = 0; i < count; ++i) {
      if (i > 0) line.add(",");
      line.add_float(v[i]);
    }
    line.add("]}");
  }
  line.add("],\"pose\":[");
  for (int32_t i = 0; i < pose_dim; ++i) {
    if (i > 0) line.add(",");
    line.add_float(pose[i]);
  }
  line.add("]");
}

// `"root":{"position_m":[x,y,z],"yaw_deg":Y},` of one pose (Estimate::root_valid).
void add_root(LineBuilder& line, const float* position_m, float yaw_rad) {
  line.add("\"root\":{\"position_m\":[");
  for (int32_t i = 0; i < 3; ++i) {
    if (i > 0) line.add(",");
    line.add_float(position_m[i]);
  }
  line.add("],\"yaw_deg\":");
  line.add_float(yaw_rad * static_cast<float>(kDegreesPerRadian));
  line.add("},");
}

// `"camera_residual":[…],` of one pose, one value per camera (Estimate::camera_residual).
void add_camera_residual(LineBuilder& line, const Estimate& estimate) {
  line.add("\"camera_residual\":[");
  const int32_t cameras = estimate.camera_count < kMaxCameras ? estimate.camera_count : kMaxCameras;
  for (int32_t c = 0; c < cameras; ++c) {
    if (c > 0) line.add(",");
    line.add_float(estimate.camera_residual[c]);
  }
  line.add("],");
}

}  // namespace

size_t format_pose_line(const TriggerEvent& trigger, uint64_t frame_sequence,
                        const Estimate& estimate, const PoseLayout& layout, uint64_t latency_us,
                        char* buf, size_t capacity) {
  LineBuilder line(buf, capacity);
  line.add("{\"sequence\":%" PRIu64 ",\"trigger_ns\":%" PRIu64 ",\"frame_sequence\":%" PRIu64
           ",\"status\":\"ok\",\"latency_us\":%" PRIu64 ",\"confidence\":",
           trigger.sequence, trigger.timestamp_ns, frame_sequence, latency_us);
  line.add_float(estimate.confidence);
  line.add(",\"filter_reset\":%s,", estimate.filter_reset ? "true" : "false");
  add_camera_residual(line, estimate);
  if (estimate.root_valid) add_root(line, estimate.root_position_m, estimate.root_yaw_rad);
  add_joints_and_pose(line, layout, estimate.joint_count, estimate.joint_rotations, estimate.joint_directions,
                      estimate.pose, estimate.pose_dim);
  if (estimate.smoothed_valid) {
    // The earlier trigger's pose, smoothed with this frame (KalmanConfig::smoothing_lag).
    line.add(",\"smoothed\":{\"sequence\":%" PRIu64 ",\"trigger_ns\":%" PRIu64 ",", estimate.smoothed_sequence,
             estimate.smoothed_timestamp_ns);
    if (estimate.root_valid) add_root(line, estimate.smoothed_root_position_m, estimate.smoothed_root_yaw_rad);
    add_joints_and_pose(line, layout, estimate.joint_count, estimate.smoothed_joint_rotations,
                        estimate.smoothed_joint_directions, estimate.smoothed_pose, estimate.pose_dim);
    line.add("}");
  }
  line.add("}");
  return line.finish();
}

size_t format_drop_line(const TriggerEvent& trigger, const char* status, const char* reason,
                        uint64_t latency_us, char* buf, size_t capacity) {
  LineBuilder line(buf, capacity);
  line.add("{\"sequence\":%" PRIu64 ",\"trigger_ns\":%" PRIu64 ",\"status\":\"", trigger.sequence,
           trigger.timestamp_ns);
  line.add_escaped(status);
  line.add("\",\"latency_us\":%" PRIu64, latency_us);
  if (reason != nullptr && reason[0] != '\0') {
    line.add(",\"reason\":\"");
    line.add_escaped(reason);
    line.add("\"");
  }
  line.add("}");
  return line.finish();
}

const char* estimate_status_name(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kEmptySilhouette: return "empty_silhouette";
    case StatusCode::kFullSilhouette: return "full_silhouette";
    case StatusCode::kFrameTooLarge: return "frame_too_large";
    case StatusCode::kNumericalFailure: return "numerical_failure";
    case StatusCode::kNotFinite: return "not_finite";
    case StatusCode::kNotInitialised: return "not_initialised";
    case StatusCode::kOutsideTrainedArea: return "outside_trained_area";
    default: return "estimate_failed";
  }
}

bool FdPoseOutput::write_line(const char* line, size_t length) {
  size_t done = 0;
  while (done < length) {
    const ssize_t r = ::write(fd_, line + done, length - done);
    if (r > 0) {
      done += static_cast<size_t>(r);
    } else if (r < 0 && errno == EINTR) {
      continue;
    } else {
      error_.set("output: write failed: %s", r < 0 ? std::strerror(errno) : "wrote 0 bytes");
      return false;
    }
  }
  return true;
}

}  // namespace mocap
