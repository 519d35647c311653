// Frame ↔ trigger matching (DESIGN §7): the m frames of one trigger are found by sequence number
// and checked against a time window; a trigger whose frames cannot all be matched is dropped with
// a counted cause, and a frame is used for one trigger at most, so a stale pose is never emitted.
//
// Sequence rule: the frame sequence of trigger t is t + offset, one offset for all cameras, fixed
// at the first trigger (the smallest camera sequence minus the trigger's). A camera whose current
// frame is older than that is advanced (the old frame is counted stale and discarded); one whose
// current frame is newer has lost the frame of this trigger, and keeps the newer frame for the
// trigger it belongs to.
#pragma once
#include <cstdint>

#include "mocap/capacity.h"
#include "mocap/runtime/camera.h"
#include "mocap/runtime/counters.h"
#include "mocap/runtime/trigger.h"

namespace mocap {

enum class SyncVerdict : uint8_t {
  kMatched,     ///< every camera has the frame of this trigger, in time
  kMissing,     ///< a camera's frame for this trigger never came (its next frame is newer)
  kLate,        ///< a frame came more than the window after the trigger
  kMismatched,  ///< a frame does not fit the trigger: wrong size for its camera, or a camera
                ///< stays behind the trigger's sequence after max_stale_frames discards
};

/// "matched", "missing_frame", "late_frame", "mismatched_frame". Never null.
const char* sync_verdict_name(SyncVerdict verdict);

struct SyncConfig {
  int32_t camera_count = 0;
  /// A frame timestamped more than this after its trigger is late; 0 disables the time check
  /// (free-running triggers are made by the frames themselves).
  uint64_t window_ns = 0;
  /// Frames discarded per camera and trigger before giving up (bounds the loop).
  uint32_t max_stale_frames = 1024;
  /// The size each camera must deliver (the rig the model was trained for); 0 = not checked.
  int32_t width[kMaxCameras] = {};
  int32_t height[kMaxCameras] = {};
};

class FrameSync {
 public:
  explicit FrameSync(const SyncConfig& config) : config_(config) {}

  /// For triggers that follow frames: makes sure every camera has a frame not yet used, reading
  /// from `source` where needed. Returns the source's result (kOk when nothing had to be read).
  [[nodiscard]] PullResult prefetch(CameraSource& source, FrameSet& frames);

  /// Finds the frames of `trigger` in `frames`, reading from `source` as needed, and sets
  /// `verdict`. Counts discarded stale frames in `counters.frames_stale` (drops are the
  /// caller's to count, from the verdict). kInterrupted is resumable: call again with the same
  /// trigger. On kOk the frames of this trigger are marked used: their pixels stay valid until the
  /// next prefetch()/match(). Never allocates.
  [[nodiscard]] PullResult match(const TriggerEvent& trigger, CameraSource& source,
                                 FrameSet& frames, SyncVerdict& verdict,
                                 RuntimeCounters& counters);

  /// The frame sequence of trigger sequence 0 (valid once the first trigger was matched).
  [[nodiscard]] bool has_offset() const { return has_offset_; }
  [[nodiscard]] uint64_t frame_sequence_of(uint64_t trigger_sequence) const {
    return trigger_sequence + offset_;
  }

 private:
  SyncConfig config_;
  bool has_offset_ = false;
  uint64_t offset_ = 0;  ///< modular: frame sequence − trigger sequence
  bool used_[kMaxCameras] = {};
  uint32_t stale_[kMaxCameras] = {};  ///< discards for the trigger being matched
};

}  // namespace mocap
