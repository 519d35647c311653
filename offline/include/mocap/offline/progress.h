// Progress of a long stage on stderr: "render: 1200/5000 (24%, 830/s, ETA 4.6 s)", redrawn at most
// every 0.25 s, and a final line with the stage's total time. Thread-safe: workers call advance().
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace mocap::offline {

class Progress {
 public:
  /// `total` units of work in stage `stage`. Prints nothing when `enabled` is false (tests).
  Progress(std::string stage, int64_t total, bool enabled = true);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  /// Prints the final line if finish() was not called.
  ~Progress();

  /// Adds `units` of finished work; redraws when the last redraw is older than 0.25 s.
  void advance(int64_t units = 1);
  /// Prints the final line "stage: total in T s (rate/s)" once. Returns the elapsed seconds.
  double finish();
  double elapsed_s() const;

 private:
  void draw(bool final_line);

  std::string stage_;
  int64_t total_;
  bool enabled_;
  std::atomic<int64_t> done_{0};
  std::atomic<bool> finished_{false};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex draw_mutex_;
};

}  // namespace mocap::offline
