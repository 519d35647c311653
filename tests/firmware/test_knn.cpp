#include <doctest/doctest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "mocap/knn.h"
#include "mocap/popcount.h"
#include "synthetic_model.h"

using namespace mocap;

namespace {

// The reference: every distance (counting only the bits of `mask` when given), then a stable
// sort (ties by index).
std::vector<HammingNeighbour> full_sort(const uint64_t* q, const std::vector<uint64_t>& images, int n, int words,
                                        int exclude, const uint64_t* mask = nullptr) {
  std::vector<HammingNeighbour> all;
  for (int j = 0; j < n; ++j) {
    if (j == exclude) continue;
    uint32_t d = 0;
    for (int w = 0; w < words; ++w) {
      uint64_t v = (q[w] ^ images[static_cast<size_t>(j) * words + w]) & (mask != nullptr ? mask[w] : ~uint64_t(0));
      while (v) { d += v & 1u; v >>= 1; }  // bit by bit: independent of the popcount under test
    }
    all.push_back({j, d});
  }
  std::stable_sort(all.begin(), all.end(), [](auto& a, auto& b) { return a.distance < b.distance; });
  return all;
}

}  // namespace

TEST_SUITE("firmware.knn") {
  TEST_CASE("hamming matches a bit-by-bit count for every length up to the capacity") {
    MESSAGE("popcount backend: " << std::string(popcount_backend()));
    std::mt19937_64 rng(3);
    std::vector<uint64_t> a(kMaxWordsPerImage), b(kMaxWordsPerImage);
    for (auto& v : a) v = rng();
    for (auto& v : b) v = rng();
    for (int words = 0; words <= kMaxWordsPerImage; ++words) {
      uint32_t ref = 0;
      for (int w = 0; w < words; ++w)
        for (int bit = 0; bit < 64; ++bit) ref += ((a[w] ^ b[w]) >> bit) & 1u;
      CHECK(hamming(a.data(), b.data(), words) == ref);
    }
  }

  TEST_CASE("Hamming k-NN over random images equals a stable full sort, with and without pruning, ties and exclusion included") {
    for (int m = 1; m <= kMaxCameras; ++m) {
      const int n = 500, words = words_per_image(m);
      // Sparse images: many equal distances, so the tie order is exercised.
      const std::vector<uint64_t> images = test::random_images(n, m, 100 + m, 0.002);
      const std::vector<uint64_t> queries = test::random_images(5, m, 200 + m, 0.002);
      std::vector<uint32_t> popcounts;
      for (int j = 0; j < n; ++j) popcounts.push_back(image_popcount(images.data() + j * words, words));
      for (int q = 0; q < 5; ++q)
        for (int k : {1, 5, kMaxK}) {
          const int exclude = q == 0 ? -1 : q * 37;
          const auto ref = full_sort(queries.data() + q * words, images, n, words, exclude);
          HammingNeighbour out[kMaxK], pruned[kMaxK];
          REQUIRE(knn_hamming(queries.data() + q * words, images.data(), n, words, k, exclude, out) == k);
          REQUIRE(knn_hamming(queries.data() + q * words, images.data(), n, words, k, exclude, pruned,
                              popcounts.data()) == k);
          for (int j = 0; j < k; ++j) {
            CHECK(out[j].index == ref[static_cast<size_t>(j)].index);
            CHECK(out[j].distance == ref[static_cast<size_t>(j)].distance);
            CHECK(pruned[j].index == ref[static_cast<size_t>(j)].index);
            CHECK(pruned[j].distance == ref[static_cast<size_t>(j)].distance);
          }
        }
    }
  }

  TEST_CASE("Hamming k-NN over drawn silhouettes equals a stable full sort") {
    const BlobContents model = test::bar_model(60, 0.1, 1.5);
    const int words = words_per_image(2);
    const std::vector<test::Mask> masks = test::bar_scene(0.77);
    const FrameView frames[2] = {masks[0].view(), masks[1].view()};
    uint64_t q[kMaxWordsPerImage];
    REQUIRE(preprocess_frames(frames, 2, 1, q).ok());
    const auto ref = full_sort(q, model.packed_images, model.n, words, -1);
    std::vector<uint32_t> popcounts;
    for (int j = 0; j < model.n; ++j) popcounts.push_back(image_popcount(model.packed_images.data() + j * words, words));
    HammingNeighbour out[kMaxK], pruned[kMaxK];
    REQUIRE(knn_hamming(q, model.packed_images.data(), model.n, words, 12, -1, out) == 12);
    REQUIRE(knn_hamming(q, model.packed_images.data(), model.n, words, 12, -1, pruned, popcounts.data()) == 12);
    for (int j = 0; j < 12; ++j) {
      CHECK(out[j].index == ref[static_cast<size_t>(j)].index);
      CHECK(pruned[j].index == ref[static_cast<size_t>(j)].index);
      CHECK(pruned[j].distance == ref[static_cast<size_t>(j)].distance);
    }
    // The nearest silhouettes are the nearest angles: index 0.77 rad is sample 28.2 of the grid.
    CHECK(std::abs(out[0].index - 28.2) < 2.0);
  }

  TEST_CASE("masked Hamming k-NN over random images and masks equals a stable full sort of the masked distances") {
    for (int m = 1; m <= kMaxCameras; ++m) {
      const int n = 400, words = words_per_image(m);
      const std::vector<uint64_t> images = test::random_images(n, m, 300 + m, 0.01);
      const std::vector<uint64_t> queries = test::random_images(4, m, 400 + m, 0.01);
      // A dense random mask, a sparse one (many ties) and one half of every tile.
      std::vector<std::vector<uint64_t>> masks = {test::random_images(1, m, 500 + m, 0.5),
                                                  test::random_images(1, m, 600 + m, 0.05),
                                                  test::tile_columns_mask(m, 0, kTileSide / 2)};
      for (const std::vector<uint64_t>& mask : masks)
        for (int q = 0; q < 4; ++q)
          for (int k : {1, 7, kMaxK}) {
            const int exclude = q == 0 ? -1 : q * 53;
            const uint64_t* query = queries.data() + q * words;
            const auto ref = full_sort(query, images, n, words, exclude, mask.data());
            HammingNeighbour out[kMaxK];
            REQUIRE(knn_hamming_masked(query, images.data(), n, words, mask.data(), k, exclude, out) == k);
            for (int j = 0; j < k; ++j) {
              CHECK(out[j].index == ref[static_cast<size_t>(j)].index);
              CHECK(out[j].distance == ref[static_cast<size_t>(j)].distance);
              CHECK(hamming_masked(query, images.data() + out[j].index * words, mask.data(), words) == out[j].distance);
            }
          }
    }
  }

  TEST_CASE("reranking candidates by the masked distance equals a stable full sort of those candidates, in any order") {
    std::mt19937_64 rng(11);
    for (int m = 1; m <= kMaxCameras; ++m) {
      const int n = 300, words = words_per_image(m);
      const std::vector<uint64_t> images = test::random_images(n, m, 700 + m, 0.01);  // sparse: many ties
      const std::vector<uint64_t> query = test::random_images(1, m, 800 + m, 0.01);
      const std::vector<uint64_t> mask = test::random_images(1, m, 900 + m, 0.3);
      const auto ref = full_sort(query.data(), images, n, words, -1, mask.data());
      // Every image a candidate, shuffled: exactly the exact scan's result.
      std::vector<HammingNeighbour> all;
      for (int j = 0; j < n; ++j) all.push_back({j, 0});
      std::shuffle(all.begin(), all.end(), rng);
      for (int k : {1, 7, kMaxK}) {
        HammingNeighbour out[kMaxK];
        REQUIRE(rerank_hamming_masked(query.data(), images.data(), words, mask.data(), all.data(), n, k, out) == k);
        for (int j = 0; j < k; ++j) {
          CHECK(out[j].index == ref[static_cast<size_t>(j)].index);
          CHECK(out[j].distance == ref[static_cast<size_t>(j)].distance);
        }
      }
      // A subset (every third image): the full sort restricted to it.
      std::vector<HammingNeighbour> some;
      for (int j = n - 1; j >= 0; j -= 3) some.push_back({j, 0});
      std::vector<HammingNeighbour> ref_some;
      for (const HammingNeighbour& e : ref)
        if ((n - 1 - e.index) % 3 == 0) ref_some.push_back(e);
      HammingNeighbour out[kMaxK];
      REQUIRE(rerank_hamming_masked(query.data(), images.data(), words, mask.data(), some.data(),
                                    static_cast<int32_t>(some.size()), kMaxK, out) == kMaxK);
      for (int j = 0; j < kMaxK; ++j) CHECK(out[j].index == ref_some[static_cast<size_t>(j)].index);
      // Fewer candidates than k: all of them; none, or k < 1: nothing.
      CHECK(rerank_hamming_masked(query.data(), images.data(), words, mask.data(), some.data(), 3, kMaxK, out) == 3);
      CHECK(rerank_hamming_masked(query.data(), images.data(), words, mask.data(), some.data(), 0, kMaxK, out) == 0);
      CHECK(rerank_hamming_masked(query.data(), images.data(), words, mask.data(), some.data(), 3, 0, out) == 0);
    }
  }

  TEST_CASE("reranking candidates on whole rows equals a stable full sort of those candidates") {
    std::mt19937_64 rng(12);
    for (int words : {1, 5, 15, 37}) {
      const int n = 400;
      std::vector<uint64_t> images(static_cast<size_t>(n) * words), query(static_cast<size_t>(words));
      for (uint64_t& w : images) w = rng() & rng() & rng();  // sparse: many ties
      for (uint64_t& w : query) w = rng() & rng() & rng();
      const auto ref = full_sort(query.data(), images, n, words, -1);
      std::vector<HammingNeighbour> all;
      for (int j = 0; j < n; ++j) all.push_back({j, 0});
      std::shuffle(all.begin(), all.end(), rng);
      HammingNeighbour out[kMaxK];
      REQUIRE(rerank_hamming(query.data(), images.data(), words, all.data(), n, kMaxK, out) == kMaxK);
      for (int j = 0; j < kMaxK; ++j) {
        CHECK(out[j].index == ref[static_cast<size_t>(j)].index);
        CHECK(out[j].distance == ref[static_cast<size_t>(j)].distance);
      }
      CHECK(rerank_hamming(query.data(), images.data(), words, all.data(), 2, kMaxK, out) == 2);
      CHECK(rerank_hamming(query.data(), images.data(), words, all.data(), 0, kMaxK, out) == 0);
    }
  }

  TEST_CASE("selecting the k nearest by a histogram takes the first k of a stable full sort, in index order") {
    std::mt19937_64 rng(13);
    for (int words : {1, 4, 5, 6, 7, 8, 15, kMaxSelectWords}) {
      const int n = 3000;
      std::vector<uint64_t> images(static_cast<size_t>(n) * words), query(static_cast<size_t>(words));
      for (uint64_t& w : images) w = rng() & rng();  // many ties at every distance
      for (uint64_t& w : query) w = rng() & rng();
      for (int exclude : {-1, 17}) {
        const auto ref = full_sort(query.data(), images, n, words, exclude);
        for (int k : {1, 64, 512, 2048, n - 1, n + 5}) {
          CAPTURE(words);
          CAPTURE(exclude);
          CAPTURE(k);
          std::vector<HammingNeighbour> out(static_cast<size_t>(std::min(k, n)));
          std::vector<uint16_t> scratch(static_cast<size_t>(n));
          const int expected = std::min<int>(k, static_cast<int>(ref.size()));
          REQUIRE(select_hamming(query.data(), images.data(), n, words, k, exclude, out.data(), scratch.data()) == expected);
          std::vector<HammingNeighbour> want(ref.begin(), ref.begin() + expected);
          std::sort(want.begin(), want.end(), [](auto& a, auto& b) { return a.index < b.index; });
          for (int j = 0; j < expected; ++j) {
            CHECK(out[static_cast<size_t>(j)].index == want[static_cast<size_t>(j)].index);
            CHECK(out[static_cast<size_t>(j)].distance == want[static_cast<size_t>(j)].distance);
          }
        }
      }
    }
    // Rows longer than its histogram, k < 1 or no rows: nothing.
    std::vector<uint64_t> wide(static_cast<size_t>(kMaxSelectWords + 1) * 4, 1);
    HammingNeighbour out[4];
    uint16_t scratch[4];
    CHECK(select_hamming(wide.data(), wide.data(), 4, kMaxSelectWords + 1, 4, -1, out, scratch) == 0);
    CHECK(select_hamming(wide.data(), wide.data(), 4, 1, 0, -1, out, scratch) == 0);
    CHECK(select_hamming(wide.data(), wide.data(), 0, 1, 4, -1, out, scratch) == 0);
  }

  TEST_CASE("masked Hamming k-NN with an all-ones mask equals the unmasked k-NN") {
    for (int m : {1, 2, kMaxCameras}) {
      const int n = 300, words = words_per_image(m);
      const std::vector<uint64_t> images = test::random_images(n, m, 700 + m, 0.003);
      const std::vector<uint64_t> query = test::random_images(1, m, 800 + m, 0.003);
      const std::vector<uint64_t> ones(static_cast<size_t>(words), ~uint64_t(0));
      for (int exclude : {-1, 17}) {
        HammingNeighbour masked[kMaxK], plain[kMaxK];
        REQUIRE(knn_hamming_masked(query.data(), images.data(), n, words, ones.data(), kMaxK, exclude, masked) == kMaxK);
        REQUIRE(knn_hamming(query.data(), images.data(), n, words, kMaxK, exclude, plain) == kMaxK);
        for (int j = 0; j < kMaxK; ++j) {
          CHECK(masked[j].index == plain[j].index);
          CHECK(masked[j].distance == plain[j].distance);
        }
        CHECK(hamming_masked(query.data(), images.data(), ones.data(), words) == hamming(query.data(), images.data(), words));
      }
    }
    // Fewer candidates than k, and k < 1, as knn_hamming.
    const std::vector<uint64_t> images = test::random_images(3, 1, 5);
    const std::vector<uint64_t> ones(static_cast<size_t>(words_per_image(1)), ~uint64_t(0));
    HammingNeighbour out[kMaxK];
    CHECK(knn_hamming_masked(images.data(), images.data(), 3, words_per_image(1), ones.data(), 5, 0, out) == 2);
    CHECK(knn_hamming_masked(images.data(), images.data(), 3, words_per_image(1), ones.data(), 0, -1, out) == 0);
  }

  TEST_CASE("hamming_masked and masked_popcount match a bit-by-bit count for every length up to the capacity") {
    // Every length exercises the masked kernel's vector loop and its scalar tail (AVX-512 8, AVX2
    // 4, NEON 2 words per step); the mask's first and last words are nonzero, so the span read is
    // the whole length.
    std::mt19937_64 rng(4);
    std::vector<uint64_t> a(kMaxWordsPerImage), b(kMaxWordsPerImage), mask(kMaxWordsPerImage);
    for (auto& v : a) v = rng();
    for (auto& v : b) v = rng();
    for (auto& v : mask) v = rng() | 1u;
    for (int words = 0; words <= kMaxWordsPerImage; ++words) {
      CAPTURE(words);
      uint32_t ref = 0, ref_pc = 0;
      for (int w = 0; w < words; ++w)
        for (int bit = 0; bit < 64; ++bit) {
          ref += (((a[w] ^ b[w]) & mask[w]) >> bit) & 1u;
          ref_pc += ((a[w] & mask[w]) >> bit) & 1u;
        }
      CHECK(hamming_masked(a.data(), b.data(), mask.data(), words) == ref);
      CHECK(masked_popcount(a.data(), mask.data(), words) == ref_pc);
    }
    // A mask that is one run of words inside the image (the bit-ordered parts): only the run
    // counts, whatever lies outside it, for every start and length.
    const int words = kMaxWordsPerImage;
    for (int lo = 0; lo < 12; ++lo)
      for (int len = 1; lo + len <= words; len += 7) {
        CAPTURE(lo);
        CAPTURE(len);
        std::vector<uint64_t> run(static_cast<size_t>(words), 0);
        for (int w = lo; w < lo + len; ++w) run[static_cast<size_t>(w)] = mask[static_cast<size_t>(w)];
        uint32_t ref = 0;
        for (int w = lo; w < lo + len; ++w)
          for (int bit = 0; bit < 64; ++bit) ref += (((a[w] ^ b[w]) & run[w]) >> bit) & 1u;
        CHECK(hamming_masked(a.data(), b.data(), run.data(), words) == ref);
      }
    // An empty mask counts nothing.
    const std::vector<uint64_t> none(static_cast<size_t>(words), 0);
    CHECK(hamming_masked(a.data(), b.data(), none.data(), words) == 0);
    CHECK(masked_popcount(a.data(), none.data(), words) == 0);
  }

  TEST_CASE("masked Hamming k-NN with masked popcounts gives exactly the result without them") {
    // Contiguous-run masks (as bit-ordered parts have), scattered ones, a tile half; sparse
    // images so that many distances tie; with and without exclusion.
    for (int m = 1; m <= kMaxCameras; ++m) {
      CAPTURE(m);
      const int n = 400, words = words_per_image(m);
      const std::vector<uint64_t> images = test::random_images(n, m, 900 + m, 0.01);
      const std::vector<uint64_t> queries = test::random_images(4, m, 1000 + m, 0.01);
      std::mt19937_64 rng(1100 + m);
      std::vector<std::vector<uint64_t>> masks = {test::random_images(1, m, 1200 + m, 0.5),
                                                  test::random_images(1, m, 1300 + m, 0.05),
                                                  test::tile_columns_mask(m, 0, kTileSide / 2)};
      for (int r = 0; r < 4; ++r) {  // runs of whole words, and runs of bits starting mid-word
        std::vector<uint64_t> run(static_cast<size_t>(words), 0);
        const int bits = m * kTileBits;
        const int first = static_cast<int>(rng() % static_cast<uint64_t>(bits));
        const int last = first + static_cast<int>(rng() % static_cast<uint64_t>(bits - first));
        for (int b = first; b <= last; ++b) run[static_cast<size_t>(b / 64)] |= uint64_t(1) << (b % 64);
        masks.push_back(run);
      }
      for (const std::vector<uint64_t>& mask : masks) {
        std::vector<uint16_t> pcs;
        for (int j = 0; j < n; ++j) {
          const uint32_t pc = masked_popcount(images.data() + j * words, mask.data(), words);
          uint32_t ref = 0;
          for (int w = 0; w < words; ++w)
            for (int bit = 0; bit < 64; ++bit) ref += ((images[static_cast<size_t>(j * words + w)] & mask[w]) >> bit) & 1u;
          REQUIRE(pc == ref);
          pcs.push_back(static_cast<uint16_t>(pc));
        }
        for (int q = 0; q < 4; ++q)
          for (int k : {1, 7, kMaxK}) {
            const int exclude = q == 0 ? -1 : q * 53;
            const uint64_t* query = queries.data() + q * words;
            const auto ref = full_sort(query, images, n, words, exclude, mask.data());
            HammingNeighbour plain[kMaxK], pruned[kMaxK];
            REQUIRE(knn_hamming_masked(query, images.data(), n, words, mask.data(), k, exclude, plain) == k);
            REQUIRE(knn_hamming_masked(query, images.data(), n, words, mask.data(), k, exclude, pruned, pcs.data()) == k);
            for (int j = 0; j < k; ++j) {
              CHECK(pruned[j].index == plain[j].index);
              CHECK(pruned[j].distance == plain[j].distance);
              CHECK(pruned[j].index == ref[static_cast<size_t>(j)].index);
              CHECK(pruned[j].distance == ref[static_cast<size_t>(j)].distance);
            }
          }
      }
    }
    // The query is a training image (distance 0 ties with its duplicates): exclusion keeps the
    // duplicate, pruning or not.
    const int m = 2, words = words_per_image(m), n = 50;
    std::vector<uint64_t> images = test::random_images(n, m, 1400, 0.02);
    std::copy(images.begin() + 3 * words, images.begin() + 4 * words, images.begin() + 30 * words);
    const std::vector<uint64_t> mask = test::tile_columns_mask(m, 10, 40);
    std::vector<uint16_t> pcs;
    for (int j = 0; j < n; ++j) pcs.push_back(static_cast<uint16_t>(masked_popcount(images.data() + j * words, mask.data(), words)));
    HammingNeighbour plain[kMaxK], pruned[kMaxK];
    REQUIRE(knn_hamming_masked(images.data() + 3 * words, images.data(), n, words, mask.data(), 5, 3, plain) == 5);
    REQUIRE(knn_hamming_masked(images.data() + 3 * words, images.data(), n, words, mask.data(), 5, 3, pruned, pcs.data()) == 5);
    CHECK(plain[0].index == 30);
    CHECK(plain[0].distance == 0);
    for (int j = 0; j < 5; ++j) {
      CHECK(pruned[j].index == plain[j].index);
      CHECK(pruned[j].distance == plain[j].distance);
    }
  }

  TEST_CASE("k-NN returns fewer than k when there are fewer candidates and nothing for k < 1") {
    const std::vector<uint64_t> images = test::random_images(3, 1, 5);
    HammingNeighbour out[kMaxK];
    CHECK(knn_hamming(images.data(), images.data(), 3, words_per_image(1), 5, 0, out) == 2);
    CHECK(knn_hamming(images.data(), images.data(), 3, words_per_image(1), 0, -1, out) == 0);
  }

  TEST_CASE("Euclidean k-NN equals a stable full sort") {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    const int n = 1000, d = 3;
    std::vector<float> pts(n * d);
    for (auto& v : pts) v = u(rng);
    for (int q = 0; q < 10; ++q) {
      const float query[3] = {u(rng), u(rng), u(rng)};
      std::vector<int> order(n);
      std::iota(order.begin(), order.end(), 0);
      auto dist = [&](int j) {
        float s = 0;
        for (int c = 0; c < d; ++c) s += (pts[j * d + c] - query[c]) * (pts[j * d + c] - query[c]);
        return s;
      };
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist(a) < dist(b); });
      EuclideanNeighbour out[kMaxKOut];
      REQUIRE(knn_euclidean(query, pts.data(), n, d, kMaxKOut, -1, out) == kMaxKOut);
      for (int j = 0; j < kMaxKOut; ++j) {
        CHECK(out[j].index == order[static_cast<size_t>(j)]);
        CHECK(out[j].distance_sq == dist(order[static_cast<size_t>(j)]));
      }
    }
  }
}
