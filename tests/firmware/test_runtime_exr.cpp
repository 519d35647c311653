// The host-only EXR source: files in mocap-sim's layout (sim/include/mocap/sim/exr.h: scanline,
// ZIP, a HALF "mask" channel with 1 = person) read back exactly, bad files give one line, and
// mocapd turns a directory of them into poses. When the simulator library is part of the build,
// files from its own writers (sim::write_exr, sim::FrameStreamWriter) are read as well.
#include <doctest/doctest.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>

#include <cmath>
#include <cstdio>
#include <string>

#ifdef MOCAP_TEST_WITH_SIM
#include <fcntl.h>
#include <unistd.h>

#include <cstring>

#include <mocap/sim/exr.h>
#include <mocap/sim/frame_stream_writer.h>
#endif

#include "blob_writer.h"
#include "mocap/runtime/camera_exr.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

// The layout mocap-sim writes for one camera's mask (without its camera and pose attributes,
// which the runtime does not read).
void write_mask_exr(const std::string& path, const Mask& mask) {
  Imf::Header header(mask.width, mask.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.channels().insert("mask", Imf::Channel(Imf::HALF));
  std::vector<Imath::half> values(mask.pixels.size());
  for (size_t i = 0; i < values.size(); ++i) values[i] = mask.pixels[i] ? 1.0f : 0.0f;
  Imf::FrameBuffer buffer;
  buffer.insert("mask", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(values.data()), sizeof(Imath::half),
                                   sizeof(Imath::half) * static_cast<size_t>(mask.width)));
  Imf::OutputFile file(path.c_str(), header);
  file.setFrameBuffer(buffer);
  file.writePixels(mask.height);
}

std::string frame_name(int32_t frame, int32_t camera) {
  char name[64];
  std::snprintf(name, sizeof name, "frame_%06d_cam%d.exr", frame, camera);
  return name;
}

}  // namespace

TEST_SUITE("runtime exr source") {
  TEST_CASE("an EXR mask in mocap-sim's layout reads back pixel for pixel as 0 or 255") {
    TempDir dir;
    const std::vector<Mask> masks = bar_scene(0.7);
    const std::string path = dir.file("frame_000000_cam0.exr");
    write_mask_exr(path, masks[0]);
    ExrFrameReader reader;
    ErrorLine error;
    int32_t w = 0, h = 0;
    REQUIRE_MESSAGE(reader.read_size(path.c_str(), w, h, error), error.text);
    CHECK(w == 200);
    CHECK(h == 160);
    std::vector<uint8_t> pixels(static_cast<size_t>(w) * h);
    REQUIRE_MESSAGE(reader.read_mask(path.c_str(), w, h, pixels.data(), error), error.text);
    CHECK(pixels == masks[0].pixels);
  }

  TEST_CASE("an EXR without a mask channel, a truncated EXR and one of another size are refused with one line") {
    TempDir dir;
    const std::string no_mask = dir.file("no_mask.exr");
    {
      Imf::Header header(8, 4);
      header.channels().insert("R", Imf::Channel(Imf::HALF));
      std::vector<Imath::half> r(32, Imath::half(1.0f));
      Imf::FrameBuffer buffer;
      buffer.insert("R", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(r.data()), sizeof(Imath::half),
                                    sizeof(Imath::half) * 8));
      Imf::OutputFile file(no_mask.c_str(), header);
      file.setFrameBuffer(buffer);
      file.writePixels(4);
    }
    const std::string good = dir.file("good.exr");
    write_mask_exr(good, bar_scene(0.2)[0]);
    std::vector<uint8_t> bytes = read_file_bytes(good);
    bytes.resize(bytes.size() / 2);
    const std::string truncated = dir.write("truncated.exr", bytes);

    ExrFrameReader reader;
    std::vector<uint8_t> pixels(200 * 160);
    ErrorLine error;
    CHECK_FALSE(reader.read_mask(no_mask.c_str(), 8, 4, pixels.data(), error));
    CHECK(std::string(error.text) == no_mask + ": EXR has no \"mask\" channel");
    CHECK_FALSE(reader.read_mask(truncated.c_str(), 200, 160, pixels.data(), error));
    CHECK(std::string(error.text).find(truncated + ": ") == 0);
    CHECK(std::string(error.text).find('\n') == std::string::npos);
    CHECK_FALSE(reader.read_mask(good.c_str(), 100, 160, pixels.data(), error));
    CHECK(std::string(error.text).find("EXR size 200x160 (origin 0,0) differs from this camera's 100x160") !=
          std::string::npos);
    CHECK_FALSE(reader.read_mask(dir.file("absent.exr").c_str(), 200, 160, pixels.data(), error));
  }

  TEST_CASE("mocapd turns a directory of mocap-sim EXR frames into one pose line per frame set") {
    TempDir frames_dir, dir;
    const std::string blob = dir.write("model.blob", write_blob(bar_model(64, 0.0, 1.5)));
    const double angles[] = {0.25, 0.6, 0.95, 1.3};
    for (int32_t i = 0; i < 4; ++i) {
      const std::vector<Mask> masks = bar_scene(angles[i]);
      for (int32_t c = 0; c < 2; ++c) write_mask_exr(frames_dir.file(frame_name(i, c)), masks[static_cast<size_t>(c)]);
    }
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames_dir.path(), "--filter", "off"});
    CHECK(r.exit_code == 0);
    const std::vector<std::string> lines = split_lines(r.out);
    REQUIRE(lines.size() == 4);
    for (size_t i = 0; i < lines.size(); ++i) {
      CAPTURE(lines[i]);
      CHECK(json_string(lines[i], "status") == "ok");
      const std::vector<double> q = json_array(lines[i], "q");
      REQUIRE(q.size() == 4);
      const double dot = std::abs(q[0] * std::cos(angles[i] / 2) + q[3] * std::sin(angles[i] / 2));
      CHECK(2 * std::acos(std::min(1.0, dot)) * 180 / 3.14159265358979 < 3.0);
    }
  }

