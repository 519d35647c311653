// The V4L2 source's image path on the host with synthetic frames: GREY and YUYV to luminance,
// and the background model turning a grey picture of the bar scene over a textured, noisy
// background back into its silhouettes — which the estimator then reads to the drawn angle.
// The device path (mmap streaming) has no driver on this host: only its start-up errors are here.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "mocap/estimator.h"
#include "mocap/runtime/v4l2_camera.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A textured background (gradient + checker), with per-frame noise of ±noise.
std::vector<uint8_t> background_frame(int32_t w, int32_t h, std::mt19937& rng, int noise) {
  std::uniform_int_distribution<int> n(-noise, noise);
  std::vector<uint8_t> f(static_cast<size_t>(w) * h);
  for (int32_t y = 0; y < h; ++y)
    for (int32_t x = 0; x < w; ++x) {
      const int base = 40 + (x * 100) / w + (((x / 8) + (y / 8)) % 2) * 30;
      f[static_cast<size_t>(y) * w + x] = static_cast<uint8_t>(std::min(255, std::max(0, base + n(rng))));
    }
  return f;
}

}  // namespace

TEST_SUITE("runtime v4l2 image path") {
  TEST_CASE("GREY rows with padding and YUYV pairs become packed luminance") {
    const int32_t w = 6, h = 3, grey_stride = 8, yuyv_stride = 2 * w + 4;
    std::vector<uint8_t> grey(static_cast<size_t>(grey_stride) * h, 0xee), yuyv(static_cast<size_t>(yuyv_stride) * h, 0xee);
    for (int32_t y = 0; y < h; ++y)
      for (int32_t x = 0; x < w; ++x) {
        const uint8_t v = static_cast<uint8_t>(10 * y + x);
        grey[static_cast<size_t>(y) * grey_stride + x] = v;
        yuyv[static_cast<size_t>(y) * yuyv_stride + 2 * x] = v;
        yuyv[static_cast<size_t>(y) * yuyv_stride + 2 * x + 1] = static_cast<uint8_t>(200 + (x & 1));  // U / V
      }
    std::vector<uint8_t> a(static_cast<size_t>(w) * h), b(static_cast<size_t>(w) * h);
    luminance_from_grey(grey.data(), w, h, grey_stride, a.data());
    luminance_from_yuyv(yuyv.data(), w, h, yuyv_stride, b.data());
    for (int32_t y = 0; y < h; ++y)
      for (int32_t x = 0; x < w; ++x) {
        CHECK(a[static_cast<size_t>(y) * w + x] == 10 * y + x);
        CHECK(b[static_cast<size_t>(y) * w + x] == 10 * y + x);
      }
  }

  TEST_CASE("the background model recovers the drawn silhouettes and the estimator the angle") {
    const int32_t w = 200, h = 160;
    std::mt19937 rng(3);
    BackgroundModel model[2];
    for (BackgroundModel& m : model) {
      m.reset(w, h);
      CHECK_FALSE(m.finish());  // nothing learnt yet
      for (int i = 0; i < 10; ++i) m.add(background_frame(w, h, rng, 6).data());
      REQUIRE(m.finish());
    }
    const std::vector<uint8_t> bytes = write_blob(bar_model(64, 0.0, 1.5));
    BlobView blob;
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
    auto estimator = std::make_unique<Estimator>();
    EstimatorConfig config;
    config.filter = false;
    REQUIRE(estimator->init(blob, config).ok());
    for (double angle : {0.3, 0.7, 1.1}) {
      CAPTURE(angle);
      const std::vector<Mask> drawn = bar_scene(angle, w, h);
      std::vector<uint8_t> masks[2];
      FrameView views[2];
      for (int c = 0; c < 2; ++c) {
        // The person is 70 grey levels brighter than what is behind it, the picture noisy.
        std::vector<uint8_t> picture = background_frame(w, h, rng, 6);
        for (size_t i = 0; i < picture.size(); ++i)
          if (drawn[static_cast<size_t>(c)].pixels[i] != 0) picture[i] = static_cast<uint8_t>(std::min(255, picture[i] + 70));
        masks[c].resize(picture.size());
        model[c].segment(picture.data(), 30, masks[c].data());
        size_t wrong = 0;
        for (size_t i = 0; i < picture.size(); ++i) wrong += (masks[c][i] != 0) != (drawn[static_cast<size_t>(c)].pixels[i] != 0);
        CHECK(wrong == 0);
        views[c] = FrameView{masks[c].data(), w, h, w};
      }
      Estimate e;
      REQUIRE(estimator->estimate(views, 2, 0, 0, e).ok());
      const float* q = e.joint_rotations[0];
      const double dot = std::abs(q[0] * std::cos(angle / 2) + q[3] * std::sin(angle / 2));
      CHECK(2 * std::acos(std::min(1.0, dot)) * 180 / kPi < 3.0);  // the host test's bound
    }
  }

  TEST_CASE("a V4L2 camera that is missing or not a V4L2 device is a one-line start-up error") {
    TempDir dir;
    const std::string blob = dir.write("model.blob", write_blob(bar_model(16, 0.0, 1.5)));
    ProcessResult r = run_mocapd({"--blob", blob, "--camera", "v4l2:/dev/no-such-video,/dev/null"});
    CHECK(r.exit_code == 1);
    CHECK(r.err == "mocapd: v4l2: camera 0 (/dev/no-such-video): cannot open: No such file or directory\n");
    r = run_mocapd({"--blob", blob, "--camera", "v4l2:/dev/null,/dev/null"});
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("mocapd: v4l2: camera 0 (/dev/null): not a V4L2 device: ") == 0);
    r = run_mocapd({"--blob", blob, "--camera", "v4l2:/dev/null"});
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("1 devices, the blob") != std::string::npos);
    CHECK(run_mocapd({"--blob", blob, "--camera", "v4l2:"}).exit_code == 2);
  }
}
