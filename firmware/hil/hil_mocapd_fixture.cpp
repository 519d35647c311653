// Host-side fixture of the mocapd hardware-in-loop test (firmware/hil/payloads/mocapd): the model
// blob of the synthetic bar scene (tests/firmware/synthetic_model.h) and a PGM frame sequence of
// that scene with its ground truth, so that the guest runs mocapd on files and the host checks
// every pose against the angle that was drawn.
//
// Usage: hil_mocapd_fixture OUT_DIR FRAME_COUNT [RIG_WxH]
// Writes OUT_DIR/model.blob, OUT_DIR/frames/frame_%06d_cam%d.pgm and OUT_DIR/truth.txt (one line
// per frame: "index angle_rad"); with RIG_WxH also OUT_DIR/rig-WxH.blob, the same scene trained
// at that size, for V4L2 devices that only deliver fixed sizes (vivid's webcam: 320x180).
//
// The frames are 100 × 80 (a quarter of the unit tests' 200 × 160) so that a few hundred frame
// sets fit the guest's RAM-backed initramfs; the blob's rig cameras are resized to match
// (mocapd refuses frames of another size than the rig's).
#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "runtime_test_support.h"
#include "synthetic_model.h"

namespace {

constexpr int32_t kWidth = 100;
constexpr int32_t kHeight = 80;
constexpr double kLoRad = 0.0;
constexpr double kHiRad = 1.5;

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "hil_mocapd_fixture: %s\n", what.c_str());
  std::exit(1);
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) fail(path + ": " + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !ok) fail(path + ": write failed");
}

void make_dir(const std::string& path) {
  if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) fail(path + ": " + std::strerror(errno));
}

// The drawn angle of frame i: a slow sweep inside the trained range, away from its ends (the
// k-NN reconstruction is least accurate at the boundary of the training set).
double angle_of_frame(int64_t i) { return 0.75 + 0.6 * std::sin(0.05 * static_cast<double>(i)); }

// The bar model trained on W × H frames, its rig cameras that size (mocapd checks frame sizes
// against the rig).
mocap::BlobContents bar_model_at(int32_t width, int32_t height) {
  mocap::BlobContents model = mocap::test::bar_model(64, kLoRad, kHiRad, 8, 4, width, height);
  const double k_matrix[9] = {300, 0, width / 2.0, 0, 300, height / 2.0, 0, 0, 1};
  const double distortions[5] = {0, 0, 0, 0, 0};
  const double pose0[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 3.2};
  const double pose1[12] = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 3.2};
  model.cameras.clear();
  const uint32_t w = static_cast<uint32_t>(width), h = static_cast<uint32_t>(height);
  model.cameras.push_back(mocap::make_blob_camera("cam_0", w, h, k_matrix, distortions, pose0));
  model.cameras.push_back(mocap::make_blob_camera("cam_1", w, h, k_matrix, distortions, pose1));
  return model;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) fail("usage: hil_mocapd_fixture OUT_DIR FRAME_COUNT [RIG_WxH]");
  const std::string out = argv[1];
  char* end = nullptr;
  const long count = std::strtol(argv[2], &end, 10);
  if (*end != '\0' || count < 1 || count > 100000) fail(std::string("FRAME_COUNT ") + argv[2] + ": expected 1..100000");
  make_dir(out);
  make_dir(out + "/frames");

  write_bytes(out + "/model.blob", mocap::write_blob(bar_model_at(kWidth, kHeight)));
  if (argc == 4) {
    int w = 0, h = 0;
    char x = 0;
    if (std::sscanf(argv[3], "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 16 || h < 16 || w > 640 || h > 480)
      fail(std::string("RIG_WxH ") + argv[3] + ": expected e.g. 320x180 (16..640 x 16..480)");
    write_bytes(out + "/rig-" + argv[3] + ".blob", mocap::write_blob(bar_model_at(w, h)));
  }

  std::string truth;
  char name[64];
  for (long i = 0; i < count; ++i) {
    const double angle = angle_of_frame(i);
    const std::vector<mocap::test::Mask> masks = mocap::test::bar_scene(angle, kWidth, kHeight);
    for (int c = 0; c < 2; ++c) {
      std::snprintf(name, sizeof name, "/frames/frame_%06ld_cam%d.pgm", i, c);
      write_bytes(out + name, mocap::test::pgm_bytes(masks[static_cast<size_t>(c)]));
    }
    char line[64];
    std::snprintf(line, sizeof line, "%ld %.9f\n", i, angle);
    truth += line;
  }
  write_bytes(out + "/truth.txt", std::vector<uint8_t>(truth.begin(), truth.end()));
  std::printf("hil_mocapd_fixture: %s: model.blob, %ld frame sets %dx%d, truth.txt\n", out.c_str(), count,
              kWidth, kHeight);
  return 0;
}
