// The camera sources: the frame stream reader on good, truncated and malformed streams; PGM
// files; file name patterns; the file sequence source.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <thread>

#include "mocap/frame_stream.h"
#include "mocap/runtime/camera.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

// An fd over `bytes` (a file in `dir`), closed by the destructor.
struct StreamFile {
  int fd = -1;
  StreamFile(const TempDir& dir, const std::vector<uint8_t>& bytes, const char* name = "stream") {
    fd = ::open(dir.write(name, bytes).c_str(), O_RDONLY);
    REQUIRE(fd >= 0);
  }
  ~StreamFile() { ::close(fd); }
};

Mask small_mask(int32_t w, int32_t h, uint8_t seed) {
  Mask m = blank_mask(w, h);
  for (size_t i = 0; i < m.pixels.size(); ++i) m.pixels[i] = static_cast<uint8_t>((i * 7 + seed) % 3 == 0 ? 255 : 0);
  return m;
}

std::vector<StreamRecord> small_records(int32_t count) {
  std::vector<StreamRecord> records;
  for (int32_t i = 0; i < count; ++i) {
    StreamRecord r;
    r.sequence = 100 + static_cast<uint64_t>(i);
    r.timestamp_ns = 1000 * static_cast<uint64_t>(i);
    r.pose.push_back(0.5f * static_cast<float>(i));  // (not "= {a, b}": GCC 12 -O3 warns falsely)
    r.pose.push_back(1.0f);
    r.masks = {small_mask(8, 6, static_cast<uint8_t>(i)), small_mask(5, 7, static_cast<uint8_t>(i + 1))};
    records.push_back(r);
  }
  return records;
}

PullResult next_all(CameraSource& source, FrameSet& frames) {
  const bool all[kMaxCameras] = {true, true, true, true};
  return source.next_frames(all, frames);
}

}  // namespace

