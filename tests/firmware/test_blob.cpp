#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include "blob_writer.h"
#include "mocap/blob.h"
#include "synthetic_model.h"

using namespace mocap;

namespace {

// n = 41 leaves zero padding after packed_images (41 · 904 bytes is not a multiple of 64).
const std::vector<uint8_t>& good_blob() {
  static const std::vector<uint8_t> blob = write_blob(test::bar_model(41, 0.1, 1.5));
  return blob;
}

template <typename T>
void put(std::vector<uint8_t>& blob, size_t offset, T value) {
  std::memcpy(blob.data() + offset, &value, sizeof(T));
}
template <typename T>
T get(const std::vector<uint8_t>& blob, size_t offset) {
  T v;
  std::memcpy(&v, blob.data() + offset, sizeof(T));
  return v;
}

void fix_header_crc(std::vector<uint8_t>& blob) {
  put<uint32_t>(blob, offsetof(BlobHeader, header_crc32), blob_header_crc32(blob.data()));
}

Status open(const std::vector<uint8_t>& blob) {
  BlobView view;
  return open_blob(blob.data(), blob.size(), view);
}

std::string message(const Status& st) {
  char buf[256];
  return st.format(buf, sizeof buf);
}

constexpr size_t section_at(int i, size_t member) {
  return offsetof(BlobHeader, sections) + static_cast<size_t>(i) * sizeof(BlobSectionEntry) + member;
}

struct HeaderCorruption {
  const char* what;
  size_t offset;
  int width;       // bytes of the value written: 1, 4 or 8 (8 = the double reg when is_double)
  double value;
  bool is_double;
  StatusCode code;
  const char* field;
};

}  // namespace

