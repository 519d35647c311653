#include "mocap/coarse.h"

namespace mocap {
namespace {

inline uint32_t bit_at(const uint64_t* v, uint32_t b) { return static_cast<uint32_t>((v[b >> 6] >> (b & 63)) & 1u); }

}  // namespace

Status CoarseParts::build(const ModelView& model) {
  part_count_ = 0;
  const int32_t row_bits = model.m * kTileSide;  // tile order: row-major over the m tiles side by side
  const int32_t words = model.words_per_image;
  const auto packed_position = [&](int32_t row, int32_t column) -> uint16_t {
    const int32_t tile_bit = row * row_bits + column;
    return model.bit_order != nullptr ? model.bit_order[tile_bit] : static_cast<uint16_t>(tile_bit);
  };
  int64_t total_words = 0;
  const int32_t parts = model.part_count < kMaxParts ? model.part_count : kMaxParts;
  for (int32_t p = 0; p < parts; ++p) {
    const uint64_t* mask = model.part_masks + int64_t(p) * words;
    int32_t cells = 0;
    for (int32_t r = 0; r < kCoarseSide; ++r)
      for (int32_t c = 0; c < model.m * kCoarseSide; ++c) {
        uint16_t at[4] = {packed_position(2 * r, 2 * c), packed_position(2 * r, 2 * c + 1),
                          packed_position(2 * r + 1, 2 * c), packed_position(2 * r + 1, 2 * c + 1)};
        if ((bit_at(mask, at[0]) | bit_at(mask, at[1]) | bit_at(mask, at[2]) | bit_at(mask, at[3])) == 0) continue;
        for (int i = 0; i < 4; ++i) pixels_[p][cells][i] = at[i];
        ++cells;
      }
    cells_[p] = cells;
    words_[p] = (cells + 63) / 64;
    offset_[p] = total_words * model.n;
    total_words += words_[p];
  }
  if (total_words * model.n > int64_t(kMaxN) * kMaxCoarseWords)
    return make_status(StatusCode::kAboveCapacity, "coarse words (n x the parts' pooled words)", total_words * model.n,
                       int64_t(kMaxN) * kMaxCoarseWords);
  for (int32_t p = 0; p < parts; ++p)
    for (int32_t j = 0; j < model.n; ++j)
      pool(model.packed_images + int64_t(j) * words, p, images_ + offset_[p] + int64_t(j) * words_[p]);
  part_count_ = parts;
  return ok_status();
}

void CoarseParts::pool(const uint64_t* packed, int32_t part, uint64_t* out) const {
  for (int32_t w = 0; w < words_[part]; ++w) out[w] = 0;
  for (int32_t cell = 0; cell < cells_[part]; ++cell) {
    const uint16_t* at = pixels_[part][cell];
    const uint32_t set = bit_at(packed, at[0]) + bit_at(packed, at[1]) + bit_at(packed, at[2]) + bit_at(packed, at[3]);
    if (set >= 2) out[cell >> 6] |= uint64_t{1} << (cell & 63);
  }
}

}  // namespace mocap