TEST_SUITE("runtime stream source") {
  TEST_CASE("a good stream delivers every record with its sequence, geometry and pixels, then ends") {
    TempDir dir;
    const std::vector<StreamRecord> records = small_records(3);
    StreamFile file(dir, frame_stream_bytes(records));
    StreamCameraSource source(file.fd, "test-stream");
    REQUIRE_MESSAGE(source.open(), source.error());
    CHECK(source.camera_count() == 2);
    FrameSet frames;
    for (const StreamRecord& r : records) {
      REQUIRE(next_all(source, frames) == PullResult::kOk);
      for (int32_t c = 0; c < 2; ++c) {
        const Frame& f = frames.frames[c];
        CHECK(f.present);
        CHECK(f.sequence == r.sequence);
        CHECK(f.source_timestamp_ns == r.timestamp_ns);
        CHECK(f.width == r.masks[c].width);
        CHECK(f.height == r.masks[c].height);
        CHECK(std::memcmp(f.pixels, r.masks[c].pixels.data(), r.masks[c].pixels.size()) == 0);
      }
      REQUIRE(source.ground_truth_pose_floats() == 2);
      CHECK(source.ground_truth_pose()[0] == r.pose[0]);
    }
    CHECK(next_all(source, frames) == PullResult::kEnd);
    CHECK(source.frames_delivered() == 6);
  }

  TEST_CASE("a stream cut at any byte is a clean end at a record boundary and a one-line truncation error elsewhere") {
    TempDir dir;
    const std::vector<uint8_t> full = frame_stream_bytes(small_records(2));
    const size_t record_bytes = 24 + 2 * 4 + 8 * 6 + 5 * 7;
    REQUIRE(full.size() == 32 + 2 * record_bytes);
    for (size_t cut = 0; cut < full.size(); ++cut) {
      CAPTURE(cut);
      StreamFile file(dir, std::vector<uint8_t>(full.begin(), full.begin() + static_cast<long>(cut)));
      StreamCameraSource source(file.fd, "cut");
      if (cut < 32) {
        CHECK_FALSE(source.open());
        CHECK(std::string(source.error()).find("cut: truncated frame stream header") == 0);
        continue;
      }
      REQUIRE(source.open());
      FrameSet frames;
      const size_t whole = (cut - 32) / record_bytes;
      for (size_t i = 0; i < whole; ++i) REQUIRE(next_all(source, frames) == PullResult::kOk);
      const PullResult last = next_all(source, frames);
      if ((cut - 32) % record_bytes == 0) {
        CHECK(last == PullResult::kEnd);
      } else {
        CHECK(last == PullResult::kError);
        const std::string error = source.error();
        CHECK(error.find("cut: truncated frame set record") == 0);
        CHECK(error.find('\n') == std::string::npos);
        CHECK(next_all(source, frames) == PullResult::kError);  // stays failed, no crash
      }
    }
  }

  TEST_CASE("a malformed stream header is rejected naming the field") {
    TempDir dir;
    const std::vector<uint8_t> good = frame_stream_bytes(small_records(1));
    const std::string above_capacity = "camera 0 size " + std::to_string(kMaxFrameWidth + 1) + "x6 is outside 1x1.." +
                                       std::to_string(kMaxFrameWidth) + "x" + std::to_string(kMaxFrameHeight) +
                                       " (capacity)";
    struct Case {
      const char* what;
      size_t offset;
      std::vector<uint8_t> bytes;
      const char* message;
    };
    const Case cases[] = {
        {"magic", 0, {'X'}, "magic is not \"MOCAPSTR\""},
        {"version", 8, {2, 0, 0, 0}, "version 2 is not the supported 1"},
        {"camera_count 0", 12, {0, 0, 0, 0}, "camera_count 0 is outside 1..4"},
        {"camera_count 9", 12, {9, 0, 0, 0}, "camera_count 9 is outside 1..4"},
        {"width 0", 16, {0, 0}, "camera 0 size 0x6 is outside"},
        {"width above capacity", 16, {static_cast<uint8_t>((kMaxFrameWidth + 1) & 0xff), static_cast<uint8_t>((kMaxFrameWidth + 1) >> 8)}, above_capacity.c_str()},
        {"unused width", 20, {3, 0}, "width/height[2] = 3x0 for an unused camera"},
    };
    for (const Case& c : cases) {
      CAPTURE(c.what);
      std::vector<uint8_t> bytes = good;
      std::memcpy(bytes.data() + c.offset, c.bytes.data(), c.bytes.size());
      StreamFile file(dir, bytes);
      StreamCameraSource source(file.fd, "bad");
      CHECK_FALSE(source.open());
      CHECK(std::string(source.error()).find(c.message) != std::string::npos);
    }
  }

  TEST_CASE("a malformed record gives an error naming the byte offset and field, and no frames") {
    TempDir dir;
    const std::vector<uint8_t> good = frame_stream_bytes(small_records(2));
    const size_t second = 32 + 24 + 8 + 48 + 35;
    {
      std::vector<uint8_t> bytes = good;
      bytes[second] = 'X';
      StreamFile file(dir, bytes);
      StreamCameraSource source(file.fd, "bad");
      REQUIRE(source.open());
      FrameSet frames;
      REQUIRE(next_all(source, frames) == PullResult::kOk);
      CHECK(next_all(source, frames) == PullResult::kError);
      CHECK(std::string(source.error()) ==
            "bad: frame set record at byte " + std::to_string(second) + ": magic is not \"FSET\"");
    }
    {
      std::vector<uint8_t> bytes = good;
      const uint32_t huge = kFrameStreamMaxPoseFloats + 1;
      std::memcpy(bytes.data() + 32 + 4, &huge, 4);
      StreamFile file(dir, bytes);
      StreamCameraSource source(file.fd, "bad");
      REQUIRE(source.open());
      FrameSet frames;
      CHECK(next_all(source, frames) == PullResult::kError);
      CHECK(std::string(source.error()).find("pose_floats 257 exceeds the limit 256") != std::string::npos);
      CHECK_FALSE(frames.frames[0].present);
    }
  }

  TEST_CASE("a stream arriving through a pipe in small pieces is reassembled exactly") {
    const std::vector<StreamRecord> records = small_records(4);
    const std::vector<uint8_t> bytes = frame_stream_bytes(records);
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    std::thread writer([&] {
      for (size_t i = 0; i < bytes.size(); i += 7) {
        const size_t n = std::min<size_t>(7, bytes.size() - i);
        if (::write(fds[1], bytes.data() + i, n) != static_cast<ssize_t>(n)) break;
      }
      ::close(fds[1]);
    });
    StreamCameraSource source(fds[0], "pipe");
    const bool opened = source.open();
    FrameSet frames;
    size_t got = 0;
    if (opened) {
      while (next_all(source, frames) == PullResult::kOk) {
        CHECK(frames.frames[1].sequence == records[got].sequence);
        CHECK(std::memcmp(frames.frames[1].pixels, records[got].masks[1].pixels.data(), 35) == 0);
        ++got;
      }
    }
    writer.join();
    ::close(fds[0]);
    CHECK(opened);
    CHECK(got == records.size());
  }
}