TEST_SUITE("firmware.blob") {
  TEST_CASE("a written blob reads back field for field") {
    const BlobContents c = test::bar_model(41, 0.1, 1.5);
    const std::vector<uint8_t> blob = write_blob(c);
    CHECK(blob.size() % kBlobAlignment == 0);
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    CHECK(view.model.n == 41);
    CHECK(view.model.m == 2);
    CHECK(view.model.words_per_image == words_per_image(2));
    CHECK(view.model.d == 2);
    CHECK(view.model.pose_dim == 6);
    CHECK(view.model.k == c.k);
    CHECK(view.model.k_out == c.k_out);
    CHECK(view.model.reg == doctest::Approx(1e-3));
    CHECK(view.model.pose_encoding == kPoseEncodingRot6d);
    CHECK(std::memcmp(view.model.packed_images, c.packed_images.data(), c.packed_images.size() * 8) == 0);
    CHECK(std::memcmp(view.model.kernel_weights, c.kernel_weights.data(), c.kernel_weights.size() * 4) == 0);
    CHECK(std::memcmp(view.model.training_embedding, c.training_embedding.data(), c.training_embedding.size() * 4) == 0);
    CHECK(std::memcmp(view.model.training_poses, c.training_poses.data(), c.training_poses.size() * 4) == 0);
    CHECK(std::string(view.cameras[1].name) == "cam_1");
    CHECK(view.cameras[1].camera_from_world[11] == 3.2);
    CHECK(view.joint_count == 2);
    CHECK(std::string(view.joints[1].name) == "bar");
    CHECK(view.joints[1].active == 1);
    CHECK(view.eigenvalues[1] == 2e-6);
    CHECK(std::string(view.metadata->protocol) == "synthetic-bar");
    CHECK(view.metadata->seed == 42);
    CHECK(view.metadata->k_out_chosen == static_cast<uint32_t>(c.k_out));
    for (int i = 0; i < kBlobSectionCount; ++i) CHECK(view.header->sections[i].offset % kBlobAlignment == 0);
  }

  TEST_CASE("save_blob and MappedFile round-trip through a file, and a missing file names its path") {
    char dir_template[] = "/tmp/mocap_blob_test_XXXXXX";
    REQUIRE(mkdtemp(dir_template) != nullptr);
    const std::string path = std::string(dir_template) + "/model.blob";
    save_blob(path, test::bar_model(41, 0.1, 1.5));
    {
      MappedFile file;
      REQUIRE(file.open(path.c_str()).ok());
      REQUIRE(file.size() == good_blob().size());
      BlobView view;
      CHECK(open_blob(file.data(), file.size(), view).ok());
      CHECK(std::memcmp(file.data(), good_blob().data(), file.size()) == 0);
      MappedFile moved = std::move(file);
      CHECK(file.data() == nullptr);
      CHECK(moved.size() == good_blob().size());
    }
    MappedFile missing;
    const std::string nowhere = std::string(dir_template) + "/nowhere.blob";
    const Status st = missing.open(nowhere.c_str());
    CHECK(st.code == StatusCode::kIoError);
    CHECK(message(st) == nowhere + ": No such file or directory (errno 2)");
    std::remove(path.c_str());
    rmdir(dir_template);
  }

  TEST_CASE("every header field corrupted in turn is rejected with its own message") {
    const size_t n_at = offsetof(BlobHeader, n);
    const HeaderCorruption cases[] = {
        {"magic", 0, 1, 'X', false, StatusCode::kBadMagic, "magic"},
        {"newer version", offsetof(BlobHeader, format_version), 4, 7, false, StatusCode::kUnsupportedVersion, "format_version"},
        {"version 0", offsetof(BlobHeader, format_version), 4, 0, false, StatusCode::kBelowMinimum, "format_version"},
        {"header size", offsetof(BlobHeader, header_size), 4, 704, false, StatusCode::kSizeMismatch, "header_size"},
        {"total size too big", offsetof(BlobHeader, total_size), 8, -1, false, StatusCode::kTruncated, "total_size"},
        {"header crc", offsetof(BlobHeader, header_crc32), 4, 12345, false, StatusCode::kChecksumMismatch, "header_crc32"},
        {"payload crc", offsetof(BlobHeader, payload_crc32), 4, 12345, false, StatusCode::kChecksumMismatch, "payload_crc32"},
        {"n zero", n_at, 4, 0, false, StatusCode::kBelowMinimum, "n"},
        {"n above capacity", n_at, 4, kMaxN + 1, false, StatusCode::kAboveCapacity, "n"},
        {"n off by one", n_at, 4, 42, false, StatusCode::kSizeMismatch, "packed_images.size"},
        {"m zero", offsetof(BlobHeader, m), 4, 0, false, StatusCode::kBelowMinimum, "m"},
        {"m above capacity", offsetof(BlobHeader, m), 4, kMaxCameras + 1, false, StatusCode::kAboveCapacity, "m"},
        {"m inconsistent", offsetof(BlobHeader, m), 4, 3, false, StatusCode::kBadValue, "words_per_image"},
        {"tile side", offsetof(BlobHeader, tile_side), 4, 61, false, StatusCode::kBadValue, "tile_side"},
        {"words per image", offsetof(BlobHeader, words_per_image), 4, 114, false, StatusCode::kBadValue, "words_per_image"},
        {"d zero", offsetof(BlobHeader, d), 4, 0, false, StatusCode::kBelowMinimum, "d"},
        {"d above capacity", offsetof(BlobHeader, d), 4, kMaxDim + 1, false, StatusCode::kAboveCapacity, "d"},
        {"d inconsistent", offsetof(BlobHeader, d), 4, 3, false, StatusCode::kSizeMismatch, "kernel_weights.size"},
        {"pose dim zero", offsetof(BlobHeader, pose_dim), 4, 0, false, StatusCode::kBelowMinimum, "pose_dim"},
        {"pose dim above capacity", offsetof(BlobHeader, pose_dim), 4, kMaxPoseDim + 6, false, StatusCode::kAboveCapacity, "pose_dim"},
        {"pose dim not whole joints", offsetof(BlobHeader, pose_dim), 4, 7, false, StatusCode::kBadValue, "pose_dim"},
        {"pose dim inconsistent", offsetof(BlobHeader, pose_dim), 4, 12, false, StatusCode::kSizeMismatch, "training_poses.size"},
        {"k zero", offsetof(BlobHeader, k), 4, 0, false, StatusCode::kBelowMinimum, "k"},
        {"k above capacity", offsetof(BlobHeader, k), 4, kMaxK + 1, false, StatusCode::kAboveCapacity, "k"},
        {"k_out zero", offsetof(BlobHeader, k_out), 4, 0, false, StatusCode::kBelowMinimum, "k_out"},
        {"k_out above capacity", offsetof(BlobHeader, k_out), 4, kMaxKOut + 1, false, StatusCode::kAboveCapacity, "k_out"},
        {"k_out not the chosen one", offsetof(BlobHeader, k_out), 4, 5, false, StatusCode::kBadValue, "metadata.k_out_chosen"},
        {"reg NaN", offsetof(BlobHeader, reg), 8, std::numeric_limits<double>::quiet_NaN(), true, StatusCode::kBadValue, "reg (ppm)"},
        {"reg negative", offsetof(BlobHeader, reg), 8, -1e-3, true, StatusCode::kBadValue, "reg (ppm)"},
        {"pose encoding unknown", offsetof(BlobHeader, pose_encoding), 4, 9, false, StatusCode::kBadValue, "pose_encoding"},
        {"pose encoding other", offsetof(BlobHeader, pose_encoding), 4, kPoseEncodingUnitDirection, false, StatusCode::kSizeMismatch, "skeleton active joints"},
        {"section count", offsetof(BlobHeader, section_count), 4, 7, false, StatusCode::kBadValue, "section_count"},
        {"reserved", offsetof(BlobHeader, reserved) + 5, 1, 1, false, StatusCode::kNonzeroReserved, "reserved"},
        {"section id unknown", section_at(0, offsetof(BlobSectionEntry, id)), 4, 11, false, StatusCode::kBadValue, "section_table.id"},
        {"section id twice", section_at(1, offsetof(BlobSectionEntry, id)), 4, 1, false, StatusCode::kDuplicateSection, "section_table"},
        {"section entry reserved", section_at(3, offsetof(BlobSectionEntry, reserved)), 4, 1, false, StatusCode::kNonzeroReserved, "section_table"},
        {"section entry reserved2", section_at(3, offsetof(BlobSectionEntry, reserved2)), 4, 1, false, StatusCode::kNonzeroReserved, "section_table"},
        {"section offset misaligned", section_at(0, offsetof(BlobSectionEntry, offset)), 8, 648, false, StatusCode::kMisaligned, "packed_images.offset"},
        {"section offset overlapping", section_at(1, offsetof(BlobSectionEntry, offset)), 8, 640, false, StatusCode::kSectionOrder, "kernel_weights.offset"},
        {"section offset past the end", section_at(7, offsetof(BlobSectionEntry, offset)), 8, 1 << 30, false, StatusCode::kTruncated, "metadata.size"},
        {"section size", section_at(0, offsetof(BlobSectionEntry, size)), 8, 8, false, StatusCode::kSizeMismatch, "packed_images.size"},
        {"section crc", section_at(2, offsetof(BlobSectionEntry, crc32)), 4, 1, false, StatusCode::kChecksumMismatch, "training_embedding.crc32"},
        {"unused section entry", section_at(12, 0), 1, 1, false, StatusCode::kNonzeroReserved, "section_table"},
    };
    for (const HeaderCorruption& c : cases) {
      const std::string what = c.what;
      CAPTURE(what);
      std::vector<uint8_t> blob = good_blob();
      if (c.is_double) put<double>(blob, c.offset, c.value);
      else if (c.width == 1) put<uint8_t>(blob, c.offset, static_cast<uint8_t>(c.value));
      else if (c.width == 4) put<uint32_t>(blob, c.offset, static_cast<uint32_t>(static_cast<int64_t>(c.value)));
      else put<uint64_t>(blob, c.offset, c.value < 0 ? blob.size() + 64 : static_cast<uint64_t>(c.value));
      const bool is_crc_field = c.offset == offsetof(BlobHeader, header_crc32);
      if (!is_crc_field) {
        // Without a matching header CRC, fields after total_size are caught by the checksum…
        const Status raw = open(blob);
        CHECK_FALSE(raw.ok());
        if (c.offset > offsetof(BlobHeader, total_size) + 7) CHECK(std::string(raw.field) == "header_crc32");
        // …and with it, by their own check.
        fix_header_crc(blob);
      }
      const Status st = open(blob);
      CHECK(st.code == c.code);
      CHECK(std::string(st.field) == c.field);
      const std::string msg = message(st);
      CAPTURE(msg);
    }
  }

  TEST_CASE("messages name the field, the value and the limit") {
    std::vector<uint8_t> blob = good_blob();
    put<uint32_t>(blob, offsetof(BlobHeader, n), kMaxN + 1);
    fix_header_crc(blob);
    CHECK(message(open(blob)) == "n = " + std::to_string(kMaxN + 1) + " is above the limit " + std::to_string(kMaxN));
    blob = good_blob();
    put<uint32_t>(blob, offsetof(BlobHeader, format_version), 7);
    CHECK(message(open(blob)) == "format_version = 7 is newer than the newest supported 6");
    blob = good_blob();
    blob.resize(blob.size() - 64);
    CHECK(message(open(blob)) == "total_size: truncated, " + std::to_string(blob.size()) +
                                     " bytes available, " + std::to_string(blob.size() + 64) + " needed");
  }

  TEST_CASE("truncation at every section boundary is rejected as truncated") {
    const std::vector<uint8_t>& good = good_blob();
    BlobView view;
    REQUIRE(open_blob(good.data(), good.size(), view).ok());
    std::vector<size_t> cuts = {0, 4, 8, 11, 12, 100, sizeof(BlobHeader) - 1, sizeof(BlobHeader), good.size() - 1};
    for (int i = 0; i < kBlobSectionCount; ++i) {
      const BlobSectionEntry& e = view.header->sections[i];
      cuts.push_back(e.offset);
      cuts.push_back(e.offset + 1);
      cuts.push_back(e.offset + e.size - 1);
      cuts.push_back(e.offset + e.size);
    }
    for (size_t cut : cuts) {
      if (cut >= good.size()) continue;
      CAPTURE(cut);
      // An exact-size heap copy, so a read past the end is caught by ASan in the sanitiser build.
      const std::vector<uint8_t> part(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(cut));
      BlobView out;
      const uint8_t dummy alignas(8) = 0;
      const Status st = open_blob(part.empty() ? &dummy : part.data(), part.size(), out);
      CHECK(st.code == StatusCode::kTruncated);
      const std::string expected = cut < 8 ? "magic" : cut < 12 ? "format_version" : cut < sizeof(BlobHeader) ? "header" : "total_size";
      CHECK(std::string(st.field) == expected);
      CHECK(out.header == nullptr);
    }
  }

  TEST_CASE("random bit flips anywhere are all rejected") {
    std::mt19937_64 rng(2024);
    const std::vector<uint8_t>& good = good_blob();
    std::uniform_int_distribution<size_t> byte(0, good.size() - 1);
    int rejected = 0;
    const int flips = 3000;
    for (int i = 0; i < flips; ++i) {
      std::vector<uint8_t> blob = good;
      const size_t at = i < 640 ? static_cast<size_t>(i) : byte(rng);  // every header byte, then anywhere
      blob[at] ^= static_cast<uint8_t>(1u << (rng() % 8));
      if (!open(blob).ok()) ++rejected;
    }
    CHECK(rejected == flips);
  }

  TEST_CASE("content errors are named even in a blob with valid checksums") {
    BlobView good_view;
    REQUIRE(open_blob(good_blob().data(), good_blob().size(), good_view).ok());
    const auto offset_of = [&](BlobSectionId id) {
      for (int i = 0; i < kBlobSectionCount; ++i)
        if (good_view.header->sections[i].id == static_cast<uint32_t>(id)) return good_view.header->sections[i];
      return BlobSectionEntry{};
    };
    struct Case {
      const char* what;
      void (*corrupt)(std::vector<uint8_t>&, const BlobSectionEntry&);
      BlobSectionId section;
      StatusCode code;
      const char* field;
      int64_t value;
    };
    const Case cases[] = {
        {"NaN kernel weight", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) { put<float>(b, e.offset + 12, NAN); },
         BlobSectionId::kKernelWeights, StatusCode::kNotFinite, "kernel_weights", 3},
        {"infinite embedding", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) { put<float>(b, e.offset, INFINITY); },
         BlobSectionId::kTrainingEmbedding, StatusCode::kNotFinite, "training_embedding", 0},
        {"NaN pose", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) { put<float>(b, e.offset + 4 * 7, NAN); },
         BlobSectionId::kTrainingPoses, StatusCode::kNotFinite, "training_poses", 7},
        {"pad bit set", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) {
           b[e.offset + (5 * 113 + 112) * 8 + 7] |= 0x80; },
         BlobSectionId::kPackedImages, StatusCode::kBadValue, "packed_images pad bits (sample)", 5},
        {"camera name unterminated", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) {
           std::memset(b.data() + e.offset + sizeof(BlobCamera), 'a', 32); },
         BlobSectionId::kRig, StatusCode::kBadValue, "rig.name (camera)", 1},
        {"camera too wide", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) {
           put<uint32_t>(b, e.offset + offsetof(BlobCamera, width_px), kMaxFrameWidth + 1); },
         BlobSectionId::kRig, StatusCode::kFrameTooLarge, "rig.width_px", kMaxFrameWidth + 1},
        {"joint parent after it", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) {
           put<int32_t>(b, e.offset + sizeof(BlobJoint) + offsetof(BlobJoint, parent), 1); },
         BlobSectionId::kSkeleton, StatusCode::kBadValue, "skeleton.parent", 1},
        {"no active joint", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) {
           put<uint32_t>(b, e.offset + sizeof(BlobJoint) + offsetof(BlobJoint, active), 0); },
         BlobSectionId::kSkeleton, StatusCode::kSizeMismatch, "skeleton active joints", 0},
        {"padding after the skeleton", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) { b[e.offset + e.size] = 1; },
         BlobSectionId::kSkeleton, StatusCode::kNonzeroReserved, "padding", -1},
        {"NaN eigenvalue", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) { put<double>(b, e.offset + 8, NAN); },
         BlobSectionId::kEigenvalues, StatusCode::kNotFinite, "eigenvalues", 1},
        {"metadata reserved", [](std::vector<uint8_t>& b, const BlobSectionEntry& e) { b[e.offset + 127] = 1; },
         BlobSectionId::kMetadata, StatusCode::kNonzeroReserved, "metadata.reserved", -1},
    };
    for (const Case& c : cases) {
      const std::string what = c.what;
      CAPTURE(what);
      std::vector<uint8_t> blob = good_blob();
      c.corrupt(blob, offset_of(c.section));
      reseal_blob(blob);
      const Status st = open(blob);
      CHECK(st.code == c.code);
      CHECK(std::string(st.field) == c.field);
      if (c.value >= 0) CHECK(st.value == c.value);
    }
  }

  TEST_CASE("a misaligned buffer, trailing bytes and a null pointer are rejected") {
    std::vector<uint64_t> storage(good_blob().size() / 8 + 2);
    auto* bytes = reinterpret_cast<uint8_t*>(storage.data()) + 4;
    std::memcpy(bytes, good_blob().data(), good_blob().size());
    BlobView view;
    CHECK(open_blob(bytes, good_blob().size(), view).code == StatusCode::kMisaligned);
    std::vector<uint8_t> longer = good_blob();
    longer.resize(longer.size() + 64, 0);
    const Status st = open(longer);
    CHECK(st.code == StatusCode::kSizeMismatch);
    CHECK(std::string(st.field) == "total_size");
    CHECK(open_blob(nullptr, 100, view).code == StatusCode::kInvalidArgument);
  }

  TEST_CASE("the writer refuses inconsistent contents with the field named") {
    BlobContents c = test::bar_model(20, 0.1, 1.5);
    c.kernel_weights.pop_back();
    CHECK_THROWS_WITH_AS(write_blob(c), "blob field kernel_weights: 39 elements, expected 40", BlobWriteError);
    c = test::bar_model(20, 0.1, 1.5);
    c.k = kMaxK + 1;
    CHECK_THROWS_AS(write_blob(c), BlobWriteError);
    CHECK_THROWS_AS(make_blob_metadata(std::string(40, 'x'), "v", 1, 1.0), BlobWriteError);
  }
}

