#include <doctest/doctest.h>

#include <algorithm>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "mocap/pooled.h"
#include "mocap/popcount.h"
#include "synthetic_model.h"

using namespace mocap;

namespace {

uint32_t bit_of(const uint64_t* v, int32_t b) { return static_cast<uint32_t>((v[b >> 6] >> (b & 63)) & 1u); }

// The ModelView fields Pooled2Parts reads: images, parts' masks, bit order (null = tile order).
ModelView part_view(int32_t n, int32_t m, const std::vector<uint64_t>& images, const std::vector<uint64_t>& masks,
                    int32_t parts, const uint16_t* bit_order) {
  ModelView view;
  view.n = n;
  view.m = m;
  view.words_per_image = words_per_image(m);
  view.packed_images = images.data();
  view.part_count = parts;
  view.part_masks = masks.data();
  view.bit_order = bit_order;
  return view;
}

// A model of random images and part masks, packed through a random bit order (or none).
struct RandomPartModel {
  int32_t n, m, words;
  std::vector<uint64_t> images, masks;
  std::vector<uint16_t> order;
  ModelView view;
  RandomPartModel(int32_t n_, int32_t m_, int32_t parts, bool reorder, uint64_t seed)
      : n(n_), m(m_), words(words_per_image(m_)) {
    images = test::random_images(n, m, seed, 0.4);
    // A dense mask and a sparse one: cells at the sparse mask's edges hold pixels outside it.
    masks = test::random_images(1, m, seed + 1, 0.6);
    for (int32_t p = 1; p < parts; ++p) {
      const std::vector<uint64_t> sparse = test::random_images(1, m, seed + 1 + p, 0.02);
      masks.insert(masks.end(), sparse.begin(), sparse.end());
    }
    if (reorder) {
      order.resize(static_cast<size_t>(m) * kTileBits);
      std::iota(order.begin(), order.end(), uint16_t{0});
      std::mt19937_64 rng(seed + 9);
      std::shuffle(order.begin(), order.end(), rng);
    }
    view = part_view(n, m, images, masks, parts, reorder ? order.data() : nullptr);
  }
  int32_t packed_position(int32_t row, int32_t column) const {
    const int32_t tile_bit = row * m * kTileSide + column;
    return order.empty() ? tile_bit : order[static_cast<size_t>(tile_bit)];
  }
};

}  // namespace

// Each part's pooled images of Level are the thermometer codes of the Side×Side cells its mask
// touches (bit l·cells + cell when count·(Levels + 1) ≥ (l + 1)·Side²; one level: the majority),
// in tile order, for every camera count, with and without a bit order; a query pools the same way.
template <typename Level>
void check_pooling(const char* capacity_name) {
  constexpr int32_t side = Level::kSide, across = Level::kCellsAcross, levels = Level::kLevels;
  auto level = std::make_unique<Level>();  // megabytes: not on the stack
  for (int32_t m = 1; m <= kMaxCameras; ++m)
    for (bool reorder : {false, true}) {
      CAPTURE(side);
      CAPTURE(m);
      CAPTURE(reorder);
      const RandomPartModel model(40, m, 2, reorder, 50 + static_cast<uint64_t>(m));
      REQUIRE(level->build(model.view, capacity_name).ok());
      REQUIRE(level->part_count() == 2);
      for (int32_t p = 0; p < 2; ++p) {
        const uint64_t* mask = model.masks.data() + int64_t(p) * model.words;
        // The reference: walk the cells row by row across the tiles, as a picture.
        std::vector<std::vector<uint32_t>> counts(static_cast<size_t>(model.n));  // per cell
        for (int32_t r = 0; r < across; ++r)
          for (int32_t c = 0; c < m * across; ++c) {
            std::vector<int32_t> at;
            for (int32_t i = 0; i < side; ++i)
              for (int32_t j = 0; j < side; ++j) at.push_back(model.packed_position(side * r + i, side * c + j));
            uint32_t in_mask = 0;
            for (int32_t b : at) in_mask += bit_of(mask, b);
            if (in_mask == 0) continue;
            for (int32_t j = 0; j < model.n; ++j) {
              const uint64_t* image = model.images.data() + int64_t(j) * model.words;
              uint32_t set = 0;
              for (int32_t b : at) set += bit_of(image, b);
              counts[static_cast<size_t>(j)].push_back(set);
            }
          }
        const int32_t cells = static_cast<int32_t>(counts[0].size());
        REQUIRE(cells > 0);
        REQUIRE(level->words(p) == (levels * cells + 63) / 64);
        const auto expect = [&](int32_t j, int32_t b) -> uint32_t {
          if (b >= levels * cells) return 0;  // pad bits
          const uint32_t count = counts[static_cast<size_t>(j)][static_cast<size_t>(b % cells)];
          return count * (levels + 1) >= static_cast<uint32_t>((b / cells + 1) * side * side) ? 1u : 0u;
        };
        std::vector<uint64_t> pooled(static_cast<size_t>(level->words(p)));
        for (int32_t j = 0; j < model.n; ++j) {
          const uint64_t* row = level->images(p) + int64_t(j) * level->words(p);
          for (int32_t b = 0; b < level->words(p) * 64; ++b)
            CHECK(bit_of(row, b) == expect(j, b));
          level->pool(model.images.data() + int64_t(j) * model.words, p, pooled.data());
          CHECK(std::equal(pooled.begin(), pooled.end(), row));
        }
      }
    }
}

