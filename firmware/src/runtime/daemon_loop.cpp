#include <unistd.h>

#include <cinttypes>
#include <cstdio>

#include "mocap/runtime/daemon.h"

namespace mocap {

Daemon::Daemon(Trigger& trigger, CameraSource& source, Estimator& estimator,
               const PoseLayout& layout, PoseOutput& output, const DaemonLoopConfig& config)
    : trigger_(trigger),
      source_(source),
      estimator_(estimator),
      layout_(layout),
      output_(output),
      config_(config),
      sync_(config.sync) {
  frames_.camera_count = config.sync.camera_count;
  counters_.camera_count = config.sync.camera_count;
  // A config out of range leaves the watch without cameras: residuals are still counted.
  if (!camera_moved_.configure(config.sync.camera_count, config.camera_moved)) camera_moved_ = CameraMovedWatch{};
}

void Daemon::watch_cameras(const TriggerEvent& trigger) {
  const int32_t cameras = estimate_.camera_count < counters_.camera_count ? estimate_.camera_count : counters_.camera_count;
  if (cameras < counters_.camera_count) return;  // a model without per-camera residuals
  for (int32_t c = 0; c < cameras; ++c) counters_.camera_residual[c].record(estimate_.camera_residual[c]);
  const int32_t moved = camera_moved_.record(estimate_.camera_residual);
  if (moved < 0) return;
  ++counters_.camera_moved[moved];
  if (config_.warning_fd < 0) return;
  const CameraMovedConfig& watch = camera_moved_.config();
  char line[320];
  const int n = std::snprintf(line, sizeof line,
                              "mocapd: camera_moved: camera %d at trigger %" PRIu64
                              ": its residual's median over the last %d poses is %.2f (above %.2f) while the "
                              "other cameras stay below %.2f; has it moved? (check its calibration)\n",
                              moved, trigger.sequence, watch.window, static_cast<double>(camera_moved_.median(moved)),
                              static_cast<double>(watch.moved_level), static_cast<double>(watch.others_level));
  if (n > 0) (void)!::write(config_.warning_fd, line, static_cast<size_t>(n) < sizeof line ? static_cast<size_t>(n) : sizeof line - 1);
}

bool Daemon::add_pose_recorder(PoseRecorder* recorder) {
  for (PoseRecorder*& slot : recorders_) {
    if (slot == nullptr) {
      slot = recorder;
      return true;
    }
  }
  return false;
}

void Daemon::emit(const char* line, size_t length) {
  if (length == 0) {
    ++counters_.output_errors;  // a line that did not fit its buffer: count, never truncate
    return;
  }
  if (!output_.write_line(line, length)) {
    ++counters_.output_errors;
    error_.set("%s", output_.error());
    output_failed_ = true;
  }
}

bool Daemon::handle_trigger(const TriggerEvent& trigger, const volatile std::sig_atomic_t* stop,
                            DaemonExit& exit) {
  if (has_last_trigger_ && trigger.sequence > last_trigger_sequence_ + 1)
    counters_.triggers_missed += trigger.sequence - last_trigger_sequence_ - 1;
  has_last_trigger_ = true;
  last_trigger_sequence_ = trigger.sequence;

  SyncVerdict verdict = SyncVerdict::kMissing;
  PullResult r;
  for (;;) {  // a signal interrupts a blocking read; retry unless asked to stop
    r = sync_.match(trigger, source_, frames_, verdict, counters_);
    if (r != PullResult::kInterrupted) break;
    if (*stop != 0) {
      exit = DaemonExit::kStopRequested;
      return false;
    }
  }
  counters_.frames = source_.frames_delivered();
  if (r == PullResult::kEnd) {  // the trigger came after the last frame: not counted
    exit = DaemonExit::kInputEnded;
    return false;
  }
  if (r == PullResult::kError) {
    ++counters_.source_errors;
    error_.set("%s", source_.error());
    exit = DaemonExit::kError;
    return false;
  }
  ++counters_.triggers;

  size_t length = 0;
  int32_t no_strobe_camera = -1;
  if (verdict == SyncVerdict::kMatched && exposure_ != nullptr &&
      !exposure_->check(trigger, no_strobe_camera)) {
    ++counters_.drops_strobe;
    char reason[448];
    if (exposure_->error()[0] != '\0')
      std::snprintf(reason, sizeof reason, "%s", exposure_->error());
    else
      std::snprintf(reason, sizeof reason, "camera %d: no exposure strobe for this trigger",
                    no_strobe_camera);
    const uint64_t now_ns = monotonic_now_ns();
    const uint64_t latency_us =
        now_ns > trigger.timestamp_ns ? (now_ns - trigger.timestamp_ns) / 1000 : 0;
    length = format_drop_line(trigger, "no_strobe", reason, latency_us, line_, sizeof line_);
  } else if (verdict != SyncVerdict::kMatched) {
    if (verdict == SyncVerdict::kMissing) ++counters_.drops_missing;
    if (verdict == SyncVerdict::kLate) ++counters_.drops_late;
    if (verdict == SyncVerdict::kMismatched) ++counters_.drops_mismatched;
    const uint64_t now_ns = monotonic_now_ns();
    const uint64_t latency_us =
        now_ns > trigger.timestamp_ns ? (now_ns - trigger.timestamp_ns) / 1000 : 0;
    length = format_drop_line(trigger, sync_verdict_name(verdict), nullptr, latency_us, line_,
                              sizeof line_);
  } else {
    FrameView views[kMaxCameras];
    for (int32_t c = 0; c < frames_.camera_count; ++c) {
      const Frame& f = frames_.frames[c];
      views[c].pixels = f.pixels;
      views[c].width = f.width;
      views[c].height = f.height;
      views[c].stride = f.width;
    }
    const Status status = estimator_.estimate(views, frames_.camera_count, trigger.sequence,
                                              trigger.timestamp_ns, estimate_);
    const uint64_t now_ns = monotonic_now_ns();
    const uint64_t latency_us =
        now_ns > trigger.timestamp_ns ? (now_ns - trigger.timestamp_ns) / 1000 : 0;
    if (status.ok()) {
      ++counters_.poses;
      counters_.latency.record(latency_us);
      watch_cameras(trigger);
      for (PoseRecorder*& recorder : recorders_) {
        if (recorder != nullptr && !recorder->record(estimate_)) {
          ++counters_.output_errors;
          recorder = nullptr;  // its error() says why; mocapd reports it at exit
        }
      }
      length = format_pose_line(trigger, sync_.frame_sequence_of(trigger.sequence), estimate_,
                                layout_, latency_us, line_, sizeof line_);
    } else {
      ++counters_.drops_estimate;
      char reason[256];
      length = format_drop_line(trigger, estimate_status_name(status.code),
                                status.format(reason, sizeof reason), latency_us, line_,
                                sizeof line_);
    }
  }
  emit(line_, length);
  if (output_failed_) {
    exit = DaemonExit::kError;
    return false;
  }
  return true;
}

DaemonExit Daemon::run(const volatile std::sig_atomic_t* stop) {
  for (;;) {
    if (*stop != 0) return DaemonExit::kStopRequested;
    if (output_failed_) return DaemonExit::kError;  // a failed sink stays failed
    if (config_.max_triggers != 0 && counters_.triggers >= config_.max_triggers)
      return DaemonExit::kFrameLimit;
    if (trigger_.follows_frames()) {
      const PullResult r = sync_.prefetch(source_, frames_);
      counters_.frames = source_.frames_delivered();
      if (r == PullResult::kInterrupted) continue;
      if (r == PullResult::kEnd) return DaemonExit::kInputEnded;
      if (r == PullResult::kError) {
        ++counters_.source_errors;
        error_.set("%s", source_.error());
        return DaemonExit::kError;
      }
    }
    TriggerEvent trigger;
    const PullResult r = trigger_.wait(trigger);
    if (r == PullResult::kInterrupted) continue;
    if (r == PullResult::kEnd) return DaemonExit::kInputEnded;
    if (r == PullResult::kError) {
      error_.set("trigger %s: %s", trigger_.name(), trigger_.error());
      return DaemonExit::kError;
    }
    DaemonExit exit = DaemonExit::kError;
    if (!handle_trigger(trigger, stop, exit)) return exit;
  }
}

}  // namespace mocap