namespace {

// A version-2 blob with parts and fixed crops: the two-bar model (2 active joints, 2 parts).
const std::vector<uint8_t>& parts_blob() {
  static const std::vector<uint8_t> blob = write_blob(test::two_bar_model(30, 0.1, 1.5, 9));
  return blob;
}

const BlobSectionEntry& section_of(const std::vector<uint8_t>& blob, BlobSectionId id) {
  const auto* h = reinterpret_cast<const BlobHeader*>(blob.data());
  for (uint32_t i = 0; i < h->section_count; ++i)
    if (h->sections[i].id == static_cast<uint32_t>(id)) return h->sections[i];
  FAIL("no section " << static_cast<uint32_t>(id));
  return h->sections[0];
}

size_t camera_crop_at(const std::vector<uint8_t>& blob, int camera, int i) {
  return section_of(blob, BlobSectionId::kRig).offset + static_cast<size_t>(camera) * sizeof(BlobCamera) +
         offsetof(BlobCamera, crop) + static_cast<size_t>(i) * sizeof(uint16_t);
}

size_t part_at(const std::vector<uint8_t>& blob, int part, size_t member) {
  return section_of(blob, BlobSectionId::kParts).offset + static_cast<size_t>(part) * sizeof(BlobPart) + member;
}

// Byte offset of word w of part `part`'s mask (2 parts, words_per_image(2) words each).
size_t mask_word_at(const std::vector<uint8_t>& blob, int part, int w) {
  return section_of(blob, BlobSectionId::kParts).offset + 2 * sizeof(BlobPart) +
         (static_cast<size_t>(part) * words_per_image(2) + static_cast<size_t>(w)) * sizeof(uint64_t);
}

// Byte offset of entry b of the bit order, after the 2 parts' masks.
size_t bit_order_at(const std::vector<uint8_t>& blob, int b) {
  return mask_word_at(blob, 2, 0) + static_cast<size_t>(b) * sizeof(uint16_t);
}

// good_blob() as version 3: 9 sections, the (empty) root entry zeroed, resealed.
std::vector<uint8_t> version3_blob() {
  std::vector<uint8_t> blob = good_blob();
  REQUIRE(section_of(blob, BlobSectionId::kRoot).size == 0);
  put<uint32_t>(blob, offsetof(BlobHeader, format_version), 3);
  put<uint32_t>(blob, offsetof(BlobHeader, section_count), 9);
  std::memset(blob.data() + section_at(9, 0), 0, sizeof(BlobSectionEntry));
  reseal_blob(blob);
  return blob;
}

// good_blob() as version 1: 8 sections, the (empty) parts and root entries zeroed, resealed.
std::vector<uint8_t> version1_blob() {
  std::vector<uint8_t> blob = version3_blob();
  REQUIRE(section_of(blob, BlobSectionId::kParts).size == 0);
  put<uint32_t>(blob, offsetof(BlobHeader, format_version), 1);
  put<uint32_t>(blob, offsetof(BlobHeader, section_count), 8);
  std::memset(blob.data() + section_at(8, 0), 0, sizeof(BlobSectionEntry));
  reseal_blob(blob);
  return blob;
}

struct ContentCorruption {
  const char* what;
  bool with_parts;  // corrupt parts_blob() rather than good_blob()
  void (*corrupt)(std::vector<uint8_t>&);
  StatusCode code;
  const char* field;
};

}  // namespace

