#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The value after "\"key\": " in a flat JSON text (the first occurrence).
double json_number(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\": ");
  REQUIRE(at != std::string::npos);
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

// A scratch directory and a small left-arm blob in it, trained once per process (fixed mu and
// k_out: no validation, a few seconds); removed when the process ends.
struct Scratch {
  fs::path dir;
  Scratch() : dir(fs::temp_directory_path() / ("mocap_temporal_tools_" + std::to_string(std::random_device{}()))) {
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const fs::path& scratch() {
  static const Scratch s;
  static const bool trained = [] {
    const std::string train = std::string("'") + MOCAP_TRAIN_EXE + "' --poses left-arm:300:5 --mu 0.1 --k-out 10 "
                              "--threads 2 --quiet --out '" + (s.dir / "a.blob").string() + "' > '" +
                              (s.dir / "train.log").string() + "' 2>&1";
    return std::system(train.c_str()) == 0;
  }();
  REQUIRE(trained);
  return s.dir;
}

}  // namespace

TEST_SUITE("offline.temporal_tools") {
  TEST_CASE("mocap-eval --filter on a clip writes jitter and error with and without the filter to its JSON") {
    // Given a small blob and a 30 Hz arm motion
    const fs::path dir = scratch();
    const std::string json = (dir / "f.json").string();
    // When it is evaluated with the filter at an explicit config
    const std::string eval = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + (dir / "a.blob").string() +
                             "' --test left-arm-motion:60:2 --filter-config measurement_std=0.05,acceleration_psd=1 "
                             "--threads 2 --quiet --json '" + json + "' > '" + (dir / "f.log").string() + "' 2>&1";
    REQUIRE(std::system(eval.c_str()) == 0);
    // Then the JSON has the jitter of the estimates, of the filtered track and of the truth, the
    // filtered error and the config, and the filter lowered the jitter
    const std::string summary = read_text(json);
    INFO(summary);
    for (const char* field : {"\"filter_config\": \"measurement_std=0.05,acceleration_psd=1,max_gap_ms=100,smoothing_lag=1,"
                              "smoothing_acceleration_psd=11.2\"",
                              "\"frame_time_s\": 0.0333333", "\"mean_deg_filtered\"", "\"mean_geodesic_deg_filtered\"",
                              "\"jitter_deg_per_frame2\"", "\"jitter_deg_per_s2\"", "\"jitter_filtered_deg_per_s2\"",
                              "\"jitter_truth_deg_per_frame2\"", "\"jitter_truth_deg_per_s2\"", "\"filter_resets\": 1",
                              "\"smoothing_lag\": 1", "\"mean_deg_smoothed\"", "\"mean_geodesic_deg_smoothed\"",
                              "\"jitter_smoothed_deg_per_s2\""})
      CHECK(summary.find(field) != std::string::npos);
    CHECK(json_number(summary, "jitter_filtered_deg_per_frame2") < json_number(summary, "jitter_deg_per_frame2"));
    // and the one-frame smoothed track is steadier than the causal one and nearer the truth
    CHECK(json_number(summary, "jitter_smoothed_deg_per_s2") < json_number(summary, "jitter_filtered_deg_per_s2"));
    CHECK(json_number(summary, "mean_deg_smoothed") < json_number(summary, "mean_deg_filtered"));
    CHECK(json_number(summary, "jitter_truth_deg_per_frame2") < json_number(summary, "jitter_deg_per_frame2"));
  }

  TEST_CASE("mocap-eval --filter refuses a test set that is not a clip") {
    const fs::path dir = scratch();
    const fs::path log = dir / "nc.log";
    const std::string eval = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + (dir / "a.blob").string() +
                             "' --test left-arm:20:2 --filter --threads 2 --quiet > '" + log.string() + "' 2>&1";
    CHECK(std::system(eval.c_str()) != 0);
    CHECK(read_text(log).find("--filter: test set 'left-arm:20:2' is not a clip") != std::string::npos);
  }

  TEST_CASE("mocap-tune-filter chooses a config over a grid on a train clip and refuses a held-out clip for it") {
    const fs::path dir = scratch();
    // When a 2 × 2 grid runs on a train clip (the arm of cmu_02_01 at 30 Hz: 86 frames)
    const fs::path csv = dir / "grid.csv", out = dir / "grid.log";
    const std::string tune = std::string("'") + MOCAP_TUNE_FILTER_EXE + "' --blob '" + (dir / "a.blob").string() +
                             "' --clips " MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh --measurement-std 0.02,0.05 "
                             "--acceleration-psd 1,10 --threads 2 --csv '" + csv.string() + "' > '" + out.string() +
                             "' 2>&1";
    REQUIRE(std::system(tune.c_str()) == 0);
    // Then it prints its choice and writes one CSV row per config
    const std::string text = read_text(out);
    INFO(text);
    CHECK(text.find("86 frames at 30.0 Hz (stride 4)") != std::string::npos);
    CHECK(text.find("chosen: measurement_std=") != std::string::npos);
    const std::string rows = read_text(csv);
    CHECK(std::count(rows.begin(), rows.end(), '\n') == 5);
    // And a held-out clip is refused as soon as a grid would choose on it
    const fs::path refused = dir / "heldout.log";
    const std::string held = std::string("'") + MOCAP_TUNE_FILTER_EXE + "' --blob '" + (dir / "a.blob").string() +
                             "' --clips " MOCAP_DATA_DIR "/bvh/heldout/cmu_09_06_from_amc.bvh --acceleration-psd 1,10 > '" +
                             refused.string() + "' 2>&1";
    CHECK(std::system(held.c_str()) != 0);
    CHECK(read_text(refused).find("clips under heldout/ are evaluation-only") != std::string::npos);
  }

  TEST_CASE("mocap-tune-filter --max-jitter-ratio chooses the least filtered error among the configs that cut the jitter enough") {
    const fs::path dir = scratch();
    // When a grid from light to heavy smoothing runs with the ratio criterion
    const fs::path json_path = dir / "ratio.json", out = dir / "ratio.log";
    const double ratio = 0.6;
    const std::string tune = std::string("'") + MOCAP_TUNE_FILTER_EXE + "' --blob '" + (dir / "a.blob").string() +
                             "' --clips " MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh --measurement-std 0.02 "
                             "--acceleration-psd 0.1,0.3,1,3,10,30,100 --max-jitter-ratio 0.6 --threads 2 --json '" +
                             json_path.string() + "' > '" + out.string() + "' 2>&1";
    REQUIRE(std::system(tune.c_str()) == 0);
    const std::string json = read_text(json_path);
    INFO(read_text(out));
    // Then among the grid's rows (some cut the jitter to 0.6×, some not) ...
    std::string best_psd;
    double best_error = 1e300;
    int32_t admissible = 0, rows = 0;
    for (size_t at = json.find("{\"measurement_std\""); at != std::string::npos;
         at = json.find("{\"measurement_std\"", at + 1)) {
      const std::string row = json.substr(at, json.find('}', at) - at);
      ++rows;
      const bool cut = json_number(row, "jitter_filtered_deg_per_s2") <= ratio * json_number(row, "jitter_deg_per_s2");
      CHECK((row.find("\"admissible\": true") != std::string::npos) == cut);
      if (!cut) continue;
      ++admissible;
      if (json_number(row, "mean_geodesic_deg_filtered") < best_error) {
        best_error = json_number(row, "mean_geodesic_deg_filtered");
        const size_t p = row.find("\"acceleration_psd\": ") + 20;
        best_psd = row.substr(p, row.find(',', p) - p);
      }
    }
    REQUIRE(rows == 7);
    REQUIRE(admissible > 0);
    REQUIRE(admissible < rows);
    // ... it chose the one of least filtered error
    CHECK(json.find("\"config\": \"measurement_std=0.02,acceleration_psd=" + best_psd + ",") != std::string::npos);
  }

  TEST_CASE("mocap-tune-filter --speed plays a clip faster at the same frame rate") {
    const fs::path dir = scratch();
    // When a 120 Hz train clip runs at 30 Hz as it is and twice as fast
    auto run = [&](const char* speed) {
      const fs::path json_path = dir / (std::string("speed") + speed + ".json");
      const std::string tune = std::string("'") + MOCAP_TUNE_FILTER_EXE + "' --blob '" + (dir / "a.blob").string() +
                               "' --clips " MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh --speed " + speed +
                               " --threads 2 --json '" + json_path.string() + "' > '" + (dir / "speed.log").string() +
                               "' 2>&1";
      REQUIRE(std::system(tune.c_str()) == 0);
      return read_text(json_path);
    };
    const std::string normal = run("1"), fast = run("2");
    INFO(normal);
    INFO(fast);
    // Then the fast run has half the frames, each still 1/30 s, and its true motion accelerates
    // more: up to 2² = 4 times for smooth motion, less where the capture's own frame-to-frame
    // noise (which does not speed up) counts
    CHECK(json_number(fast, "frames") == doctest::Approx(std::floor((json_number(normal, "frames") + 1) / 2)).epsilon(0.02));
    CHECK(json_number(fast, "frame_time_s") == doctest::Approx(1.0 / 30).epsilon(1e-4));
    CHECK(json_number(normal, "frame_time_s") == doctest::Approx(1.0 / 30).epsilon(1e-4));
    const double ratio = json_number(fast, "jitter_truth_deg_per_s2") / json_number(normal, "jitter_truth_deg_per_s2");
    MESSAGE("truth jitter x" << ratio << " at twice the speed");
    CHECK(ratio > 2.0);
    CHECK(ratio < 4.5);
  }
}
