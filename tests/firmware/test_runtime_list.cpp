// `mocapd --list` on the build host: exits 0 and reports GPIO chips and video devices — on a host
// without them, that there are none. The listing of real lines (names, consumers) is checked in
// the gpio-sim VM (firmware/hil/payloads/mocapd/run.sh, check-mocapd.py).
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "runtime_test_support.h"

using namespace mocap::test;

TEST_SUITE("runtime device list") {
  TEST_CASE("mocapd --list needs no blob and reports GPIO chips and video devices") {
    const ProcessResult r = run_mocapd({"--list"});
    CHECK(r.exit_code == 0);
    const std::vector<std::string> lines = split_lines(r.out);
    bool gpio = false, video = false;
    for (const std::string& l : lines) {
      CAPTURE(l);
      CHECK((l.rfind("gpio: ", 0) == 0 || l.rfind("video: ", 0) == 0 || l.rfind("  ", 0) == 0));
      gpio = gpio || l.rfind("gpio: ", 0) == 0;
      video = video || l.rfind("video: ", 0) == 0;
    }
    CHECK(gpio);
    CHECK(video);
  }
}
