// Exposure strobe inputs (--strobe-lines) on the build host: set-up errors are one line naming
// the camera, and the counters line has the drop cause. Strobes through a real kernel GPIO
// interface are tested in the gpio-sim VM (firmware/hil/payloads/mocapd/run.sh, phase strobe).
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "blob_writer.h"
#include "mocap/runtime/strobe_gpio.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

TEST_SUITE("runtime strobe lines") {
  TEST_CASE("strobe lines must be one per camera and exist") {
    GpioStrobeCheck a;
    CHECK_FALSE(a.open("gpiochip-none:0,gpiochip-none:1", 2, 1000));
    CHECK(std::string(a.error()).find("--strobe-lines: camera 0: GPIO chip gpiochip-none: cannot open: ") == 0);
    GpioStrobeCheck b;
    CHECK_FALSE(b.open("x:0,y:0,z:0", 2, 1000));
    CHECK(std::string(b.error()).find("camera 0:") != std::string::npos);
    GpioStrobeCheck c;
    CHECK_FALSE(c.open("x:0:1", 1, 1000));
    CHECK(std::string(c.error()).find("--strobe-lines: camera 0: GPIO line \"x:0:1\": expected CHIP:LINE") == 0);
  }

  TEST_CASE("mocapd with a strobe line on a missing chip exits 1 with one line, and counts strobe drops") {
    TempDir dir, frames;
    const std::string blob = dir.write("model.blob", write_blob(bar_model(16, 0.0, 1.5)));
    const std::vector<Mask> masks = bar_scene(0.5);
    frames.write("frame_000000_cam0.pgm", pgm_bytes(masks[0]));
    frames.write("frame_000000_cam1.pgm", pgm_bytes(masks[1]));
    const ProcessResult r = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path(),
                                        "--strobe-lines", "gpiochip-none:2,gpiochip-none:3"});
    CHECK(r.exit_code == 1);
    CHECK(r.out.empty());
    CHECK(split_lines(r.err).size() == 1);
    CHECK(r.err.find("mocapd: --strobe-lines: camera 0: GPIO chip gpiochip-none: cannot open: ") == 0);
    const ProcessResult ok = run_mocapd({"--blob", blob, "--camera", "files:" + frames.path()});
    CHECK(ok.exit_code == 0);
    CHECK(ok.err.find("\"estimate\":0,\"strobe\":0}") != std::string::npos);
  }
}
