// The daemon end to end: the loop in-process on a blob from the host writer and a frame stream,
// and the mocapd binary (--help, --check, stdin and file sources, SIGINT).
#include <doctest/doctest.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "mocap/runtime/daemon.h"
#include "runtime_test_support.h"

using namespace mocap;
using namespace mocap::test;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct BarBlob {
  std::vector<uint8_t> bytes;
  BlobView blob;
  BarBlob() : bytes(write_blob(bar_model(64, 0.0, 1.5))) {
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
  }
};

// The angle between the rotation about z by `angle_rad` and the quaternion q = (w, x, y, z).
double rotation_error_deg(const std::vector<double>& q, double angle_rad) {
  REQUIRE(q.size() == 4);
  const double dot = std::abs(q[0] * std::cos(angle_rad / 2) + q[3] * std::sin(angle_rad / 2));
  return 2 * std::acos(std::min(1.0, dot)) * 180 / kPi;
}

// Runs the daemon loop in this process over `stream` with a free-running soft trigger; returns
// the JSON lines it wrote.
struct LoopRun {
  DaemonExit exit = DaemonExit::kError;
  RuntimeCounters counters;
  std::string error;
  std::vector<std::string> lines;
};

LoopRun run_loop(const std::vector<uint8_t>& stream, uint64_t max_triggers = 0, bool filter = false) {
  static BarBlob model;
  TempDir dir;
  const int in = ::open(dir.write("stream", stream).c_str(), O_RDONLY);
  const int out = ::open(dir.file("out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  REQUIRE(in >= 0);
  REQUIRE(out >= 0);
  auto estimator = std::make_unique<Estimator>();
  EstimatorConfig config;
  config.filter = filter;
  // The soft trigger runs on the wall clock: under a loaded emulator two triggers can be more than
  // the default 100 ms apart, which would restart the track; only sequence gaps may here.
  config.kalman.max_gap_ns = 10'000'000'000ull;
  REQUIRE(estimator->init(model.blob, config).ok());
  PoseLayout layout;
  REQUIRE(pose_layout_from_blob(model.blob, layout));
  StreamCameraSource source(in, "stream");
  REQUIRE_MESSAGE(source.open(), source.error());
  SoftTrigger trigger(0.0);
  FdPoseOutput output(out);
  DaemonLoopConfig loop;
  loop.max_triggers = max_triggers;
  loop.sync.camera_count = 2;
  auto daemon = std::make_unique<Daemon>(trigger, source, *estimator, layout, output, loop);
  const volatile std::sig_atomic_t stop = 0;
  LoopRun result;
  result.exit = daemon->run(&stop);
  result.counters = daemon->counters();
  result.error = daemon->error();
  ::close(in);
  ::close(out);
  result.lines = read_lines(dir.file("out"));
  return result;
}

StreamRecord blank_record(uint64_t sequence) {
  StreamRecord r = bar_record(sequence, 0.5);
  for (Mask& m : r.masks) std::fill(m.pixels.begin(), m.pixels.end(), 0);
  return r;
}

}  // namespace

TEST_SUITE("runtime daemon loop") {
  TEST_CASE("the daemon writes one JSON line per trigger with the right pose for each frame set") {
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 12; ++i) records.push_back(bar_record(i, 0.1 + 0.11 * static_cast<double>(i)));
    const LoopRun run = run_loop(frame_stream_bytes(records));
    CHECK(run.exit == DaemonExit::kInputEnded);
    REQUIRE(run.lines.size() == records.size());
    for (size_t i = 0; i < records.size(); ++i) {
      const std::string& line = run.lines[i];
      CAPTURE(line);
      CHECK(json_string(line, "status") == "ok");
      CHECK(json_number(line, "sequence") == static_cast<double>(i));
      CHECK(json_number(line, "frame_sequence") == static_cast<double>(i));
      CHECK(json_string(line, "name") == "bar");
      CHECK(json_array(line, "pose").size() == 6);
      CHECK(json_number(line, "confidence") > 0.5);
      CHECK(rotation_error_deg(json_array(line, "q"), records[i].pose[0]) < 3.0);
    }
    CHECK(run.counters.triggers == 12);
    CHECK(run.counters.poses == 12);
    CHECK(run.counters.frames == 24);
    CHECK(run.counters.latency.count() == 12);
  }

  TEST_CASE("with the filter on, each line from the second trigger on also carries the one before, smoothed") {
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 12; ++i) records.push_back(bar_record(i, 0.1 + 0.11 * static_cast<double>(i)));
    const LoopRun run = run_loop(frame_stream_bytes(records), 0, true);
    REQUIRE(run.lines.size() == records.size());
    for (size_t i = 0; i < records.size(); ++i) {
      const std::string& line = run.lines[i];
      CAPTURE(line);
      // The default smoothing_lag of 1: the previous trigger, with its own joints and pose
      const size_t at = line.find("\"smoothed\":{");
      REQUIRE((at != std::string::npos) == (i > 0));
      if (i > 0) {
        const std::string smoothed = line.substr(at);
        CHECK(json_number(smoothed, "sequence") == static_cast<double>(i - 1));
        CHECK(json_number(smoothed, "trigger_ns") == json_number(run.lines[i - 1], "trigger_ns"));
        const std::vector<double> pose = json_array(smoothed, "pose"), q = json_array(smoothed, "q");
        REQUIRE(pose.size() == 6);
        REQUIRE(q.size() == 4);
        // its joint is its pose's rotation (about z for the bar),
        const double angle = std::atan2(pose[1], pose[0]);
        CHECK(q[0] == doctest::Approx(std::cos(angle / 2)).epsilon(1e-4));
        CHECK(q[3] == doctest::Approx(std::sin(angle / 2)).epsilon(1e-4));
        // and, the bar turning one way, the later frame draws it on from that trigger's causal pose
        const std::vector<double> causal = json_array(run.lines[i - 1], "pose");
        CHECK(angle >= std::atan2(causal[1], causal[0]) - 1e-6);
      }
    }
  }

  TEST_CASE("a lost frame set and an empty silhouette give counted drop lines without a pose") {
    std::vector<StreamRecord> records;
    for (uint64_t s : {0, 1, 2, 4, 5}) records.push_back(bar_record(s, 0.3 + 0.1 * static_cast<double>(s)));
    records.push_back(blank_record(6));
    records.push_back(bar_record(7, 1.0));
    const LoopRun run = run_loop(frame_stream_bytes(records), 0, true);
    CHECK(run.exit == DaemonExit::kInputEnded);
    REQUIRE(run.lines.size() == 8);
    const char* expected[] = {"ok", "ok", "ok", "missing_frame", "ok", "ok", "empty_silhouette", "ok"};
    for (size_t i = 0; i < 8; ++i) {
      CAPTURE(run.lines[i]);
      CHECK(json_number(run.lines[i], "sequence") == static_cast<double>(i));
      CHECK(json_string(run.lines[i], "status") == expected[i]);
      const bool pose = std::string(expected[i]) == "ok";
      CHECK((run.lines[i].find("\"pose\"") != std::string::npos) == pose);
      CHECK((run.lines[i].find("\"q\"") != std::string::npos) == pose);
    }
    CHECK(json_string(run.lines[6], "reason").find("camera") != std::string::npos);
    // The filter restarts after each gap: a pose after a drop is never a continuation of a stale track.
    CHECK(run.lines[4].find("\"filter_reset\":true") != std::string::npos);
    CHECK(run.lines[7].find("\"filter_reset\":true") != std::string::npos);
    CHECK(run.counters.triggers == 8);
    CHECK(run.counters.poses == 6);
    CHECK(run.counters.drops_missing == 1);
    CHECK(run.counters.drops_estimate == 1);
    CHECK(run.counters.triggers ==
          run.counters.poses + run.counters.drops_missing + run.counters.drops_late +
              run.counters.drops_mismatched + run.counters.drops_estimate);
  }

  TEST_CASE("the daemon stops after the configured number of triggers") {
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 6; ++i) records.push_back(bar_record(i, 0.5));
    const LoopRun run = run_loop(frame_stream_bytes(records), 4);
    CHECK(run.exit == DaemonExit::kFrameLimit);
    CHECK(run.lines.size() == 4);
    CHECK(run.counters.triggers == 4);
  }

  TEST_CASE("a truncated stream ends the run with a counted source error after the complete records") {
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 3; ++i) records.push_back(bar_record(i, 0.5));
    std::vector<uint8_t> bytes = frame_stream_bytes(records);
    bytes.resize(bytes.size() - 100);
    const LoopRun run = run_loop(bytes);
    CHECK(run.exit == DaemonExit::kError);
    CHECK(run.counters.source_errors == 1);
    CHECK(run.error.find("stream: truncated frame set record") == 0);
    CHECK(run.lines.size() == 2);
  }
}