TEST_SUITE("firmware.blob.format2") {
  TEST_CASE("a version-2 blob with two parts and fixed crops reads back field for field") {
    const BlobContents c = test::two_bar_model(30, 0.1, 1.5, 9);
    const std::vector<uint8_t> blob = write_blob(c);
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    CHECK(view.header->format_version == kBlobFormatVersion);
    CHECK(view.header->section_count == 10);
    CHECK(view.header->part_count == 2);
    const ModelView& mv = view.model;
    REQUIRE(mv.part_count == 2);
    REQUIRE(mv.parts != nullptr);
    REQUIRE(mv.part_masks != nullptr);
    CHECK(mv.parts[0].first_joint == 0);
    CHECK(mv.parts[0].joint_count == 1);
    CHECK(mv.parts[1].first_joint == 1);
    CHECK(mv.parts[1].joint_count == 1);
    CHECK(std::memcmp(mv.part_masks, c.part_masks.data(), c.part_masks.size() * sizeof(uint64_t)) == 0);
    // The masks point into the blob, right after the records.
    CHECK(reinterpret_cast<const uint8_t*>(mv.part_masks) ==
          blob.data() + section_of(blob, BlobSectionId::kParts).offset + 2 * sizeof(BlobPart));
    // Half-open crops in the file, inclusive boxes in the view.
    CHECK(mv.fixed_crop);
    for (int cam = 0; cam < 2; ++cam) {
      CAPTURE(cam);
      CHECK(view.cameras[cam].crop[0] == test::kTwoBarCrops[cam][0]);
      CHECK(view.cameras[cam].crop[3] == test::kTwoBarCrops[cam][3]);
      CHECK(mv.crop[cam].x0 == test::kTwoBarCrops[cam][0]);
      CHECK(mv.crop[cam].y0 == test::kTwoBarCrops[cam][1]);
      CHECK(mv.crop[cam].x1 == test::kTwoBarCrops[cam][2] - 1);
      CHECK(mv.crop[cam].y1 == test::kTwoBarCrops[cam][3] - 1);
    }
    CHECK(mv.crop[1].x0 == 20);
    CHECK(mv.crop[1].y1 == 109);
    CHECK(view.metadata->default_method == 2);
    CHECK(view.joint_count == 3);
    CHECK(mv.pose_dim == 12);
  }

  TEST_CASE("a blob without parts has an empty parts section and no crop") {
    BlobView view;
    REQUIRE(open_blob(good_blob().data(), good_blob().size(), view).ok());
    CHECK(view.header->section_count == 10);
    CHECK(section_of(good_blob(), BlobSectionId::kParts).size == 0);
    CHECK(view.model.part_count == 0);
    CHECK(view.model.parts == nullptr);
    CHECK(view.model.part_masks == nullptr);
    CHECK_FALSE(view.model.fixed_crop);
    CHECK(view.metadata->default_method == 0);
  }

  TEST_CASE("a version-1 blob is still read, and one with version-2 fields set is rejected") {
    const std::vector<uint8_t> v1 = version1_blob();
    BlobView view;
    const Status st = open_blob(v1.data(), v1.size(), view);
    CHECK(message(st) == "ok");
    REQUIRE(st.ok());
    CHECK(view.header->format_version == 1);
    CHECK(view.model.part_count == 0);
    CHECK(view.model.parts == nullptr);
    CHECK_FALSE(view.model.fixed_crop);
    CHECK(view.model.n == 41);

    std::vector<uint8_t> blob = v1;  // a crop (version 2) in a version-1 rig
    put<uint16_t>(blob, camera_crop_at(blob, 1, 2), 100);
    reseal_blob(blob);
    Status bad = open(blob);
    CHECK(bad.code == StatusCode::kNonzeroReserved);
    CHECK(std::string(bad.field) == "rig.reserved");
    CHECK(bad.value == static_cast<int64_t>(camera_crop_at(blob, 1, 0)));

    blob = v1;  // a part count in a version-1 header
    put<uint32_t>(blob, offsetof(BlobHeader, part_count), 1);
    fix_header_crc(blob);
    bad = open(blob);
    CHECK(bad.code == StatusCode::kNonzeroReserved);
    CHECK(std::string(bad.field) == "reserved");

    blob = v1;  // a default method (version 2): a version-1 blob can only mean out-of-sample
    put<uint32_t>(blob, section_of(blob, BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, default_method), 1);
    reseal_blob(blob);
    bad = open(blob);
    CHECK(bad.code == StatusCode::kBadValue);
    CHECK(std::string(bad.field) == "metadata.default_method");
    CHECK(bad.limit == 0);

    blob = v1;  // a version-1 blob with 9 sections
    put<uint32_t>(blob, offsetof(BlobHeader, section_count), 9);
    fix_header_crc(blob);
    bad = open(blob);
    CHECK(bad.code == StatusCode::kBadValue);
    CHECK(std::string(bad.field) == "section_count");
    CHECK(bad.limit == 8);

    blob = version3_blob();  // a version-3 blob without its parts section
    put<uint32_t>(blob, offsetof(BlobHeader, section_count), 8);
    std::memset(blob.data() + section_at(8, 0), 0, sizeof(BlobSectionEntry));
    reseal_blob(blob);
    bad = open(blob);
    CHECK(bad.code == StatusCode::kBadValue);
    CHECK(std::string(bad.field) == "section_count");
    CHECK(bad.limit == 9);
  }

  TEST_CASE("a part count above the capacity is rejected before any section is read") {
    std::vector<uint8_t> blob = parts_blob();
    put<uint32_t>(blob, offsetof(BlobHeader, part_count), kMaxParts + 1);
    fix_header_crc(blob);
    const Status st = open(blob);
    CHECK(st.code == StatusCode::kAboveCapacity);
    CHECK(std::string(st.field) == "part_count");
    CHECK(message(st) == "part_count = " + std::to_string(kMaxParts + 1) + " is above the limit " +
                             std::to_string(kMaxParts));
    // One part more than the section holds: the section's size is wrong.
    blob = parts_blob();
    put<uint32_t>(blob, offsetof(BlobHeader, part_count), 3);
    fix_header_crc(blob);
    const Status size = open(blob);
    CHECK(size.code == StatusCode::kSizeMismatch);
    CHECK(std::string(size.field) == "parts.size");
  }

  TEST_CASE("every part, crop and default-method corruption is rejected with its own field") {
    const ContentCorruption cases[] = {
        {"part overlapping the previous one", true,
         [](std::vector<uint8_t>& b) { put<uint32_t>(b, part_at(b, 1, offsetof(BlobPart, first_joint)), 0); },
         StatusCode::kBadValue, "parts.first_joint"},
        {"part past the last joint", true,
         [](std::vector<uint8_t>& b) { put<uint32_t>(b, part_at(b, 1, offsetof(BlobPart, first_joint)), 2); },
         StatusCode::kBadValue, "parts.first_joint"},
        {"parts out of order", true,
         [](std::vector<uint8_t>& b) {
           put<uint32_t>(b, part_at(b, 0, offsetof(BlobPart, first_joint)), 1);
           put<uint32_t>(b, part_at(b, 1, offsetof(BlobPart, first_joint)), 0);
         },
         StatusCode::kBadValue, "parts.first_joint"},
        {"part of no joint", true,
         [](std::vector<uint8_t>& b) { put<uint32_t>(b, part_at(b, 0, offsetof(BlobPart, joint_count)), 0); },
         StatusCode::kBadValue, "parts.joint_count"},
        {"part longer than the joints", true,
         [](std::vector<uint8_t>& b) { put<uint32_t>(b, part_at(b, 1, offsetof(BlobPart, joint_count)), 2); },
         StatusCode::kBadValue, "parts.joint_count"},
        {"part reaching into the next one", true,
         [](std::vector<uint8_t>& b) { put<uint32_t>(b, part_at(b, 0, offsetof(BlobPart, joint_count)), 2); },
         StatusCode::kBadValue, "parts.first_joint"},
        {"part reserved", true,
         [](std::vector<uint8_t>& b) { b[part_at(b, 1, offsetof(BlobPart, reserved) + 55)] = 1; },
         StatusCode::kNonzeroReserved, "parts.reserved"},
        {"mask pad bit", true,
         [](std::vector<uint8_t>& b) { b[mask_word_at(b, 1, words_per_image(2) - 1) + 7] |= 0x80; },
         StatusCode::kBadValue, "parts mask pad bits (part)"},
        {"empty mask", true,
         [](std::vector<uint8_t>& b) {
           std::memset(b.data() + mask_word_at(b, 0, 0), 0, words_per_image(2) * sizeof(uint64_t));
         },
         StatusCode::kBadValue, "parts mask (empty, part)"},
        {"bit order entry at m*S*S", true,
         [](std::vector<uint8_t>& b) { put<uint16_t>(b, bit_order_at(b, 17), static_cast<uint16_t>(2 * kTileBits)); },
         StatusCode::kBadValue, "parts.bit_order (bit)"},
        {"bit order entry far past the bits", true,
         [](std::vector<uint8_t>& b) { put<uint16_t>(b, bit_order_at(b, 2 * kTileBits - 1), 0xffff); },
         StatusCode::kBadValue, "parts.bit_order (bit)"},
        {"bit order entry twice", true,
         [](std::vector<uint8_t>& b) { put<uint16_t>(b, bit_order_at(b, 500), get<uint16_t>(b, bit_order_at(b, 3))); },
         StatusCode::kBadValue, "parts.bit_order (twice, bit)"},
        {"crop x1 at x0", true, [](std::vector<uint8_t>& b) { put<uint16_t>(b, camera_crop_at(b, 1, 2), 20); },
         StatusCode::kBadValue, "rig.crop.x1"},
        {"crop x1 below x0", true, [](std::vector<uint8_t>& b) { put<uint16_t>(b, camera_crop_at(b, 1, 0), 230); },
         StatusCode::kBadValue, "rig.crop.x1"},
        {"crop past the width", true, [](std::vector<uint8_t>& b) { put<uint16_t>(b, camera_crop_at(b, 1, 2), 241); },
         StatusCode::kBadValue, "rig.crop.x1"},
        {"crop y1 at y0", true, [](std::vector<uint8_t>& b) { put<uint16_t>(b, camera_crop_at(b, 1, 3), 10); },
         StatusCode::kBadValue, "rig.crop.y1"},
        {"crop past the height", true, [](std::vector<uint8_t>& b) { put<uint16_t>(b, camera_crop_at(b, 0, 3), 101); },
         StatusCode::kBadValue, "rig.crop.y1"},
        {"second camera without a crop", true,
         [](std::vector<uint8_t>& b) { std::memset(b.data() + camera_crop_at(b, 1, 0), 0, 8); },
         StatusCode::kBadValue, "rig.crop (camera)"},
        {"second camera with a crop", false,
         [](std::vector<uint8_t>& b) { put<uint16_t>(b, camera_crop_at(b, 1, 2), 100); },
         StatusCode::kBadValue, "rig.crop (camera)"},
        {"default method 3 with parts", true,
         [](std::vector<uint8_t>& b) {
           put<uint32_t>(b, section_of(b, BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, default_method), 3);
         },
         StatusCode::kBadValue, "metadata.default_method"},
        {"default method part-knn without parts", false,
         [](std::vector<uint8_t>& b) {
           put<uint32_t>(b, section_of(b, BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, default_method), 2);
         },
         StatusCode::kBadValue, "metadata.default_method"},
    };
    for (const ContentCorruption& c : cases) {
      const std::string what = c.what;
      CAPTURE(what);
      std::vector<uint8_t> blob = c.with_parts ? parts_blob() : good_blob();
      REQUIRE(open(blob).ok());
      c.corrupt(blob);
      CHECK_FALSE(open(blob).ok());  // by a checksum…
      reseal_blob(blob);
      const Status st = open(blob);  // …and resealed, by the field's own check
      CHECK(st.code == c.code);
      CHECK(std::string(st.field) == c.field);
      const std::string msg = message(st);
      CAPTURE(msg);
    }
    // The limits in the messages: part-knn is the last method with parts, image-knn without.
    std::vector<uint8_t> blob = good_blob();
    put<uint32_t>(blob, section_of(blob, BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, default_method), 2);
    reseal_blob(blob);
    CHECK(open(blob).limit == 1);
    blob = parts_blob();
    put<uint32_t>(blob, section_of(blob, BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, default_method), 3);
    reseal_blob(blob);
    CHECK(open(blob).limit == 2);
  }

  TEST_CASE("a bit order written through BlobContents reads back in ModelView::bit_order; empty is the identity") {
    BlobContents c = test::two_bar_model(30, 0.1, 1.5, 9);
    const int bits = 2 * kTileBits;
    {  // empty with parts: the writer stores the identity
      const std::vector<uint8_t> blob = write_blob(c);
      BlobView view;
      REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
      REQUIRE(view.model.bit_order != nullptr);
      CHECK(reinterpret_cast<const uint8_t*>(view.model.bit_order) == blob.data() + bit_order_at(blob, 0));
      int identity = 0;
      for (int b = 0; b < bits; ++b) identity += view.model.bit_order[b] == b;
      CHECK(identity == bits);
      CHECK(section_of(blob, BlobSectionId::kParts).size ==
            2 * sizeof(BlobPart) + 2 * words_per_image(2) * sizeof(uint64_t) + bits * sizeof(uint16_t));
    }
    // A non-identity permutation comes back entry for entry.
    std::mt19937_64 rng(31);
    c.bit_order.resize(static_cast<size_t>(bits));
    for (int b = 0; b < bits; ++b) c.bit_order[static_cast<size_t>(b)] = static_cast<uint16_t>(b);
    std::shuffle(c.bit_order.begin(), c.bit_order.end(), rng);
    const std::vector<uint8_t> blob = write_blob(c);
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    REQUIRE(view.model.bit_order != nullptr);
    CHECK(std::memcmp(view.model.bit_order, c.bit_order.data(), c.bit_order.size() * sizeof(uint16_t)) == 0);
    CHECK(view.model.bit_order[0] == c.bit_order[0]);
    CHECK(view.model.bit_order[bits - 1] == c.bit_order[static_cast<size_t>(bits - 1)]);
    // A blob without parts has no bit order, and the writer refuses one there or of the wrong length.
    BlobView plain;
    REQUIRE(open_blob(good_blob().data(), good_blob().size(), plain).ok());
    CHECK(plain.model.bit_order == nullptr);
    BlobContents wrong = c;
    wrong.bit_order.pop_back();
    CHECK_THROWS_AS(write_blob(wrong), BlobWriteError);
    BlobContents no_parts = test::bar_model(41, 0.1, 1.5);
    no_parts.bit_order = c.bit_order;
    CHECK_THROWS_AS(write_blob(no_parts), BlobWriteError);
  }

  TEST_CASE("the parts section is under the checksums: random bit flips in it are all rejected") {
    std::mt19937_64 rng(2026);
    const std::vector<uint8_t>& good = parts_blob();
    const BlobSectionEntry& parts = section_of(good, BlobSectionId::kParts);
    std::uniform_int_distribution<size_t> in_parts(parts.offset, parts.offset + parts.size - 1);
    int rejected = 0;
    const int flips = 500;
    for (int i = 0; i < flips; ++i) {
      std::vector<uint8_t> blob = good;
      blob[in_parts(rng)] ^= static_cast<uint8_t>(1u << (rng() % 8));
      if (!open(blob).ok()) ++rejected;
    }
    CHECK(rejected == flips);
  }
}

