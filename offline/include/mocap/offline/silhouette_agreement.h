// What the silhouette fits share (mocap-refine-rig moves cameras, mocap-fit-actor shapes the
// body): frames spread over a set, cameras and masks at a fraction of the resolution, a loop on a
// few threads, and how well a rendered silhouette agrees with a captured one.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "mocap/sim/camera.h"
#include "mocap/sim/error.h"
#include "mocap/sim/renderer.h"

namespace mocap::offline {

/// `count` indices spread evenly over 0..total-1 (all of them when count is 0 or not below total).
std::vector<int32_t> spread(int32_t total, int32_t count);

/// `camera` at 1/scale of its resolution (pixel centres kept: u' = (u + 0.5)/scale − 0.5).
sim::Camera scaled_camera(const sim::Camera& camera, int32_t scale);

/// A mask (0 / nonzero) at 1/scale: a pixel is person (1) where at least half of its block is.
std::vector<uint8_t> scaled_mask(const std::vector<uint8_t>& mask, int32_t width, int32_t height, int32_t scale);

/// Pixel counts of a rendered silhouette against a captured one.
struct Agreement {
  int64_t xor_px = 0, union_px = 0;
  double iou() const { return union_px > 0 ? 1.0 - double(xor_px) / double(union_px) : 1.0; }
  Agreement& operator+=(const Agreement& other) {
    xor_px += other.xor_px;
    union_px += other.union_px;
    return *this;
  }
};

/// `image` (rendered) against `captured` (same size; `captured_px` of its pixels nonzero). Pixels
/// whose rendered part id p has left_out[p] (when left_out is not null; the image needs its part
/// channel) count in neither the XOR nor the union.
Agreement agreement(const sim::CameraImage& image, const std::vector<uint8_t>& captured, int64_t captured_px,
                    const std::vector<bool>* left_out = nullptr);

/// "4.2 s" or "73 s".
std::string format_seconds(double s);

/// Runs work(thread, item) for items 0..count-1 on `threads` threads; rethrows the first error as
/// mocap::sim::Error (the other items are then skipped).
template <class Work>
void parallel_for(int32_t threads, int32_t count, const Work& work) {
  std::atomic<int32_t> next{0};
  std::mutex mutex;
  std::string first_error;
  const auto worker = [&](int32_t thread) {
    for (int32_t i = next++; i < count; i = next++) {
      try {
        work(thread, i);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (first_error.empty()) first_error = e.what();
        next = count;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int32_t t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (std::thread& t : pool) t.join();
  if (!first_error.empty()) throw sim::Error(first_error);
}

}  // namespace mocap::offline
