#include "mocap/pooled.h"

namespace mocap {
namespace {

inline uint32_t bit_at(const uint64_t* v, uint32_t b) { return static_cast<uint32_t>((v[b >> 6] >> (b & 63)) & 1u); }

}  // namespace

template <int32_t Side, int32_t Levels, int32_t MaxWords>
Status PooledParts<Side, Levels, MaxWords>::build(const ModelView& model, const char* capacity_name, float rare) {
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
    for (int32_t r = 0; r < kCellsAcross; ++r)
      for (int32_t c = 0; c < model.m * kCellsAcross; ++c) {
        uint16_t* at = pixels_[p] + int64_t(cells) * kCellPixels;
        uint32_t in_mask = 0;
        for (int32_t i = 0; i < Side; ++i)
          for (int32_t j = 0; j < Side; ++j) {
            at[i * Side + j] = packed_position(Side * r + i, Side * c + j);
            in_mask |= bit_at(mask, at[i * Side + j]);
          }
        if (in_mask != 0) ++cells;  // otherwise the next cell overwrites these pixels
      }
    cells_[p] = cells;
    // The code bits to keep: every one, or those on which more than a share `rare` of the
    // training images differ from the rest.
    const int32_t code_bits = Levels * cells;
    for (int32_t b = 0; b < code_bits; ++b) set_count_[b] = 0;
    if (rare > 0.0f)
      for (int32_t j = 0; j < model.n; ++j) {
        uint64_t code[kMaxPartWords];
        pool_all(model.packed_images + int64_t(j) * words, p, code);
        for (int32_t b = 0; b < code_bits; ++b) set_count_[b] += bit_at(code, static_cast<uint32_t>(b));
      }
    const double limit = static_cast<double>(rare) * model.n;
    kept_count_[p] = 0;
    for (int32_t b = 0; b < code_bits; ++b) {
      const uint32_t set = set_count_[b], clear = static_cast<uint32_t>(model.n) - set;
      if (rare > 0.0f && static_cast<double>(set < clear ? set : clear) <= limit) continue;
      kept_[p][kept_count_[p]++] = static_cast<uint16_t>(b);
    }
    words_[p] = (kept_count_[p] + 63) / 64;
    offset_[p] = total_words * model.n;
    total_words += words_[p];
  }
  if (total_words * model.n > int64_t(kMaxN) * MaxWords)
    return make_status(StatusCode::kAboveCapacity, capacity_name, total_words * model.n, int64_t(kMaxN) * MaxWords);
  for (int32_t p = 0; p < parts; ++p)
    for (int32_t j = 0; j < model.n; ++j)
      pool(model.packed_images + int64_t(j) * words, p, images_ + offset_[p] + int64_t(j) * words_[p]);
  part_count_ = parts;
  return ok_status();
}

template <int32_t Side, int32_t Levels, int32_t MaxWords>
void PooledParts<Side, Levels, MaxWords>::pool_all(const uint64_t* packed, int32_t part, uint64_t* out) const {
  for (int32_t w = 0; w < (Levels * cells_[part] + 63) / 64; ++w) out[w] = 0;
  for (int32_t cell = 0; cell < cells_[part]; ++cell) {
    const uint16_t* at = pixels_[part] + int64_t(cell) * kCellPixels;
    uint32_t set = 0;
    for (int32_t i = 0; i < kCellPixels; ++i) set += bit_at(packed, at[i]);
    for (int32_t l = 0; l < Levels; ++l) {
      if (int32_t(set) * (Levels + 1) < (l + 1) * kCellPixels) break;
      const int32_t bit = l * cells_[part] + cell;
      out[bit >> 6] |= uint64_t{1} << (bit & 63);
    }
  }
}

template <int32_t Side, int32_t Levels, int32_t MaxWords>
void PooledParts<Side, Levels, MaxWords>::pool(const uint64_t* packed, int32_t part, uint64_t* out) const {
  if (kept_count_[part] == Levels * cells_[part]) {  // no bit left out
    pool_all(packed, part, out);
    return;
  }
  uint64_t code[kMaxPartWords];
  pool_all(packed, part, code);
  for (int32_t w = 0; w < words_[part]; ++w) out[w] = 0;
  for (int32_t k = 0; k < kept_count_[part]; ++k)
    out[k >> 6] |= static_cast<uint64_t>(bit_at(code, kept_[part][k])) << (k & 63);
}

template class PooledParts<2, 1, kMaxPool2Words>;
template class PooledParts<4, 2, kMaxPool4Words>;

}  // namespace mocap