namespace {

// A root record for a two-camera model: a shin band, a trained area of 1 m x 1 m and ±30°.
BlobRoot two_camera_root() {
  BlobRoot root{};
  root.band_low_m = -0.66f;
  root.band_high_m = -0.43f;
  root.pelvis_height_m = 0.056f;
  root.offset_body_m[1] = -0.05f;
  root.reference_root_m[1] = 0.056f;
  root.reference_root_m[2] = -0.076f;
  root.area_half_m[0] = root.area_half_m[1] = 0.5f;
  root.yaw_half_rad = 0.52f;
  root.area_margin_m = 0.1f;
  root.yaw_margin_rad = 0.09f;
  root.yaw_feature_count = 7;
  for (int f = 0; f < 7; ++f) root.yaw_coefficients[f] = 0.1f * static_cast<float>(f);
  return root;
}

const std::vector<uint8_t>& root_blob() {
  static const std::vector<uint8_t> blob = [] {
    BlobContents c = test::bar_model(20, 0.1, 1.5);
    c.root = two_camera_root();
    return write_blob(c);
  }();
  return blob;
}

size_t root_at(const std::vector<uint8_t>& blob, size_t member) {
  return section_of(blob, BlobSectionId::kRoot).offset + member;
}

}  // namespace

TEST_SUITE("firmware.blob.format4") {
  TEST_CASE("a version-4 blob with a root reads it back in place, and one without has none") {
    BlobView view;
    REQUIRE(open_blob(root_blob().data(), root_blob().size(), view).ok());
    CHECK(view.header->format_version == kBlobFormatVersion);
    REQUIRE(view.model.root != nullptr);
    CHECK(reinterpret_cast<const uint8_t*>(view.model.root) == root_blob().data() + root_at(root_blob(), 0));
    CHECK(view.model.root->band_high_m == -0.43f);
    CHECK(view.model.root->yaw_coefficients[6] == 0.6f);
    CHECK(view.model.cameras == view.cameras);
    BlobView plain;
    REQUIRE(open_blob(good_blob().data(), good_blob().size(), plain).ok());
    CHECK(plain.model.root == nullptr);
  }

  TEST_CASE("a blob's mask clean-up reads back, an unknown one is refused naming the field, and a version-4 blob cannot set it") {
    const uint64_t at = section_of(good_blob(), BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, mask_cleanup);
    BlobView view;
    REQUIRE(open_blob(good_blob().data(), good_blob().size(), view).ok());
    CHECK(view.model.mask_cleanup == 0);
    std::vector<uint8_t> blob = good_blob();
    put<uint32_t>(blob, at, static_cast<uint32_t>(MaskCleanup::kDenseBox));
    reseal_blob(blob);
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    CHECK(view.model.mask_cleanup == static_cast<uint32_t>(MaskCleanup::kDenseBox));
    CHECK(std::string(mask_cleanup_name(view.model.mask_cleanup)) == "dense-box");

    put<uint32_t>(blob, at, 2);  // a clean-up this reader does not know
    reseal_blob(blob);
    Status bad = open(blob);
    CHECK(bad.code == StatusCode::kBadValue);
    CHECK(std::string(bad.field) == "metadata.mask_cleanup");
    CHECK(bad.value == 2);
    CHECK(bad.limit == 1);

    blob = good_blob();  // version 4: those bytes were reserved
    put<uint32_t>(blob, offsetof(BlobHeader, format_version), 4);
    put<uint32_t>(blob, at, 1);
    reseal_blob(blob);
    bad = open(blob);
    CHECK(bad.code == StatusCode::kNonzeroReserved);
    CHECK(std::string(bad.field) == "metadata.reserved");
    put<uint32_t>(blob, at, 0);
    reseal_blob(blob);
    CHECK(open(blob).ok());
  }

  TEST_CASE("a version-3 blob is still read, without a root") {
    const std::vector<uint8_t> v3 = version3_blob();
    BlobView view;
    const Status st = open_blob(v3.data(), v3.size(), view);
    CHECK(message(st) == "ok");
    CHECK(view.header->format_version == 3);
    CHECK(view.model.root == nullptr);
  }

  TEST_CASE("every corrupt root field is rejected with a message naming it") {
    const struct {
      const char* what;
      size_t member;
      float value;
      StatusCode code;
      const char* field;
    } cases[] = {
        {"band upside down", offsetof(BlobRoot, band_high_m), -0.7f, StatusCode::kBadValue,
         "root.band_high_m (mm, not above band_low_m)"},
        {"pelvis not finite", offsetof(BlobRoot, pelvis_height_m), NAN, StatusCode::kNotFinite, "root (field)"},
        {"negative area", offsetof(BlobRoot, area_half_m) + 4, -0.5f, StatusCode::kBadValue, "root.area_half_m[1] (mm)"},
        {"negative margin", offsetof(BlobRoot, yaw_margin_rad), -1.0f, StatusCode::kBadValue, "root.yaw_margin_rad (mrad)"},
        {"coefficient not finite", offsetof(BlobRoot, yaw_coefficients) + 8, INFINITY, StatusCode::kNotFinite,
         "root.yaw_coefficients"},
        {"unused coefficient set", offsetof(BlobRoot, yaw_coefficients) + 7 * 4, 1.0f, StatusCode::kNonzeroReserved,
         "root.yaw_coefficients (unused)"},
        {"foot height without crops that follow the feet", offsetof(BlobRoot, foot_height_m), 0.1f,
         StatusCode::kNonzeroReserved, "root.foot_height_m (unused)"},
        {"foot height not finite", offsetof(BlobRoot, foot_height_m) + 4, NAN, StatusCode::kNotFinite, "root.foot_height_m"},
    };
    for (const auto& c : cases) {
      CAPTURE(c.what);
      std::vector<uint8_t> blob = root_blob();
      put<float>(blob, root_at(blob, c.member), c.value);
      reseal_blob(blob);
      const Status st = open(blob);
      CHECK(st.code == c.code);
      CHECK(std::string(st.field) == c.field);
    }
    std::vector<uint8_t> blob = root_blob();  // features for another camera count
    put<uint32_t>(blob, root_at(blob, offsetof(BlobRoot, yaw_feature_count)), 10);
    reseal_blob(blob);
    Status st = open(blob);
    CHECK(message(st) == "root.yaw_feature_count = 10 is invalid (expected 7)");
    blob = root_blob();
    put<uint8_t>(blob, root_at(blob, offsetof(BlobRoot, reserved) + 3), 1);
    reseal_blob(blob);
    st = open(blob);
    CHECK(st.code == StatusCode::kNonzeroReserved);
    CHECK(std::string(st.field) == "root.reserved");
  }
}