TEST_SUITE("runtime mocapd binary") {
  TEST_CASE("mocapd --help lists every option and exits 0") {
    const ProcessResult r = run_mocapd({"--help"});
    CHECK(r.exit_code == 0);
    for (const char* option : {"--blob", "--check", "--trigger soft[:RATE_HZ]", "--camera stdin",
                               "files:DIR[:PATTERN]", "--frames N", "--filter on|off", "--continuity on|off", "--smoothing-lag N", "--output stdout",
                               "--sync-window-ms", "--method", "--cpu N", "--rt-priority P"})
      CHECK_MESSAGE(r.out.find(option) != std::string::npos, option);
  }

  TEST_CASE("a bad option is a usage error with exit code 2") {
    const ProcessResult r = run_mocapd({"--blob", "x.blob", "--trigger", "soft:fast"});
    CHECK(r.exit_code == 2);
    CHECK(r.err == "mocapd: --trigger soft:fast: RATE_HZ must be a number in 0..1000000 (0 = free-run)\n");
    CHECK(run_mocapd({"--camera", "stdin"}).exit_code == 2);  // no --blob
    CHECK(run_mocapd({"--bogus", "1"}).exit_code == 2);
    // The filter's options are spelled as in every tool: --filter on|off, --smoothing-lag N.
    const ProcessResult filter = run_mocapd({"--blob", "x.blob", "--filter", "yes"});
    CHECK(filter.exit_code == 2);
    CHECK(filter.err == "mocapd: --filter yes: expected on or off\n");
    const ProcessResult lag = run_mocapd({"--blob", "x.blob", "--smoothing-lag", "-1"});
    CHECK(lag.exit_code == 2);
    CHECK(lag.err == "mocapd: --smoothing-lag -1: expected 0.." + std::to_string(kMaxSmoothingLag) + " frames\n");
  }

  TEST_CASE("mocapd --check prints the summary of a valid blob and exits 0") {
    TempDir dir;
    const BarBlob model;
    const std::string path = dir.write("model.blob", model.bytes);
    const ProcessResult r = run_mocapd({"--blob", path, "--check"});
    CHECK(r.exit_code == 0);
    CHECK(r.err.empty());
    for (const char* line : {"n: 64", "m: 2", "S: 60", "d: 2", "P: 6", "k: 8", "k_out: 4",
                             "pose_encoding: rot6d", "protocol: synthetic-bar",
                             "joints: 1 active of 2: bar", "cameras: cam_0 200x160, cam_1 200x160",
                             "default_method: oos", "parts: none", "manifold: aligned",
                             "body_shape: height=1 arms=1 legs=1 shoulders=1 girth=1", "mask_cleanup: none", "outline_px: +0", "root: none"})
      CHECK_MESSAGE(r.out.find(std::string(line) + "\n") != std::string::npos, line);
    CHECK(r.out.find("sections: packed_images ") != std::string::npos);
    CHECK(r.out.find("total_size: " + std::to_string(model.bytes.size()) + " bytes") != std::string::npos);
  }

  TEST_CASE("mocapd --check names the blob's default method and each part's joints") {
    TempDir dir;
    const std::string path = dir.write("parts.blob", write_blob(two_bar_model(40, 0.1, 1.5, 7)));
    const ProcessResult r = run_mocapd({"--blob", path, "--check"});
    CHECK(r.exit_code == 0);
    CHECK(r.err.empty());
    for (const char* line : {"default_method: part-knn", "parts: 2", "part 0: 1 joint: left",
                             "part 1: 1 joint: right"})
      CHECK_MESSAGE(r.out.find(std::string(line) + "\n") != std::string::npos, line);

    BlobContents joined = two_bar_model(40, 0.1, 1.5, 7);
    join_two_bar_parts(joined, true);
    const std::string joined_path = dir.write("joined.blob", write_blob(joined));
    const ProcessResult one = run_mocapd({"--blob", joined_path, "--check"});
    CHECK(one.exit_code == 0);
    CHECK(one.out.find("parts: 1\npart 0: 2 joints: left, right\n") != std::string::npos);
  }

  TEST_CASE("mocapd --check prints the body shape a blob was trained for") {
    TempDir dir;
    BlobContents model = two_bar_model(40, 0.1, 1.5, 7);
    const float shape[kBlobBodyShapeFactors] = {1.05f, 0.95f, 1.2f, 1.1f, 0.85f};
    std::copy(shape, shape + kBlobBodyShapeFactors, model.metadata.body_shape);
    const std::string path = dir.write("shaped.blob", write_blob(model));
    const ProcessResult r = run_mocapd({"--blob", path, "--check"});
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("body_shape: height=1.05 arms=0.95 legs=1.2 shoulders=1.1 girth=0.85\n") != std::string::npos);
  }

  TEST_CASE("mocapd --check says when a blob was trained without the aligned manifold") {
    TempDir dir;
    BlobContents model = two_bar_model(40, 0.1, 1.5, 7);
    model.d = 0;
    model.kernel_weights.clear();
    model.training_embedding.clear();
    model.eigenvalues.clear();
    model.metadata.default_method = static_cast<uint32_t>(EstimateMethod::kPartKnn);
    const std::string path = dir.write("no_manifold.blob", write_blob(model));
    const ProcessResult r = run_mocapd({"--blob", path, "--check"});
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("d: 0\nmanifold: none (trained without it: no oos)\n") != std::string::npos);
    CHECK(r.out.find("default_method: part-knn\n") != std::string::npos);
  }

  TEST_CASE("mocapd --check rejects corrupt, truncated and missing blobs with one line and exit 1") {
    TempDir dir;
    const BarBlob model;
    std::vector<uint8_t> flipped = model.bytes;
    flipped[flipped.size() / 2] ^= 0x10;
    std::vector<uint8_t> truncated(model.bytes.begin(), model.bytes.begin() + static_cast<long>(model.bytes.size() / 2));
    std::vector<uint8_t> not_blob(model.bytes.size(), 'x');
    const std::string paths[] = {dir.write("flipped.blob", flipped), dir.write("truncated.blob", truncated),
                                 dir.write("garbage.blob", not_blob)};
    for (const std::string& path : paths) {
      CAPTURE(path);
      const ProcessResult r = run_mocapd({"--blob", path, "--check"});
      CHECK(r.exit_code == 1);
      CHECK(r.out.empty());
      CHECK(r.err.find("mocapd: " + path + ": invalid blob: ") == 0);
      CHECK(split_lines(r.err).size() == 1);
    }
    const ProcessResult missing = run_mocapd({"--blob", dir.file("none.blob"), "--check"});
    CHECK(missing.exit_code == 1);
    CHECK(missing.err.find("none.blob") != std::string::npos);
    CHECK(split_lines(missing.err).size() == 1);
  }

  TEST_CASE("mocapd reads a stream on stdin and writes one JSON line per frame set, counters on stderr") {
    TempDir dir;
    const BarBlob model;
    const std::string path = dir.write("model.blob", model.bytes);
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 10; ++i) records.push_back(bar_record(i, 0.2 + 0.1 * static_cast<double>(i)));
    const ProcessResult r = run_mocapd({"--blob", path, "--camera", "stdin", "--filter", "off"},
                                       frame_stream_bytes(records));
    CHECK(r.exit_code == 0);
    const std::vector<std::string> lines = split_lines(r.out);
    REQUIRE(lines.size() == 10);
    for (size_t i = 0; i < lines.size(); ++i)
      CHECK(rotation_error_deg(json_array(lines[i], "q"), records[i].pose[0]) < 3.0);
    const std::vector<std::string> err = split_lines(r.err);
    REQUIRE(!err.empty());
    CHECK(json_number(err.back(), "poses") == 10);
    CHECK(json_number(err.back(), "triggers") == 10);
  }

  TEST_CASE("mocapd pinned to a CPU at real-time priority estimates as before, or names what the system refused") {
    TempDir dir;
    const BarBlob model;
    const std::string path = dir.write("model.blob", model.bytes);
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 10; ++i) records.push_back(bar_record(i, 0.2 + 0.1 * static_cast<double>(i)));
    const ProcessResult r = run_mocapd({"--blob", path, "--camera", "stdin", "--filter", "off", "--cpu", "0",
                                        "--rt-priority", "10"},
                                       frame_stream_bytes(records));
    if (geteuid() == 0) {
      // root may do both: the same ten poses
      CHECK_MESSAGE(r.exit_code == 0, r.err);
      const std::vector<std::string> lines = split_lines(r.out);
      REQUIRE(lines.size() == 10);
      for (size_t i = 0; i < lines.size(); ++i)
        CHECK(rotation_error_deg(json_array(lines[i], "q"), records[i].pose[0]) < 3.0);
    } else {
      // anyone else may be refused (no CAP_SYS_NICE or memlock limit): one line, exit 1, no pose
      CHECK(r.exit_code == 1);
      CHECK(r.out.empty());
      CHECK(r.err.find("--rt-priority 10: ") != std::string::npos);
    }
    // An out-of-range value is a usage error
    const ProcessResult bad = run_mocapd({"--blob", path, "--rt-priority", "100"});
    CHECK(bad.exit_code == 2);
    CHECK(bad.err == "mocapd: --rt-priority 100: expected an integer in 0..99\n");
  }

  TEST_CASE("mocapd reads PGM frame files at a soft trigger rate") {
    TempDir frames_dir, dir;
    const BarBlob model;
    const std::string path = dir.write("model.blob", model.bytes);
    for (int32_t i = 0; i < 5; ++i) {
      const std::vector<Mask> masks = bar_scene(0.3 + 0.2 * i);
      for (int32_t c = 0; c < 2; ++c) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06d_cam%d.pgm", i, c);
        frames_dir.write(name, pgm_bytes(masks[static_cast<size_t>(c)]));
      }
    }
    const ProcessResult r = run_mocapd({"--blob", path, "--camera", "files:" + frames_dir.path(),
                                        "--trigger", "soft:20", "--sync-window-ms", "1000"});
    CHECK(r.exit_code == 0);
    const std::vector<std::string> lines = split_lines(r.out);
    const std::vector<std::string> err = split_lines(r.err);
    REQUIRE(!err.empty());
    // A loaded machine (qemu, parallel tests) may miss a 50 ms deadline; the skipped trigger's
    // frame set is then discarded as stale. Every frame set is accounted for either way.
    CHECK(lines.size() + static_cast<size_t>(json_number(err.back(), "triggers_missed")) == 5);
    REQUIRE(lines.size() >= 1);
    for (const std::string& line : lines) {
      CAPTURE(line);
      CHECK(json_string(line, "status") == "ok");
      const double frame = json_number(line, "frame_sequence");
      CHECK(rotation_error_deg(json_array(line, "q"), 0.3 + 0.2 * frame) < 3.0);
    }
  }

  TEST_CASE("mocapd refuses a camera source whose camera count differs from the blob") {
    TempDir dir;
    const BarBlob model;
    const std::string path = dir.write("model.blob", model.bytes);
    StreamRecord one = bar_record(0, 0.5);
    one.masks.resize(1);
    const ProcessResult r = run_mocapd({"--blob", path}, frame_stream_bytes({one}));
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("camera source stdin has 1 cameras, the blob " + path + " was trained for 2") !=
          std::string::npos);
  }

  TEST_CASE("mocapd refuses frames of another size than the blob's rig at start-up") {
    TempDir dir;
    const BarBlob model;
    const std::string path = dir.write("model.blob", model.bytes);
    StreamRecord small = bar_record(0, 0.5);
    small.masks = bar_scene(0.5, 100, 80);
    const ProcessResult r = run_mocapd({"--blob", path}, frame_stream_bytes({small}));
    CHECK(r.exit_code == 1);
    CHECK(r.err == "mocapd: camera source stdin: camera 0 delivers 100x80 frames, the blob's rig camera "
                   "cam_0 is 200x160\n");
  }

  TEST_CASE("mocapd runs the blob's default method, part-knn on a blob with parts, and refuses it on one without") {
    TempDir dir;
    const std::string parts_path = dir.write("parts.blob", write_blob(two_bar_model(120, 0.1, 1.5, 77)));
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 6; ++i) {
      StreamRecord r;
      r.sequence = i;
      r.timestamp_ns = i * 33'333'333ull;
      const double a = 0.3 + 0.17 * static_cast<double>(i), b = 1.3 - 0.15 * static_cast<double>(i);
      r.pose = {static_cast<float>(a), static_cast<float>(b)};
      r.masks = two_bar_scene(a, b);
      records.push_back(r);
    }
    const std::vector<uint8_t> stream = frame_stream_bytes(records);
    const auto poses = [&](std::vector<std::string> args) {
      args.insert(args.end(), {"--blob", parts_path, "--camera", "stdin", "--filter", "off"});
      const ProcessResult r = run_mocapd(args, stream);
      CHECK(r.exit_code == 0);
      std::vector<std::vector<double>> out;
      for (const std::string& line : split_lines(r.out)) out.push_back(json_array(line, "pose"));
      return out;
    };
    const auto by_default = poses({});
    const auto part_knn = poses({"--method", "part-knn"});
    const auto image_knn = poses({"--method", "image-knn"});
    REQUIRE(by_default.size() == records.size());
    CHECK(by_default == part_knn);
    CHECK(by_default != image_knn);
    for (size_t i = 0; i < records.size(); ++i) {
      REQUIRE(by_default[i].size() == 12);
      CHECK(std::abs(std::atan2(by_default[i][1], by_default[i][0]) - records[i].pose[0]) * 180 / kPi < 2.0);
      CHECK(std::abs(std::atan2(by_default[i][7], by_default[i][6]) - records[i].pose[1]) * 180 / kPi < 2.0);
    }

    const BarBlob model;  // no parts
    const std::string path = dir.write("model.blob", model.bytes);
    const ProcessResult r = run_mocapd({"--blob", path, "--method", "part-knn"}, frame_stream_bytes({bar_record(0, 0.5)}));
    CHECK(r.exit_code == 1);
    CHECK(r.out.empty());
    CHECK(r.err.find("mocapd: " + path + ": estimator: config.method (part-knn needs a blob with parts)") == 0);
  }

  TEST_CASE("SIGINT stops a waiting mocapd cleanly and it prints its counters") {
    TempDir dir;
    const BarBlob model;
    const std::string path = dir.write("model.blob", model.bytes);
    std::vector<StreamRecord> records;
    for (uint64_t i = 0; i < 3; ++i) records.push_back(bar_record(i, 0.5));
    const std::vector<uint8_t> stream = frame_stream_bytes(records);
    int in[2], out[2];
    REQUIRE(::pipe(in) == 0);
    REQUIRE(::pipe(out) == 0);
    const std::string err_path = dir.file("stderr");
    std::vector<std::string> words = mocapd_command();
    // Free-running, so that no frame set can be skipped on a loaded machine: mocapd reads the
    // three, then blocks reading stdin when the signal comes.
    for (const char* a : {"--blob", path.c_str(), "--trigger", "soft"}) words.emplace_back(a);
    std::vector<char*> argv;
    for (std::string& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(in[0], 0);
      ::dup2(out[1], 1);
      ::dup2(err, 2);
      ::close(in[1]);
      ::close(out[0]);
      ::execvp(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    REQUIRE(::write(in[1], stream.data(), stream.size()) == static_cast<ssize_t>(stream.size()));
    // Read until three lines came: mocapd then blocks on stdin, which stays open.
    std::string text;
    for (int32_t spins = 0; spins < 600 && std::count(text.begin(), text.end(), '\n') < 3; ++spins) {
      pollfd p{out[0], POLLIN, 0};
      if (::poll(&p, 1, 100) > 0) {
        char buf[4096];
        const ssize_t n = ::read(out[0], buf, sizeof buf);
        if (n <= 0) break;
        text.append(buf, static_cast<size_t>(n));
      }
    }
    CHECK(std::count(text.begin(), text.end(), '\n') == 3);
    ::kill(pid, SIGINT);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(in[1]);
    ::close(out[0]);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    const std::vector<std::string> err = read_lines(err_path);
    REQUIRE(!err.empty());
    CHECK(err.back().find("{\"counters\":") == 0);
    CHECK(json_number(err.back(), "poses") == 3);
  }
}
