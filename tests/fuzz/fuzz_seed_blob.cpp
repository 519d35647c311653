// Writes the seed blob for fuzz_blob: a valid 20-sample synthetic model in the newest format, with
// two parts and fixed crops (the two-bar model), so mutations reach the parts section and the
// crops and a bit order that is not the identity (the bits reversed, the images and masks stored
// in that order), so estimate() packs the fuzzed frames through it. With LIMB_PATH, also the same
// model with both joints in one limb part (the second hanging off the first through an inactive
// joint), so mutations reach Estimator::init's limb walk and part-knn's twist alignment. The
// metadata records a body shape, so mutations reach its range checks.
// Usage: fuzz_seed_blob PATH [LIMB_PATH]
#include <algorithm>
#include <cstdio>
#include <cstdint>
#include <exception>
#include <vector>

#include "synthetic_model.h"

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: %s PATH [LIMB_PATH]\n", argv[0]);
    return 2;
  }
  try {
    using namespace mocap;
    BlobContents c = test::two_bar_model(20, 0.1, 1.5, 3, 6, 4);
    const float body_shape[kBlobBodyShapeFactors] = {1.05f, 0.95f, 1.1f, 1.0f, 0.9f};
    std::copy(body_shape, body_shape + kBlobBodyShapeFactors, c.metadata.body_shape);
    BlobContents limb = c;
    test::join_two_bar_parts(limb, true);
    if (argc == 3) save_blob(argv[2], limb);
    const int32_t bits = c.m * kTileBits, words = words_per_image(c.m);
    for (int32_t b = 0; b < bits; ++b) c.bit_order.push_back(static_cast<uint16_t>(bits - 1 - b));
    auto reorder = [&](std::vector<uint64_t>& v) {
      for (size_t at = 0; at < v.size(); at += static_cast<size_t>(words)) {
        std::vector<uint64_t> out(static_cast<size_t>(words), 0);
        for (int32_t b = 0; b < bits; ++b)
          if ((v[at + static_cast<size_t>(b / 64)] >> (b % 64)) & 1u) {
            const int32_t to = c.bit_order[static_cast<size_t>(b)];
            out[static_cast<size_t>(to / 64)] |= uint64_t(1) << (to % 64);
          }
        for (int32_t w = 0; w < words; ++w) v[at + static_cast<size_t>(w)] = out[static_cast<size_t>(w)];
      }
    };
    reorder(c.packed_images);
    reorder(c.part_masks);
    save_blob(argv[1], c);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_seed_blob: %s\n", e.what());
    return 1;
  }
  return 0;
}