namespace {

size_t body_shape_at(const std::vector<uint8_t>& blob, int32_t factor) {
  return section_of(blob, BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, body_shape) +
         sizeof(float) * static_cast<size_t>(factor);
}

}  // namespace

TEST_SUITE("firmware.blob.format6") {
  TEST_CASE("a version-6 blob records the segmenter outline it was trained for; out of range or in a version-5 blob it is refused") {
    BlobContents c = test::two_bar_model(30, 0.1, 1.5, 9);
    c.metadata.outline_px = -1;
    std::vector<uint8_t> blob = write_blob(c);
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    CHECK(view.metadata->outline_px == -1);
    const size_t at = section_of(blob, BlobSectionId::kMetadata).offset + offsetof(BlobMetadata, outline_px);
    put<int32_t>(blob, at, 4);
    reseal_blob(blob);
    Status st = open(blob);
    CHECK(message(st) == "metadata.outline_px = 4 is invalid (expected 3)");
    put<int32_t>(blob, at, -1);
    put<uint32_t>(blob, offsetof(BlobHeader, format_version), 5);  // version 5: those bytes were reserved
    reseal_blob(blob);
    st = open(blob);
    CHECK(st.code == StatusCode::kNonzeroReserved);
    CHECK(std::string(st.field) == "metadata.reserved");
  }
}

