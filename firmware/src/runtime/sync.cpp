#include "mocap/runtime/sync.h"

namespace mocap {

const char* sync_verdict_name(SyncVerdict verdict) {
  switch (verdict) {
    case SyncVerdict::kMatched: return "matched";
    case SyncVerdict::kMissing: return "missing_frame";
    case SyncVerdict::kLate: return "late_frame";
    case SyncVerdict::kMismatched: return "mismatched_frame";
  }
  return "unknown";
}

PullResult FrameSync::prefetch(CameraSource& source, FrameSet& frames) {
  bool need[kMaxCameras] = {};
  bool any = false;
  for (int32_t c = 0; c < config_.camera_count; ++c) {
    need[c] = !frames.frames[c].present || used_[c];
    any = any || need[c];
  }
  if (!any) return PullResult::kOk;
  const PullResult r = source.next_frames(need, frames);
  if (r != PullResult::kOk) return r;
  for (int32_t c = 0; c < config_.camera_count; ++c)
    if (need[c]) used_[c] = false;
  return PullResult::kOk;
}

PullResult FrameSync::match(const TriggerEvent& trigger, CameraSource& source, FrameSet& frames,
                            SyncVerdict& verdict, RuntimeCounters& counters) {
  const int32_t m = config_.camera_count;
  // Each pass discards one stale frame per stale camera; stale_ bounds the passes.
  for (;;) {
    const PullResult r = prefetch(source, frames);
    if (r != PullResult::kOk) return r;
    if (!has_offset_) {
      uint64_t first = frames.frames[0].sequence;
      for (int32_t c = 1; c < m; ++c)
        if (frames.frames[c].sequence < first) first = frames.frames[c].sequence;
      offset_ = first - trigger.sequence;
      has_offset_ = true;
    }
    const uint64_t expected = trigger.sequence + offset_;
    bool any_stale = false;
    bool exhausted = false;
    for (int32_t c = 0; c < m; ++c) {
      if (static_cast<int64_t>(frames.frames[c].sequence - expected) >= 0) continue;
      used_[c] = true;  // older than the trigger: discard it
      ++counters.frames_stale;
      any_stale = true;
      if (++stale_[c] >= config_.max_stale_frames) exhausted = true;
    }
    if (exhausted) {
      for (int32_t c = 0; c < m; ++c) {
        if (frames.frames[c].sequence == expected) used_[c] = true;
        stale_[c] = 0;
      }
      verdict = SyncVerdict::kMismatched;
      return PullResult::kOk;
    }
    if (!any_stale) break;
  }
  for (int32_t c = 0; c < m; ++c) stale_[c] = 0;

  const uint64_t expected = trigger.sequence + offset_;
  bool missing = false;
  for (int32_t c = 0; c < m; ++c) missing = missing || frames.frames[c].sequence != expected;
  if (missing) {
    // The frames of this trigger are used up; the newer ones wait for their own trigger.
    for (int32_t c = 0; c < m; ++c)
      if (frames.frames[c].sequence == expected) used_[c] = true;
    verdict = SyncVerdict::kMissing;
    return PullResult::kOk;
  }
  verdict = SyncVerdict::kMatched;
  for (int32_t c = 0; c < m; ++c) {
    const Frame& f = frames.frames[c];
    used_[c] = true;
    if ((config_.width[c] != 0 && f.width != config_.width[c]) ||
        (config_.height[c] != 0 && f.height != config_.height[c])) {
      verdict = SyncVerdict::kMismatched;
    } else if (verdict == SyncVerdict::kMatched && config_.window_ns != 0 &&
               f.timestamp_ns > trigger.timestamp_ns &&
               f.timestamp_ns - trigger.timestamp_ns > config_.window_ns) {
      verdict = SyncVerdict::kLate;
    }
  }
  return PullResult::kOk;
}

}  // namespace mocap
