// Fuzzes open_blob: any bytes must give a Status, never a read outside the buffer (ASan) or UB
// (UBSan). Each input is tried as is and, resealed (all CRCs recomputed), so the mutations also
// reach the checks behind the checksums. An accepted blob is then run through the Estimator.
#include <cstdint>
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
  if (!g_estimator.init(view, mocap::EstimatorConfig{}).ok()) return;
  const mocap::ModelView& mv = view.model;
  for (int32_t i = 0; i < mv.n && i < 4; ++i)
    (void)g_estimator.estimate_from_packed(mv.packed_images + int64_t(i) * mv.words_per_image, mv.words_per_image,
                                           i % 2 ? mocap::EstimateMethod::kImageKnn : mocap::EstimateMethod::kOutOfSample,
                                           i, g_estimate);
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