TEST_SUITE("firmware.blob.format5") {
  TEST_CASE("a version-5 blob records the body shape it was trained for, and zeros are the shipped body") {
    BlobContents c = test::two_bar_model(30, 0.1, 1.5, 9);
    const float shape[kBlobBodyShapeFactors] = {1.05f, 0.95f, 1.0f, 1.1f, 0.9f};
    std::copy(shape, shape + kBlobBodyShapeFactors, c.metadata.body_shape);
    const std::vector<uint8_t> blob = write_blob(c);
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    CHECK(view.header->format_version == kBlobFormatVersion);
    for (int32_t i = 0; i < kBlobBodyShapeFactors; ++i) CHECK(view.metadata->body_shape[i] == shape[i]);
    BlobView plain;
    REQUIRE(open_blob(good_blob().data(), good_blob().size(), plain).ok());
    for (int32_t i = 0; i < kBlobBodyShapeFactors; ++i) CHECK(plain.metadata->body_shape[i] == 0.0f);
  }

  TEST_CASE("a body-shape factor outside 0.7..1.4 or not finite is refused, and so is one in a version-4 blob") {
    const struct {
      const char* what;
      int32_t factor;
      float value;
      StatusCode code;
      const char* field;
    } cases[] = {
        {"too short", 0, 0.5f, StatusCode::kBadValue, "metadata.body_shape.height (per mille)"},
        {"too broad", 4, 1.5f, StatusCode::kBadValue, "metadata.body_shape.girth (per mille)"},
        {"negative", 1, -1.0f, StatusCode::kBadValue, "metadata.body_shape.arms (per mille)"},
        {"not finite", 2, NAN, StatusCode::kNotFinite, "metadata.body_shape"},
    };
    for (const auto& c : cases) {
      CAPTURE(c.what);
      std::vector<uint8_t> blob = good_blob();
      put<float>(blob, body_shape_at(blob, c.factor), c.value);
      reseal_blob(blob);
      const Status st = open(blob);
      CHECK(st.code == c.code);
      CHECK(std::string(st.field) == c.field);
    }
    std::vector<uint8_t> blob = good_blob();
    put<float>(blob, body_shape_at(blob, 1), 2.0f);
    reseal_blob(blob);
    CHECK(message(open(blob)) == "metadata.body_shape.arms (per mille) = 2000 is invalid (expected 1400)");
    blob = good_blob();
    put<float>(blob, body_shape_at(blob, 3), 1.1f);
    put<uint32_t>(blob, offsetof(BlobHeader, format_version), 4);
    reseal_blob(blob);
    const Status st = open(blob);
    CHECK(st.code == StatusCode::kNonzeroReserved);
    CHECK(std::string(st.field) == "metadata.reserved");
  }
}
