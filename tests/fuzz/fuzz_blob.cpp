// Fuzzes open_blob: any bytes must give a Status, never a read outside the buffer (ASan) or UB
// (UBSan). Each input is tried as is and, resealed (all CRCs recomputed), so the mutations also
// reach the checks behind the checksums. An accepted blob is then run through the Estimator.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "blob_writer.h"
#include "mocap/blob.h"
#include "mocap/estimator.h"

namespace {

mocap::Estimator g_estimator;
mocap::Estimate g_estimate;

void try_blob(const uint8_t* data, size_t size) {
  // An exact-size heap copy (new[] is 16-aligned): one byte past the end is an ASan report.
  std::unique_ptr<uint8_t[]> copy(new uint8_t[size == 0 ? 1 : size]);
  if (size > 0) std::memcpy(copy.get(), data, size);
  mocap::BlobView view;
  const mocap::Status st = mocap::open_blob(copy.get(), size, view);
  char msg[256];
  st.format(msg, sizeof msg);
  if (!st.ok()) return;
  // The blob's own default method (part-knn for a blob with parts, as the seed).
  mocap::EstimatorConfig config;
  config.method = mocap::Estimator::default_method(view);
  if (!g_estimator.init(view, config).ok()) return;
  const mocap::ModelView& mv = view.model;
  // Every method the model allows, in turn (part-knn only with parts).
  const int32_t methods = mv.part_count > 0 ? 3 : 2;
  for (int32_t i = 0; i < mv.n && i < 6; ++i)
    (void)g_estimator.estimate_from_packed(mv.packed_images + int64_t(i) * mv.words_per_image, mv.words_per_image,
                                           static_cast<mocap::EstimateMethod>(i % methods), i, g_estimate);
  // The run-time path on frames of the rig's sizes (a box in the middle of each), through the
  // blob's fixed crops when it has them: an accepted crop must lie inside its camera's frame.
  std::vector<std::vector<uint8_t>> pixels(static_cast<size_t>(mv.m));
  mocap::FrameView frames[mocap::kMaxCameras];
  for (int32_t c = 0; c < mv.m; ++c) {
    const int32_t w = static_cast<int32_t>(view.cameras[c].width_px), h = static_cast<int32_t>(view.cameras[c].height_px);
    std::vector<uint8_t>& p = pixels[static_cast<size_t>(c)];
    p.assign(static_cast<size_t>(w) * static_cast<size_t>(h), 0);
    for (int32_t y = h / 4; y < h - h / 4; ++y)
      for (int32_t x = w / 4; x < w - w / 4; ++x) p[static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)] = 1;
    frames[c] = mocap::FrameView{p.data(), w, h, w};
  }
  const mocap::Status run = g_estimator.estimate(frames, mv.m, 1, 1, g_estimate);
  // A crop inside the frame is never a bad value (only empty or full); with a root, the band or a
  // crop that follows it may leave the frame.
  if (mv.fixed_crop && mv.root == nullptr && run.code == mocap::StatusCode::kBadValue) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try_blob(data, size);
  if (size >= sizeof(mocap::BlobHeader)) {
    std::vector<uint8_t> resealed(data, data + size);
    try {
      mocap::reseal_blob(resealed);
    } catch (const mocap::BlobWriteError&) {
      return 0;  // section table out of bounds: nothing to reseal
    }
    try_blob(resealed.data(), resealed.size());
  }
  return 0;
}
