// Pose output (DESIGN §7): one JSON line per trigger, formatted with snprintf into a fixed buffer.
// PoseOutput is the sink interface: stdout (a file descriptor) or a UDP socket (udp_output.h).
//
// A line for a pose:
//   {"sequence":12,"trigger_ns":…,"frame_sequence":12,"status":"ok","latency_us":310,
//    "confidence":0.97,"filter_reset":false,"camera_residual":[1.1,0.9],
//    "root":{"position_m":[x,y,z],"yaw_deg":Y},
//    "joints":[{"name":"upperarm01.L","q":[w,x,y,z]},…],"pose":[…]}
// ("dir":[x,y,z] instead of "q" for the unit-direction encoding). "camera_residual" has one value
// per camera (Estimate::camera_residual); "root" is there only when the estimate has a root
// (Estimate::root_valid), and then also inside "smoothed", from the smoothed root. A line for a dropped trigger
// carries no pose at all, so nothing stale can be mistaken for fresh:
//   {"sequence":13,"trigger_ns":…,"status":"missing_frame","latency_us":40}
//   {"sequence":14,"trigger_ns":…,"status":"empty_silhouette","latency_us":95,
//    "reason":"camera 1: …"}
#pragma once
#include <cstddef>
#include <cstdint>

#include "mocap/blob.h"
#include "mocap/estimator.h"
#include "mocap/runtime/trigger.h"

namespace mocap {

/// What the JSON line needs from the model: joint names and the pose encoding, pointing into the
/// blob (which must outlive it). Built once at start-up.
struct PoseLayout {
  uint32_t pose_encoding = kPoseEncodingRot6d;
  int32_t joint_count = 0;
  const char* joint_names[kMaxActiveJoints] = {};
};

/// The active joints of `blob`, in pose-vector order. False if there are more than fit (open_blob
/// already guarantees they match pose_dim, so this does not happen for a valid blob).
[[nodiscard]] bool pose_layout_from_blob(const BlobView& blob, PoseLayout& out);

/// Longest line the formatters write, including '\n'.
inline constexpr size_t kPoseLineCapacity = 16384;

/// The line for a pose (`estimate.status.ok()`). Returns the length (with '\n'), 0 if it did not
/// fit `capacity` (cannot happen with kPoseLineCapacity for the compiled capacities).
size_t format_pose_line(const TriggerEvent& trigger, uint64_t frame_sequence,
                        const Estimate& estimate, const PoseLayout& layout, uint64_t latency_us,
                        char* buf, size_t capacity);

/// The line for a trigger without a pose: `status` is a short name ("missing_frame",
/// "empty_silhouette"); `reason` (may be null) is one line of detail, JSON-escaped here.
size_t format_drop_line(const TriggerEvent& trigger, const char* status, const char* reason,
                        uint64_t latency_us, char* buf, size_t capacity);

/// "ok", "empty_silhouette", "full_silhouette", "numerical_failure", … for an estimator status.
const char* estimate_status_name(StatusCode code);

class PoseOutput {
 public:
  virtual ~PoseOutput() = default;
  /// Writes one complete line. False (with a reason in error()) when the sink failed, e.g. a
  /// closed pipe; the daemon counts it and stops. Never allocates.
  [[nodiscard]] virtual bool write_line(const char* line, size_t length) = 0;
  [[nodiscard]] virtual const char* error() const = 0;
};

/// A file descriptor sink (stdout). Not owned. Retries short writes and EINTR so that a line is
/// never split; SIGPIPE must be ignored by the caller for a closed pipe to show as an error.
class FdPoseOutput final : public PoseOutput {
 public:
  explicit FdPoseOutput(int fd) : fd_(fd) {}
  [[nodiscard]] bool write_line(const char* line, size_t length) override;
  [[nodiscard]] const char* error() const override { return error_.text; }

 private:
  int fd_;
  ErrorLine error_;
};

}  // namespace mocap