TEST_SUITE("firmware.pooled") {
  TEST_CASE("each part's pooled images are the 2x2 majority of the cells its mask touches, in tile order") {
    check_pooling<Pooled2Parts>("pool2");
  }

  TEST_CASE("each part's 4x4-pooled images are two-level thermometer codes (6 and 11 of 16 pixels) of the cells its mask touches") {
    REQUIRE(Pooled4Parts::kLevels == 2);
    check_pooling<Pooled4Parts>("pool4");
  }

  TEST_CASE("a bit order moves no pooled bit, and a model without parts builds an empty index") {
    auto plain = std::make_unique<Pooled2Parts>(), reordered = std::make_unique<Pooled2Parts>();
    RandomPartModel a(30, 2, 2, false, 7), b(30, 2, 2, true, 7);
    // b holds a's images and masks, packed through b's order.
    for (std::vector<uint64_t>* v : {&b.images, &b.masks}) {
      const std::vector<uint64_t>& from = v == &b.images ? a.images : a.masks;
      std::fill(v->begin(), v->end(), 0);
      for (size_t i = 0; i < from.size() / static_cast<size_t>(a.words); ++i)
        for (int32_t t = 0; t < 2 * kTileBits; ++t)
          if (bit_of(from.data() + i * static_cast<size_t>(a.words), t)) {
            const int32_t at = b.order[static_cast<size_t>(t)];
            (*v)[i * static_cast<size_t>(a.words) + static_cast<size_t>(at >> 6)] |= uint64_t{1} << (at & 63);
          }
    }
    REQUIRE(plain->build(a.view, "pool2").ok());
    REQUIRE(reordered->build(b.view, "pool2").ok());
    for (int32_t p = 0; p < 2; ++p) {
      REQUIRE(plain->words(p) == reordered->words(p));
      CHECK(std::equal(plain->images(p), plain->images(p) + int64_t(a.n) * plain->words(p), reordered->images(p)));
    }
    a.view.part_count = 0;
    REQUIRE(plain->build(a.view, "pool2").ok());
    CHECK(plain->part_count() == 0);
  }

  TEST_CASE("parts whose pooled images exceed the capacity are refused, naming it") {
    // kMaxParts parts of full masks over kMaxCameras tiles: the most words a part can have.
    const int32_t per_part = Pooled2Parts::kMaxPartWords;
    const int64_t n64 = int64_t(kMaxN) * kMaxPool2Words / (int64_t(kMaxParts) * per_part) + 1;
    if (n64 > kMaxN) {
      MESSAGE("the capacities hold every part at every n: nothing to refuse");
      return;
    }
    const int32_t n = static_cast<int32_t>(n64), words = words_per_image(kMaxCameras);
    std::vector<uint64_t> images(static_cast<size_t>(n) * words, 0);
    std::vector<uint64_t> masks = test::tile_columns_mask(kMaxCameras, 0, kTileSide);
    for (int32_t p = 1; p < kMaxParts; ++p) masks.insert(masks.end(), masks.begin(), masks.begin() + words);
    ModelView view = part_view(n, kMaxCameras, images, masks, kMaxParts, nullptr);
    auto pooled = std::make_unique<Pooled2Parts>();
    const Status st = pooled->build(view, "pool2 words");
    CHECK(st.code == StatusCode::kAboveCapacity);
    CHECK(std::string(st.field) == "pool2 words");
    CHECK(st.value == int64_t(n) * kMaxParts * per_part);
    CHECK(pooled->part_count() == 0);
    view.n = n - 1;  // one sample fewer fits
    CHECK(pooled->build(view, "pool2 words").ok());
  }

  TEST_CASE("the 4x4 level leaves out the code bits on which too few training images differ, for the training images and the queries alike") {
    // Given random images of low density, so that the 11-of-16 level is rarely set in a cell
    auto all = std::make_unique<Pooled4Parts>(), kept = std::make_unique<Pooled4Parts>();
    const int32_t n = 400, m = 2;
    RandomPartModel model(n, m, 2, true, 31);
    model.images = test::random_images(n, m, 32, 0.3);
    model.view.packed_images = model.images.data();
    REQUIRE(all->build(model.view, "pool4").ok());
    const float rare = 0.01f;  // about 4 images of 400
    REQUIRE(kept->build(model.view, "pool4", rare).ok());
    for (int32_t p = 0; p < 2; ++p) {
      CAPTURE(p);
      // Then a bit stays when more than a share `rare` of the images differ from the rest on it,
      // in the same order
      std::vector<int32_t> expect;
      for (int32_t b = 0; b < all->kept_bits(p); ++b) {
        int32_t set = 0;
        for (int32_t j = 0; j < n; ++j) set += static_cast<int32_t>(bit_of(all->images(p) + int64_t(j) * all->words(p), b));
        if (std::min(set, n - set) > static_cast<double>(rare) * n) expect.push_back(b);
      }
      MESSAGE("part " << p << ": " << expect.size() << " of " << all->kept_bits(p) << " code bits kept");
      REQUIRE(kept->kept_bits(p) == static_cast<int32_t>(expect.size()));
      CHECK(kept->kept_bits(p) < all->kept_bits(p));  // some are left out: the test says something
      CHECK(kept->kept_bits(p) > 0);
      CHECK(kept->words(p) == (kept->kept_bits(p) + 63) / 64);
      // And every training image's and query's code is the full code's kept bits, pad bits zero
      const std::vector<uint64_t> queries = test::random_images(20, m, 33, 0.3);
      std::vector<uint64_t> full(static_cast<size_t>(all->words(p))), compact(static_cast<size_t>(kept->words(p)));
      for (int32_t j = 0; j < n + 20; ++j) {
        const uint64_t* packed = j < n ? model.images.data() + int64_t(j) * model.words : queries.data() + int64_t(j - n) * model.words;
        all->pool(packed, p, full.data());
        kept->pool(packed, p, compact.data());
        if (j < n) CHECK(std::equal(compact.begin(), compact.end(), kept->images(p) + int64_t(j) * kept->words(p)));
        for (int32_t k = 0; k < kept->words(p) * 64; ++k)
          CHECK(bit_of(compact.data(), k) == (k < kept->kept_bits(p) ? bit_of(full.data(), expect[static_cast<size_t>(k)]) : 0u));
      }
    }
  }
}
