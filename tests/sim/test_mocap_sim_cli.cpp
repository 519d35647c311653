// mocap-sim end to end: the files it writes read back, and bad input gives one line and exit 1.
#include <doctest/doctest.h>
#include <mocap/sim/exr.h>
#include <mocap/sim/pose_set.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>

namespace {

struct Run {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Run run(const std::string& arguments) {
  Run result;
  const std::string command = std::string(MOCAP_SIM_EXE) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

const std::string kData = MOCAP_DATA_DIR;

}  // namespace

TEST_SUITE("mocap-sim") {
  TEST_CASE("mocap-sim writes EXR files, a stream and a PNG that read back") {
    const std::string dir = "/tmp/mocap_test_cli_out";
    std::filesystem::remove_all(dir);
    const Run r = run("--rig " + kData + "/rigs/paper_2cam.toml --poses left-arm:3:5 --out " + dir +
                      " --depth --parts --stream " + dir + "/stream.bin --png " + dir + "/sil.png --threads 2 --quiet");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(r.output.find(dir + "/frame_000000_cam0.exr") != std::string::npos);
    const mocap::sim::ExrFrame frame = mocap::sim::read_exr(dir + "/frame_000002_cam1.exr");
    CHECK(frame.sequence == 2);
    CHECK(frame.camera.name == "cam_1");
    CHECK(frame.pose_joints == std::vector<std::string>{"upperarm01.L"});
    CHECK(frame.pose.size() == 7);
    CHECK(frame.image.depth_m.size() == 640u * 480u);
    CHECK(frame.image.part.size() == 640u * 480u);
    CHECK(frame.part_names.size() > 1);
    CHECK(std::filesystem::file_size(dir + "/stream.bin") == 32 + 3 * (24 + 7 * 4 + 2 * 640 * 480));
    CHECK(std::filesystem::file_size(dir + "/sil.png") > 100);
    std::filesystem::remove_all(dir);
  }

  TEST_CASE("mocap-sim help lists every option") {
    const Run r = run("--help");
    CHECK(r.exit_code == 0);
    for (const char* option : {"--rig", "--rig-unit", "--actor-position", "--up", "--facing", "--body", "--poses", "--frames",
                               "--out", "--depth", "--parts", "--noise", "--stream", "--png", "--png-frame", "--threads", "--body-shape"}) {
      CHECK(r.output.find(option) != std::string::npos);
    }
    // --poses names every pose-set kind, from the same table as the parser's error
    CHECK(r.output.find(mocap::sim::pose_set_kind_names()) != std::string::npos);
  }

  TEST_CASE("mocap-sim refuses a missing rig, malformed TOML and a bad pose set with one line") {
    const Run missing = run("--rig /nonexistent/rig.toml --poses left-arm:1 --png /tmp/x.png");
    CHECK(missing.exit_code == 1);
    CHECK(missing.output == "mocap-sim: /nonexistent/rig.toml: cannot open rig file\n");

    const std::string bad = "/tmp/mocap_test_cli_bad.toml";
    FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs("[cam_0]\nsize = [640 480]\n", f);
    std::fclose(f);
    const Run malformed = run("--rig " + bad + " --poses left-arm:1 --png /tmp/x.png");
    CHECK(malformed.exit_code == 1);
    CHECK(malformed.output.rfind("mocap-sim: " + bad + ":2: ", 0) == 0);
    CHECK(std::count(malformed.output.begin(), malformed.output.end(), '\n') == 1);
    std::remove(bad.c_str());

    const Run clip = run("--rig " + kData + "/rigs/paper_2cam.toml --poses bvh:/nonexistent/clip.bvh --png /tmp/x.png");
    CHECK(clip.exit_code == 1);
    CHECK(clip.output.find("/nonexistent/clip.bvh") != std::string::npos);
    CHECK(std::count(clip.output.begin(), clip.output.end(), '\n') == 1);

    const Run nothing = run("--rig " + kData + "/rigs/paper_2cam.toml --poses left-arm:1");
    CHECK(nothing.exit_code == 1);
    CHECK(nothing.output.find("nothing to write") != std::string::npos);
  }

  TEST_CASE("mocap-sim renders a shaped body and refuses a bad body shape with one line") {
    const std::string png = "/tmp/mocap_test_cli_shape.png";
    const Run shaped = run("--rig " + kData + "/rigs/paper_2cam.toml --poses left-arm:1 --png " + png +
                           " --body-shape height=1.1,girth=1.2 --quiet");
    INFO(shaped.output);
    CHECK(shaped.exit_code == 0);
    CHECK(std::filesystem::file_size(png) > 100);
    std::remove(png.c_str());
    const Run bad = run("--rig " + kData + "/rigs/paper_2cam.toml --poses left-arm:1 --png " + png + " --body-shape arms=2");
    CHECK(bad.exit_code == 1);
    CHECK(bad.output == "mocap-sim: body shape 'arms=2': 'arms' must be in [0.7, 1.4], found '2'\n");
    const Run missing = run("--rig " + kData + "/rigs/paper_2cam.toml --poses left-arm:1 --png " + png + " --body-shape /nonexistent/shape.json");
    CHECK(missing.exit_code == 1);
    CHECK(missing.output == "mocap-sim: /nonexistent/shape.json: cannot open body shape file\n");
  }
}
