#include "mocap/runtime/trigger.h"

#include <cerrno>
#include <cmath>

namespace mocap {

uint64_t period_ns_from_rate(double rate_hz) {
  if (!(rate_hz > 0.0)) return 0;
  const uint64_t period_ns = static_cast<uint64_t>(std::llround(1e9 / rate_hz));
  return period_ns == 0 ? 1 : period_ns;
}

PullResult PeriodicSchedule::next(uint64_t& index, uint64_t& deadline_ns) {
  const uint64_t now_ns = monotonic_now_ns();
  if (!started_) {
    start_ns_ = now_ns;
    started_ = true;
  }
  uint64_t deadline = start_ns_ + next_index_ * period_ns_;
  if (now_ns >= deadline) {
    // Late: the latest deadline that has passed; the ones before it are a sequence gap.
    next_index_ = (now_ns - start_ns_) / period_ns_;
    deadline = start_ns_ + next_index_ * period_ns_;
  } else {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline / 1000000000ull);
    ts.tv_nsec = static_cast<long>(deadline % 1000000000ull);
    // Only EINTR can fail an absolute sleep on CLOCK_MONOTONIC with a valid time.
    if (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR)
      return PullResult::kInterrupted;
  }
  index = next_index_++;
  deadline_ns = deadline;
  return PullResult::kOk;
}

PullResult SoftTrigger::wait(TriggerEvent& out) {
  if (schedule_.period_ns() == 0) {
    out.sequence = free_run_sequence_++;
    out.timestamp_ns = monotonic_now_ns();
    return PullResult::kOk;
  }
  return schedule_.next(out.sequence, out.timestamp_ns);
}

}  // namespace mocap
