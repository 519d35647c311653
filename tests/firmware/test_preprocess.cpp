#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <string>
#include <cmath>
#include <random>
#include <vector>

#include "mocap/preprocess.h"
#include "synthetic_model.h"

using namespace mocap;
using mocap::test::Mask;

namespace {

constexpr int S = kTileSide;

// Reference area resize in double precision, written from the definition: the fraction of each
// output cell's area covered by person pixels. Cells within 1e-9 of 1/2 are reported as -1 (tie).
std::vector<int> reference_tile(const Mask& mask, uint8_t threshold) {
  int x0 = mask.width, y0 = mask.height, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.pixels[static_cast<size_t>(y * mask.width + x)] >= threshold) {
        x0 = std::min(x0, x); x1 = std::max(x1, x); y0 = std::min(y0, y); y1 = std::max(y1, y);
      }
  const double bw = x1 - x0 + 1, bh = y1 - y0 + 1;
  std::vector<int> tile(S * S);
  for (int r = 0; r < S; ++r)
    for (int c = 0; c < S; ++c) {
      const double cx0 = c * bw / S, cx1 = (c + 1) * bw / S, cy0 = r * bh / S, cy1 = (r + 1) * bh / S;
      double covered = 0;
      for (int y = static_cast<int>(std::floor(cy0)); y < std::ceil(cy1); ++y)
        for (int x = static_cast<int>(std::floor(cx0)); x < std::ceil(cx1); ++x) {
          const double ox = std::min<double>(x + 1, cx1) - std::max<double>(x, cx0);
          const double oy = std::min<double>(y + 1, cy1) - std::max<double>(y, cy0);
          if (ox > 0 && oy > 0 && mask.pixels[static_cast<size_t>((y0 + y) * mask.width + x0 + x)] >= threshold)
            covered += ox * oy;
        }
      const double fraction = covered / ((cx1 - cx0) * (cy1 - cy0));
      tile[static_cast<size_t>(r * S + c)] = std::abs(fraction - 0.5) < 1e-9 ? -1 : fraction > 0.5 ? 1 : 0;
    }
  return tile;
}

}  // namespace

