#include "mocap/runtime/trigger.h"

#include <cerrno>
#include <cmath>

namespace mocap {

SoftTrigger::SoftTrigger(double rate_hz) {
  if (rate_hz > 0.0) period_ns_ = static_cast<uint64_t>(std::llround(1e9 / rate_hz));
  if (rate_hz > 0.0 && period_ns_ == 0) period_ns_ = 1;
}

PullResult SoftTrigger::wait(TriggerEvent& out) {
  const uint64_t now_ns = monotonic_now_ns();
  if (period_ns_ == 0) {
    out.sequence = next_index_++;
    out.timestamp_ns = now_ns;
    return PullResult::kOk;
  }
  if (!started_) {
    start_ns_ = now_ns;
    started_ = true;
  }
  uint64_t deadline_ns = start_ns_ + next_index_ * period_ns_;
  if (now_ns >= deadline_ns) {
    // Late: fire the latest deadline that has passed; the ones before it are a sequence gap.
    next_index_ = (now_ns - start_ns_) / period_ns_;
    deadline_ns = start_ns_ + next_index_ * period_ns_;
  } else {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000ull);
    ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000ull);
    const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    if (rc == EINTR) return PullResult::kInterrupted;
    // Any other failure of an absolute sleep on a valid clock cannot happen; firing at once
    // keeps the sequence correct if it ever does.
  }
  out.sequence = next_index_++;
  out.timestamp_ns = deadline_ns;
  return PullResult::kOk;
}

}  // namespace mocap