TEST_SUITE("runtime file sources") {
  TEST_CASE("a PGM with comments reads back pixel for pixel") {
    TempDir dir;
    const Mask mask = small_mask(9, 4, 3);
    const std::string path = dir.write("a.pgm", pgm_bytes(mask, "made by a test"));
    PgmFrameReader reader;
    ErrorLine error;
    int32_t w = 0, h = 0;
    REQUIRE(reader.read_size(path.c_str(), w, h, error));
    CHECK(w == 9);
    CHECK(h == 4);
    std::vector<uint8_t> pixels(36);
    REQUIRE_MESSAGE(reader.read_mask(path.c_str(), 9, 4, pixels.data(), error), error.text);
    CHECK(pixels == mask.pixels);
  }

  TEST_CASE("bad PGM files are rejected with the path and the reason") {
    TempDir dir;
    const Mask mask = small_mask(9, 4, 3);
    const std::vector<uint8_t> good = pgm_bytes(mask);
    PgmFrameReader reader;
    std::vector<uint8_t> pixels(36);
    struct Case {
      const char* name;
      std::vector<uint8_t> bytes;
      const char* message;
    };
    std::vector<uint8_t> truncated(good.begin(), good.end() - 5);
    std::vector<uint8_t> trailing = good;
    trailing.push_back(0);
    const std::string wide = "P5\n9 4\n65535\n";
    const std::string ascii = "P2\n9 4\n255\n";
    const std::string big = "P5\n" + std::to_string(kMaxFrameWidth + 1) + " 4\n255\n";
    const std::string big_message = "size " + std::to_string(kMaxFrameWidth + 1) + "x4 is outside";
    const Case cases[] = {
        {"truncated.pgm", truncated, "truncated PGM: 31 of 36 pixel bytes"},
        {"trailing.pgm", trailing, "PGM has bytes after its 36 pixel bytes"},
        {"wide.pgm", std::vector<uint8_t>(wide.begin(), wide.end()), "maxval 65535 is not 1..255"},
        {"ascii.pgm", std::vector<uint8_t>(ascii.begin(), ascii.end()), "not a binary PGM"},
        {"big.pgm", std::vector<uint8_t>(big.begin(), big.end()), big_message.c_str()},
    };
    for (const Case& c : cases) {
      CAPTURE(c.name);
      const std::string path = dir.write(c.name, c.bytes);
      ErrorLine error;
      CHECK_FALSE(reader.read_mask(path.c_str(), 9, 4, pixels.data(), error));
      CHECK(std::string(error.text).find(path + ": ") == 0);
      CHECK(std::string(error.text).find(c.message) != std::string::npos);
    }
    const std::string path = dir.write("other.pgm", good);
    ErrorLine error;
    CHECK_FALSE(reader.read_mask(path.c_str(), 8, 4, pixels.data(), error));
    CHECK(std::string(error.text).find("size 9x4 differs from this camera's 8x4") != std::string::npos);
  }

  TEST_CASE("a frame pattern needs two integer conversions and matches only names it writes") {
    FramePattern p;
    ErrorLine error;
    REQUIRE(p.parse("frame_%06d_cam%d.pgm", error));
    uint64_t frame = 0;
    int32_t camera = 0;
    CHECK(p.match("frame_000012_cam3.pgm", frame, camera));
    CHECK(frame == 12);
    CHECK(camera == 3);
    CHECK_FALSE(p.match("frame_12_cam3.pgm", frame, camera));  // not what the pattern writes
    CHECK_FALSE(p.match("frame_000012_cam3.exr", frame, camera));
    CHECK_FALSE(p.match("frame_000012_cam.pgm", frame, camera));
    CHECK_FALSE(p.parse("frame_%06d.pgm", error));
    CHECK(std::string(error.text).find("needs exactly two %d") != std::string::npos);
    CHECK_FALSE(p.parse("f_%d_%s_%d.pgm", error));
    CHECK_FALSE(p.parse("sub/f_%d_%d.pgm", error));
  }

  TEST_CASE("a file sequence delivers each camera's files in order and shows a missing file as a skipped sequence") {
    TempDir dir;
    for (int32_t i = 0; i < 4; ++i) {
      char name[64];
      std::snprintf(name, sizeof name, "frame_%06d_cam0.pgm", i);
      dir.write(name, pgm_bytes(small_mask(6, 5, static_cast<uint8_t>(i))));
      if (i == 2) continue;  // camera 1 lost frame 2
      std::snprintf(name, sizeof name, "frame_%06d_cam1.pgm", i);
      dir.write(name, pgm_bytes(small_mask(7, 5, static_cast<uint8_t>(i))));
    }
    dir.write("notes.txt", {'x'});
    PgmFrameReader reader;
    const FrameFileReader* readers[] = {&reader};
    FramePattern pattern;
    int32_t which = -1;
    ErrorLine error;
    REQUIRE(detect_frame_pattern(dir.path(), readers, 1, pattern, which, error));
    CHECK(which == 0);
    FileSequenceSource source(dir.path(), pattern, reader);
    REQUIRE_MESSAGE(source.open(), source.error());
    CHECK(source.camera_count() == 2);
    CHECK(source.frame_count(0) == 4);
    CHECK(source.frame_count(1) == 3);
    FrameSet frames;
    const uint64_t expected1[] = {0, 1, 3};
    for (int32_t i = 0; i < 3; ++i) {
      REQUIRE(next_all(source, frames) == PullResult::kOk);
      CHECK(frames.frames[0].sequence == static_cast<uint64_t>(i));
      CHECK(frames.frames[1].sequence == expected1[i]);
      CHECK(frames.frames[1].width == 7);
      CHECK(std::memcmp(frames.frames[0].pixels, small_mask(6, 5, static_cast<uint8_t>(i)).pixels.data(), 30) == 0);
    }
    const bool only0[kMaxCameras] = {true, false, false, false};
    REQUIRE(source.next_frames(only0, frames) == PullResult::kOk);
    CHECK(frames.frames[0].sequence == 3);
    CHECK(next_all(source, frames) == PullResult::kEnd);
  }

  TEST_CASE("a directory without frames or with a camera gap is refused at start-up") {
    TempDir dir;
    PgmFrameReader reader;
    const FrameFileReader* readers[] = {&reader};
    FramePattern pattern;
    int32_t which = -1;
    ErrorLine error;
    CHECK_FALSE(detect_frame_pattern(dir.path(), readers, 1, pattern, which, error));
    CHECK(std::string(error.text).find("no frame files found") != std::string::npos);
    dir.write("frame_000000_cam1.pgm", pgm_bytes(small_mask(6, 5, 0)));
    REQUIRE(pattern.parse("frame_%06d_cam%d.pgm", error));
    FileSequenceSource source(dir.path(), pattern, reader);
    CHECK_FALSE(source.open());
    CHECK(std::string(source.error()).find("camera 0 has no file") != std::string::npos);
  }
}
