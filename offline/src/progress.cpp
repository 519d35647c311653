#include "mocap/offline/progress.h"

#include <cstdio>
#include <utility>

namespace mocap::offline {

Progress::Progress(std::string stage, int64_t total, bool enabled)
    : stage_(std::move(stage)), total_(total), enabled_(enabled),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

Progress::~Progress() {
  if (!finished_.load()) finish();
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(int64_t units) {
  done_.fetch_add(units);
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  // try_lock: a worker never waits for another worker's redraw.
  std::unique_lock<std::mutex> lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - last_draw_ < std::chrono::milliseconds(250)) return;
  last_draw_ = now;
  draw(false);
}

double Progress::finish() {
  const double t = elapsed_s();
  if (finished_.exchange(true)) return t;
  if (enabled_) {
    std::lock_guard<std::mutex> lock(draw_mutex_);
    draw(true);
  }
  return t;
}

void Progress::draw(bool final_line) {
  const double t = elapsed_s();
  const int64_t done = done_.load();
  const double rate = t > 0 ? static_cast<double>(done) / t : 0.0;
  if (final_line) {
    std::fprintf(stderr, "\r%s: %lld in %.3f s (%.0f/s)\x1b[K\n", stage_.c_str(),
                 static_cast<long long>(done), t, rate);
    return;
  }
  const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
  const double pct = total_ > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 0.0;
  std::fprintf(stderr, "\r%s: %lld/%lld (%.0f%%, %.0f/s, ETA %.1f s)\x1b[K", stage_.c_str(),
               static_cast<long long>(done), static_cast<long long>(total_), pct, rate, eta);
}

}  // namespace mocap::offline