TEST_SUITE("firmware.preprocess") {
  TEST_CASE("a filled rectangle fills the whole tile, wherever it is and whatever its size") {
    for (auto [x0, y0, x1, y1] : {std::array<int, 4>{10, 20, 19, 25}, {0, 0, 639, 100}, {300, 200, 300, 200},
                                 {5, 5, 600, 470}}) {
      Mask mask = test::blank_mask(640, 480);
      test::fill_rect(mask, x0, y0, x1, y1);
      uint8_t tile[kTileBits];
      PixelBox box;
      REQUIRE(preprocess_tile(mask.view(), 1, tile, &box).ok());
      CHECK(box.x0 == x0); CHECK(box.y0 == y0); CHECK(box.x1 == x1); CHECK(box.y1 == y1);
      CHECK(std::count(tile, tile + kTileBits, 1) == kTileBits);
    }
  }

  TEST_CASE("an L shape at twice the tile size gives the known tile") {
    // Box 120 × 120 at (10, 10): left half filled, plus the bottom 12 rows: each cell is 2 × 2 px.
    Mask mask = test::blank_mask(200, 160);
    test::fill_rect(mask, 10, 10, 69, 129);
    test::fill_rect(mask, 10, 118, 129, 129);
    uint8_t tile[kTileBits];
    REQUIRE(preprocess_tile(mask.view(), 1, tile).ok());
    for (int r = 0; r < S; ++r)
      for (int c = 0; c < S; ++c) CHECK(tile[r * S + c] == ((c < 30 || r >= 54) ? 1 : 0));
  }

  TEST_CASE("the area average sets a cell at exactly one half and clears it below") {
    // 120 × 120 boxes at (10, 10) in a larger frame (a box filling the frame would be refused).
    Mask half = test::blank_mask(200, 160);     // every other column: 2 of 4 pixels per cell
    Mask quarter = test::blank_mask(200, 160);  // odd rows and columns: 1 of 4, plus the box corner
    auto at = [](Mask& m, int x, int y) -> uint8_t& { return m.pixels[static_cast<size_t>((10 + y) * 200 + 10 + x)]; };
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 120; ++x) {
        if (x % 2 == 0) at(half, x, y) = 1;
        if (x % 2 == 1 && y % 2 == 1) at(quarter, x, y) = 1;
      }
    at(quarter, 0, 0) = 1;
    at(half, 119, 119) = 1;  // extend the box to the full 120 columns
    uint8_t tile[kTileBits];
    REQUIRE(preprocess_tile(half.view(), 1, tile).ok());
    CHECK(std::count(tile, tile + kTileBits, 1) == kTileBits);
    REQUIRE(preprocess_tile(quarter.view(), 1, tile).ok());
    CHECK(tile[0] == 1);
    CHECK(std::count(tile, tile + kTileBits, 1) == 1);
  }

  TEST_CASE("the integer area resize equals a double-precision reference on random shapes, down and up") {
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> u(0, 1);
    for (int trial = 0; trial < 40; ++trial) {
      Mask mask = test::blank_mask(320, 240);
      const double size = trial % 4 == 0 ? 8 + 40 * u(rng) : 60 + 180 * u(rng);  // some boxes below S
      for (int e = 0; e < 3; ++e)
        test::fill_ellipse(mask, 160 + 40 * (u(rng) - 0.5), 120 + 40 * (u(rng) - 0.5), size * (0.2 + u(rng)) / 2,
                           size * (0.2 + u(rng)) / 2, static_cast<uint8_t>(1 + trial));
      const uint8_t threshold = static_cast<uint8_t>(1 + trial / 2);
      uint8_t tile[kTileBits];
      REQUIRE(preprocess_tile(mask.view(), threshold, tile).ok());
      const std::vector<int> ref = reference_tile(mask, threshold);
      int compared = 0;
      for (int i = 0; i < kTileBits; ++i)
        if (ref[static_cast<size_t>(i)] >= 0) {
          ++compared;
          CHECK(tile[i] == ref[static_cast<size_t>(i)]);
        }
      CHECK(compared > kTileBits / 2);
    }
  }

  TEST_CASE("an empty frame and a frame-filling silhouette give statuses, not tiles") {
    Mask mask = test::blank_mask(64, 48);
    uint8_t tile[kTileBits];
    CHECK(preprocess_tile(mask.view(), 1, tile).code == StatusCode::kEmptySilhouette);
    test::fill_rect(mask, 0, 0, 63, 47, 100);
    CHECK(preprocess_tile(mask.view(), 101, tile).code == StatusCode::kEmptySilhouette);  // below threshold
    CHECK(preprocess_tile(mask.view(), 1, tile).code == StatusCode::kFullSilhouette);
    // Touching three borders (e.g. feet cut off) is still a silhouette.
    Mask three = test::blank_mask(64, 48);
    test::fill_rect(three, 0, 0, 63, 40);
    CHECK(preprocess_tile(three.view(), 1, tile).ok());
    // Two corner pixels span the frame: that is frame-filling by its box.
    Mask corners = test::blank_mask(64, 48);
    corners.pixels[0] = corners.pixels.back() = 1;
    CHECK(preprocess_tile(corners.view(), 1, tile).code == StatusCode::kFullSilhouette);
  }

  TEST_CASE("with the dense-box clean-up specks off the person neither move nor stretch the crop, and a limb 3 px wide still reaches it") {
    // Given a body with a 3 px wide arm, and the same body with specks all over the frame
    Mask body = test::blank_mask(320, 240);
    test::fill_rect(body, 140, 60, 180, 200);
    test::fill_rect(body, 181, 100, 260, 102);  // the arm: 3 px wide, to x = 260
    Mask speckled = body;
    const auto cross = [&](int32_t x, int32_t y) {  // a speck: a 1 px radius disc, 5 pixels
      for (const auto& [dx, dy] : {std::pair{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}})
        if (x + dx >= 0 && x + dx < 320 && y + dy >= 0 && y + dy < 240)
          speckled.pixels[static_cast<size_t>((y + dy) * 320 + x + dx)] = 255;
    };
    cross(10, 10), cross(300, 230), cross(0, 120), cross(319, 0), cross(160, 239), cross(60, 30);
    speckled.pixels[static_cast<size_t>(5 * 320 + 200)] = 255;  // and a lone pixel
    uint8_t clean_tile[kTileBits], tile[kTileBits], plain_tile[kTileBits];
    PixelBox clean_box, box, plain_box;
    // When both are preprocessed with the clean-up
    REQUIRE(preprocess_tile(body.view(), 1, clean_tile, &clean_box, nullptr, MaskCleanup::kDenseBox).ok());
    REQUIRE(preprocess_tile(speckled.view(), 1, tile, &box, nullptr, MaskCleanup::kDenseBox).ok());
    // Then the crop is the body's own box, arm included, and so is the tile
    REQUIRE(preprocess_tile(body.view(), 1, plain_tile, &plain_box).ok());
    CHECK(clean_box.x0 == 140);
    CHECK(clean_box.x1 == 260);
    CHECK(clean_box.y0 == 60);
    CHECK(clean_box.y1 == 200);
    CHECK(std::equal(clean_tile, clean_tile + kTileBits, plain_tile));
    CHECK(box.x0 == clean_box.x0);
    CHECK(box.x1 == clean_box.x1);
    CHECK(box.y0 == clean_box.y0);
    CHECK(box.y1 == clean_box.y1);
    CHECK(std::equal(tile, tile + kTileBits, clean_tile));
    // Without it the specks stretch the crop to the whole frame
    CHECK(preprocess_tile(speckled.view(), 1, tile).code == StatusCode::kFullSilhouette);
    // A 2 px wide arm reaches it less its last pixel, a 1 px line not at all; a fixed crop is cut
    // where it is, clean-up or not
    Mask thin = body;
    test::fill_rect(thin, 100, 150, 139, 151);  // to x = 100
    REQUIRE(preprocess_tile(thin.view(), 1, tile, &box, nullptr, MaskCleanup::kDenseBox).ok());
    CHECK(box.x0 == 101);
    Mask line = test::blank_mask(64, 48);
    test::fill_rect(line, 5, 20, 60, 20);
    CHECK(preprocess_tile(line.view(), 1, tile, nullptr, nullptr, MaskCleanup::kDenseBox).code ==
          StatusCode::kEmptySilhouette);
    const PixelBox crop{0, 0, 199, 199};
    REQUIRE(preprocess_tile(speckled.view(), 1, plain_tile, nullptr, &crop).ok());
    REQUIRE(preprocess_tile(speckled.view(), 1, tile, nullptr, &crop, MaskCleanup::kDenseBox).ok());
    CHECK(std::equal(tile, tile + kTileBits, plain_tile));
    // An unknown clean-up is refused, naming it
    const Status st = preprocess_tile(body.view(), 1, tile, nullptr, nullptr, static_cast<MaskCleanup>(7));
    CHECK(st.code == StatusCode::kBadValue);
    CHECK(std::string(st.field) == "mask_cleanup");
    CHECK(std::string(mask_cleanup_name(7)) == "unknown");
  }

  TEST_CASE("preprocess_frames names the failing camera") {
    Mask good = test::blank_mask(64, 48);
    test::fill_rect(good, 10, 10, 30, 40);
    const Mask empty = test::blank_mask(64, 48);
    const FrameView frames[3] = {good.view(), good.view(), empty.view()};
    uint64_t packed[kMaxWordsPerImage];
    const Status st = preprocess_frames(frames, 3, 1, packed);
    CHECK(st.code == StatusCode::kEmptySilhouette);
    CHECK(st.value == 2);
    char msg[128];
    CHECK(std::string(st.format(msg, sizeof msg)) == "silhouette: camera 2 has an empty silhouette");
  }

  TEST_CASE("bad frame views are rejected with the field, value and limit") {
    Mask mask = test::blank_mask(64, 48);
    uint8_t tile[kTileBits];
    FrameView v = mask.view();
    v.stride = 10;
    Status st = preprocess_tile(v, 1, tile);
    CHECK(st.code == StatusCode::kBelowMinimum);
    CHECK(std::string(st.field) == "frame.stride");
    v = mask.view();
    v.width = kMaxFrameWidth + 1;
    v.stride = v.width;
    st = preprocess_tile(v, 1, tile);
    CHECK(st.code == StatusCode::kFrameTooLarge);
    CHECK(st.limit == kMaxFrameWidth);
    v = mask.view();
    v.pixels = nullptr;
    CHECK(preprocess_tile(v, 1, tile).code == StatusCode::kInvalidArgument);
    CHECK(preprocess_tile(mask.view(), 0, tile).code == StatusCode::kBelowMinimum);
    uint64_t packed[kMaxWordsPerImage];
    const FrameView frames[1] = {mask.view()};
    CHECK(preprocess_frames(frames, kMaxCameras + 1, 1, packed).code == StatusCode::kAboveCapacity);
    FrameView two[2] = {mask.view(), mask.view()};
    test::fill_rect(mask, 5, 5, 20, 20);
    two[1].width = kMaxFrameWidth + 1;
    two[1].stride = two[1].width;
    st = preprocess_frames(two, 2, 1, packed);
    char msg[128];
    CHECK(std::string(st.format(msg, sizeof msg)) ==
          "frame[1].width = " + std::to_string(kMaxFrameWidth + 1) + " is above the frame capacity " +
              std::to_string(kMaxFrameWidth));
  }

  TEST_CASE("a fixed crop gives the tile of that rectangle, whatever lies outside it") {
    // A silhouette touching all four sides of the crop, and clutter outside it.
    const PixelBox crop{100, 50, 339, 289};  // 240 × 240: 4 × 4 px per cell
    Mask inside = test::blank_mask(640, 480);
    test::fill_ellipse(inside, 220, 170, 120, 120);  // touches x 100 / 339 and y 50 / 289
    test::fill_rect(inside, 100, 280, 200, 289);
    Mask cluttered = inside;
    test::fill_rect(cluttered, 400, 300, 600, 470);
    test::fill_rect(cluttered, 0, 0, 20, 20);
    uint8_t own_box[kTileBits], fixed[kTileBits];
    PixelBox box, fixed_box;
    REQUIRE(preprocess_tile(inside.view(), 1, own_box, &box).ok());
    REQUIRE(box.x0 == crop.x0);
    REQUIRE(box.y0 == crop.y0);
    REQUIRE(box.x1 == crop.x1);
    REQUIRE(box.y1 == crop.y1);
    REQUIRE(preprocess_tile(cluttered.view(), 1, fixed, &fixed_box, &crop).ok());
    CHECK(std::equal(own_box, own_box + kTileBits, fixed));
    CHECK(fixed_box.x0 == crop.x0);
    CHECK(fixed_box.y1 == crop.y1);
    // Without the crop the clutter moves the box, and the tile differs.
    uint8_t unfixed[kTileBits];
    REQUIRE(preprocess_tile(cluttered.view(), 1, unfixed).ok());
    CHECK_FALSE(std::equal(own_box, own_box + kTileBits, unfixed));
  }

  TEST_CASE("a fixed crop does not stretch a small silhouette: a known tile") {
    // Crop 120 × 120 at (0, 0): 2 × 2 px per cell. A 40 × 40 square at (40, 20) fills cells
    // columns 20..39, rows 10..29, and a rectangle outside the crop changes nothing.
    Mask mask = test::blank_mask(200, 160);
    test::fill_rect(mask, 40, 20, 79, 59);
    test::fill_rect(mask, 150, 100, 190, 150);
    const PixelBox crop{0, 0, 119, 119};
    uint8_t tile[kTileBits];
    REQUIRE(preprocess_tile(mask.view(), 1, tile, nullptr, &crop).ok());
    for (int r = 0; r < S; ++r)
      for (int c = 0; c < S; ++c) CHECK(tile[r * S + c] == ((c >= 20 && c < 40 && r >= 10 && r < 30) ? 1 : 0));
  }

  TEST_CASE("a fixed crop outside the frame is a bad value naming its edge, an empty or a full one a status") {
    Mask mask = test::blank_mask(64, 48);
    test::fill_rect(mask, 10, 10, 30, 40);
    uint8_t tile[kTileBits];
    struct Case { PixelBox crop; const char* field; int64_t value; int64_t limit; };
    const Case cases[] = {
        {{-1, 0, 20, 20}, "crop.x0", -1, 0},
        {{0, -3, 20, 20}, "crop.y0", -3, 0},
        {{0, 0, 64, 20}, "crop.x1", 64, 63},
        {{0, 0, 20, 48}, "crop.y1", 48, 47},
        {{20, 0, 19, 20}, "crop.x1", 19, 63},
        {{0, 20, 20, 19}, "crop.y1", 19, 47},
    };
    for (const Case& c : cases) {
      CAPTURE(std::string(c.field));
      CAPTURE(c.value);
      const Status st = preprocess_tile(mask.view(), 1, tile, nullptr, &c.crop);
      CHECK(st.code == StatusCode::kBadValue);
      CHECK(std::string(st.field) == c.field);
      CHECK(st.value == c.value);
      CHECK(st.limit == c.limit);
    }
    const PixelBox whole{0, 0, 63, 47};
    CHECK(preprocess_tile(mask.view(), 1, tile, nullptr, &whole).ok());
    const PixelBox beside{40, 0, 63, 47};  // no person pixel inside
    CHECK(preprocess_tile(mask.view(), 1, tile, nullptr, &beside).code == StatusCode::kEmptySilhouette);
    const PixelBox within{12, 12, 28, 38};  // all person
    CHECK(preprocess_tile(mask.view(), 1, tile, nullptr, &within).code == StatusCode::kFullSilhouette);
    const PixelBox pixel{10, 10, 10, 10};  // one person pixel, scaled to the whole tile
    CHECK(preprocess_tile(mask.view(), 1, tile, nullptr, &pixel).code == StatusCode::kFullSilhouette);
  }

  TEST_CASE("preprocess_frames applies each camera's own fixed crop and names the failing camera") {
    Mask a = test::blank_mask(200, 100);
    test::fill_rect(a, 20, 20, 60, 70);
    Mask b = test::blank_mask(240, 120);
    test::fill_ellipse(b, 150, 60, 40, 30);
    const PixelBox crops[2] = {{0, 0, 119, 99}, {100, 10, 219, 109}};
    const FrameView frames[2] = {a.view(), b.view()};
    uint64_t packed[kMaxWordsPerImage], expected[kMaxWordsPerImage];
    REQUIRE(preprocess_frames(frames, 2, 1, packed, crops).ok());
    uint8_t t0[kTileBits], t1[kTileBits];
    REQUIRE(preprocess_tile(frames[0], 1, t0, nullptr, &crops[0]).ok());
    REQUIRE(preprocess_tile(frames[1], 1, t1, nullptr, &crops[1]).ok());
    const uint8_t* tiles[2] = {t0, t1};
    pack_tiles(tiles, 2, expected);
    CHECK(std::equal(packed, packed + words_per_image(2), expected));
    // Each camera's crop is its own: camera 0's crop on camera 1 gives another image.
    const PixelBox swapped[2] = {crops[0], crops[0]};
    REQUIRE(preprocess_frames(frames, 2, 1, expected, swapped).ok());
    CHECK_FALSE(std::equal(packed, packed + words_per_image(2), expected));
    // Camera 1's crop beside its silhouette; then outside its frame.
    const PixelBox empty_second[2] = {crops[0], {0, 0, 50, 50}};
    Status st = preprocess_frames(frames, 2, 1, packed, empty_second);
    CHECK(st.code == StatusCode::kEmptySilhouette);
    CHECK(st.value == 1);
    const PixelBox outside_second[2] = {crops[0], {100, 10, 240, 109}};
    st = preprocess_frames(frames, 2, 1, packed, outside_second);
    CHECK(st.code == StatusCode::kBadValue);
    CHECK(std::string(st.field) == "crop.x1");
    CHECK(st.limit == 239);
  }

  TEST_CASE("tiles are packed side by side, row-major over the strip, LSB first, with zero pad bits") {
    uint8_t t0[kTileBits] = {}, t1[kTileBits] = {};
    t0[1 * S + 2] = 1;   // row 1, column 2 of camera 0 → bit 1·120 + 2
    t1[0 * S + 59] = 1;  // row 0, column 59 of camera 1 → bit 60 + 59
    t1[59 * S + 59] = 1; // the last bit of the strip → 7199
    const uint8_t* tiles[2] = {t0, t1};
    uint64_t packed[kMaxWordsPerImage];
    std::fill(packed, packed + kMaxWordsPerImage, ~uint64_t(0));
    pack_tiles(tiles, 2, packed);
    std::vector<int> set;
    for (int b = 0; b < words_per_image(2) * 64; ++b)
      if ((packed[b / 64] >> (b % 64)) & 1u) set.push_back(b);
    CHECK(set == std::vector<int>{119, 122, 7199});
  }

  TEST_CASE("pack_tiles with a bit order puts tile bit b at bit_order[b], and preprocess_frames passes it through") {
    // Random tiles, a random permutation: the reordered packing is the identity packing with
    // each bit moved by hand; the pad bits stay zero.
    const int m = 3, bits = m * kTileBits, words = words_per_image(m);
    std::mt19937_64 rng(77);
    std::vector<std::vector<uint8_t>> t(m, std::vector<uint8_t>(kTileBits));
    for (auto& tile : t)
      for (auto& v : tile) v = static_cast<uint8_t>(rng() & 1u);
    const uint8_t* tiles[m] = {t[0].data(), t[1].data(), t[2].data()};
    std::vector<uint16_t> order(static_cast<size_t>(bits));
    for (int b = 0; b < bits; ++b) order[static_cast<size_t>(b)] = static_cast<uint16_t>(b);
    std::shuffle(order.begin(), order.end(), rng);
    uint64_t identity[kMaxWordsPerImage], reordered[kMaxWordsPerImage], expected[kMaxWordsPerImage] = {};
    pack_tiles(tiles, m, identity);
    std::fill(reordered, reordered + kMaxWordsPerImage, ~uint64_t(0));
    pack_tiles(tiles, m, reordered, order.data());
    for (int b = 0; b < bits; ++b)
      if ((identity[b / 64] >> (b % 64)) & 1u) {
        const int at = order[static_cast<size_t>(b)];
        expected[at / 64] |= uint64_t(1) << (at % 64);
      }
    CHECK(std::equal(reordered, reordered + words, expected));
    // The same bits, only moved: the popcount is kept.
    int ones_identity = 0, ones_reordered = 0;
    for (int w = 0; w < words; ++w) {
      ones_identity += __builtin_popcountll(identity[w]);
      ones_reordered += __builtin_popcountll(reordered[w]);
    }
    CHECK(ones_identity == ones_reordered);
    CHECK(ones_identity > bits / 4);
    // A single known bit: tile bit (r·m + cam)·S + c of camera 1, row 2, column 5 → order[that].
    std::vector<uint8_t> z0(kTileBits, 0), z1(kTileBits, 0), z2(kTileBits, 0);
    z1[2 * S + 5] = 1;
    const uint8_t* one[m] = {z0.data(), z1.data(), z2.data()};
    pack_tiles(one, m, reordered, order.data());
    const int tile_bit = (2 * m + 1) * S + 5;
    std::vector<int> set;
    for (int b = 0; b < words * 64; ++b)
      if ((reordered[b / 64] >> (b % 64)) & 1u) set.push_back(b);
    CHECK(set == std::vector<int>{order[static_cast<size_t>(tile_bit)]});
    // The identity order is the tile order.
    for (int b = 0; b < bits; ++b) order[static_cast<size_t>(b)] = static_cast<uint16_t>(b);
    pack_tiles(tiles, m, reordered, order.data());
    CHECK(std::equal(reordered, reordered + words, identity));

    // preprocess_frames: the frames' tiles, packed through the order (with and without crops).
    Mask a = test::blank_mask(200, 100);
    test::fill_rect(a, 20, 20, 60, 70);
    Mask b2 = test::blank_mask(240, 120);
    test::fill_ellipse(b2, 150, 60, 40, 30);
    const FrameView frames[2] = {a.view(), b2.view()};
    const PixelBox crops[2] = {{0, 0, 119, 99}, {100, 10, 219, 109}};
    std::vector<uint16_t> order2(static_cast<size_t>(2 * kTileBits));
    for (size_t i = 0; i < order2.size(); ++i) order2[i] = static_cast<uint16_t>(i);
    std::shuffle(order2.begin(), order2.end(), rng);
    for (const PixelBox* c : {static_cast<const PixelBox*>(nullptr), crops}) {
      uint8_t t0[kTileBits], t1[kTileBits];
      REQUIRE(preprocess_tile(frames[0], 1, t0, nullptr, c != nullptr ? &c[0] : nullptr).ok());
      REQUIRE(preprocess_tile(frames[1], 1, t1, nullptr, c != nullptr ? &c[1] : nullptr).ok());
      const uint8_t* two[2] = {t0, t1};
      uint64_t want[kMaxWordsPerImage], got[kMaxWordsPerImage], plain[kMaxWordsPerImage];
      pack_tiles(two, 2, want, order2.data());
      REQUIRE(preprocess_frames(frames, 2, 1, got, c, order2.data()).ok());
      CHECK(std::equal(got, got + words_per_image(2), want));
      REQUIRE(preprocess_frames(frames, 2, 1, plain, c).ok());
      CHECK_FALSE(std::equal(got, got + words_per_image(2), plain));  // the order was applied
    }
  }
}