#ifdef MOCAP_TEST_WITH_SIM
  TEST_CASE("an EXR frame from mocap-sim's own writer reads back pixel for pixel") {
    TempDir dir;
    const Mask mask = bar_scene(1.1)[1];
    sim::ExrFrame frame;
    frame.camera.name = "cam_1";
    frame.camera.width_px = mask.width;
    frame.camera.height_px = mask.height;
    frame.sequence = 5;
    frame.pose = {0.0f};
    frame.pose_joints = {"bar"};
    frame.image.width_px = mask.width;
    frame.image.height_px = mask.height;
    frame.image.mask = mask.pixels;
    const std::string path = dir.file(frame_name(5, 1));
    sim::write_exr(path, frame);
    ExrFrameReader reader;
    ErrorLine error;
    std::vector<uint8_t> pixels(mask.pixels.size());
    REQUIRE_MESSAGE(reader.read_mask(path.c_str(), mask.width, mask.height, pixels.data(), error), error.text);
    CHECK(pixels == mask.pixels);
  }

  TEST_CASE("a frame stream from mocap-sim's own writer reads back record for record") {
    TempDir dir;
    std::vector<sim::Camera> cameras(2);
    for (sim::Camera& camera : cameras) {
      camera.width_px = 200;
      camera.height_px = 160;
    }
    const std::string path = dir.file("sim.stream");
    {
      sim::FrameStreamWriter writer(path, cameras);
      for (uint64_t s = 0; s < 3; ++s) {
        const std::vector<Mask> masks = bar_scene(0.4 + 0.3 * static_cast<double>(s));
        std::vector<sim::CameraImage> images(2);
        for (size_t c = 0; c < 2; ++c) {
          images[c].width_px = 200;
          images[c].height_px = 160;
          images[c].mask = masks[c].pixels;
        }
        writer.write(10 + s, 1000 * s, {1.0f, 2.0f, static_cast<float>(s)}, images);
      }
      writer.finish();
    }
    const int fd = ::open(path.c_str(), O_RDONLY);
    REQUIRE(fd >= 0);
    StreamCameraSource source(fd, "sim.stream");
    REQUIRE_MESSAGE(source.open(), source.error());
    FrameSet frames;
    const bool all[kMaxCameras] = {true, true, true, true};
    for (uint64_t s = 0; s < 3; ++s) {
      REQUIRE(source.next_frames(all, frames) == PullResult::kOk);
      const std::vector<Mask> masks = bar_scene(0.4 + 0.3 * static_cast<double>(s));
      CHECK(frames.frames[0].sequence == 10 + s);
      CHECK(frames.frames[1].source_timestamp_ns == 1000 * s);
      CHECK(std::memcmp(frames.frames[1].pixels, masks[1].pixels.data(), masks[1].pixels.size()) == 0);
      REQUIRE(source.ground_truth_pose_floats() == 3);
      CHECK(source.ground_truth_pose()[2] == static_cast<float>(s));
    }
    CHECK(source.next_frames(all, frames) == PullResult::kEnd);
    ::close(fd);
  }
#endif
}
