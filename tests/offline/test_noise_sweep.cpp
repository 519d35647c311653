// The robustness sweep (noise_sweep.h): ROC AUC arithmetic, the level list, and a small sweep on a
// model trained from rendered silhouettes.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "mocap/offline/align.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/noise_sweep.h"
#include "mocap/offline/silhouette_noise.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/error.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"
#include "offline_test_support.h"

using namespace mocap::offline;

namespace {

// A small left-arm model (paper rig, 300 poses, mu fixed: no validation, to stay short), trained
// once for the tests below.
const std::vector<uint8_t>& small_blob() {
  static const std::vector<uint8_t> bytes = [] {
    const mocap::sim::Rig rig = mocap::sim::load_rig(MOCAP_DATA_DIR "/rigs/paper_2cam.toml");
    const mocap::sim::Body body = mocap::sim::load_body(mocap::sim::default_body_path());
    const TrainingSet train = render_training_set(rig, body, mocap::sim::make_pose_set("left-arm:300:5", body), 2, false);
    test::TestModelOptions options;
    options.mu = 0.1;
    return test::train_test_blob(train, rig, body, options);
  }();
  return bytes;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

TEST_SUITE("offline.noise_sweep") {
  TEST_CASE("the ROC AUC is 1 for separated scores, 0.5 for equal ones and counts ties as one half") {
    CHECK(roc_auc({3, 4, 5}, {0, 1, 2}) == doctest::Approx(1.0));
    CHECK(roc_auc({0, 1, 2}, {3, 4, 5}) == doctest::Approx(0.0));
    CHECK(roc_auc({1, 1}, {1, 1, 1}) == doctest::Approx(0.5));
    // Pairs (positive, negative): (2,1) win, (2,3) loss, (3,1) win, (3,3) tie: 2.5 of 4.
    CHECK(roc_auc({2, 3}, {1, 3}) == doctest::Approx(0.625));
    CHECK_THROWS_AS(roc_auc({}, {1}), mocap::sim::Error);
  }

  TEST_CASE("the default levels are flips, erosion, dilation, blobs, holes, speckle, outline flips and camera error, clean first, and a level list names what it rejects") {
    const std::vector<NoiseLevel> levels = default_noise_levels(3);
    REQUIRE(levels.size() == 26);
    CHECK(levels[0].kind == "clean");
    CHECK(levels[0].spec.empty());
    int32_t flips = 0, morphology = 0, blobs = 0, camera = 0, segmenter = 0;
    for (const NoiseLevel& l : levels) {
      flips += l.kind == "flips_box" || l.kind == "flips_tile";
      morphology += l.kind == "erode" || l.kind == "dilate";
      blobs += l.kind == "blobs";
      camera += l.kind == "camera_deg";
      segmenter += l.kind == "holes" || l.kind == "speckle" || l.kind == "outline_flips";
    }
    CHECK(segmenter == 6);
    CHECK(flips == 8);
    CHECK(morphology == 6);
    CHECK(blobs == 3);
    CHECK(camera == 2);
    const std::vector<NoiseLevel> parsed = parse_noise_levels("flips_tile:0.05,blobs:20,camera_deg:1,holes:3,speckle:20,outline_flips:0.05", 7);
    REQUIRE(parsed.size() == 7);
    CHECK(parsed[4].spec == "holes=3,seed=7");
    CHECK(parsed[5].spec == "speckle=20,seed=7");
    CHECK(parsed[6].spec == "outline_flips=0.05,seed=7");
    CHECK_THROWS_WITH_AS(parse_noise_levels("holes:2.5"), doctest::Contains("holes:2.5"), mocap::sim::Error);
    CHECK(parsed[1].spec == "flips=0.05,seed=7");
    CHECK(parsed[1].flips_on == NoiseTarget::kTile);
    CHECK(parsed[2].spec == "blobs=2,blob_radius=20,seed=7");
    CHECK(parsed[3].spec == "jitter_deg=1,seed=7");
    CHECK_THROWS_WITH_AS(parse_noise_levels("smudge:3"), doctest::Contains("smudge"), mocap::sim::Error);
    CHECK_THROWS_WITH_AS(parse_noise_levels("erode:1.5"), doctest::Contains("erode:1.5"), mocap::sim::Error);
    CHECK_THROWS_WITH_AS(parse_noise_levels("flips_box"), doctest::Contains("kind:level"), mocap::sim::Error);
  }

  TEST_CASE("training noise puts one kind at a drawn level on the given share of the samples, spread evenly, and refuses what is no segmentation error") {
    const mocap::sim::NoiseSpec spec = mocap::sim::parse_noise_spec("erode=2,dilate=2,speckle=3,seed=5");
    const std::vector<mocap::sim::NoiseSpec> noise = training_noise(spec, 0.25, 400);
    REQUIRE(noise.size() == 400);
    int32_t noisy = 0, erode[3] = {}, dilate[3] = {}, speckle = 0;
    for (size_t i = 0; i < noise.size(); ++i) {
      const mocap::sim::NoiseSpec& n = noise[i];
      const int32_t kinds = (n.erode_px > 0) + (n.dilate_px > 0) + (n.speckle_count > 0);
      CHECK(kinds == (i % 4 == 3 ? 1 : 0));  // every fourth sample, exactly one kind
      noisy += kinds;
      erode[n.erode_px] += n.erode_px > 0;
      dilate[n.dilate_px] += n.dilate_px > 0;
      speckle += n.speckle_count == 3;
      CHECK(n.flip_fraction == 0);
    }
    CHECK(noisy == 100);
    // About a third of each kind, and both radii of erosion and dilation
    CHECK(erode[1] + erode[2] > 20);
    CHECK(dilate[1] + dilate[2] > 20);
    CHECK(speckle > 20);
    CHECK(erode[1] > 5);
    CHECK(erode[2] > 5);
    CHECK(training_noise(spec, 0.25, 400)[3].erode_px == noise[3].erode_px);  // seeded
    CHECK_THROWS_WITH_AS(training_noise(mocap::sim::parse_noise_spec("jitter_deg=1"), 0.5, 10),
                         doctest::Contains("camera jitter"), mocap::sim::Error);
    CHECK_THROWS_WITH_AS(training_noise(mocap::sim::parse_noise_spec("seed=3"), 0.5, 10),
                         doctest::Contains("no image noise kind"), mocap::sim::Error);
    CHECK_THROWS_WITH_AS(training_noise(spec, 0, 10), doctest::Contains("--train-noise-fraction"), mocap::sim::Error);
  }

  TEST_CASE("a small sweep on rendered silhouettes: noise raises the error, lowers the confidence, and is reproducible") {
    // Given a small left-arm model and its rig
    const mocap::sim::Rig rig = mocap::sim::load_rig(MOCAP_DATA_DIR "/rigs/paper_2cam.toml");
    const mocap::sim::Body body = mocap::sim::load_body(mocap::sim::default_body_path());
    const std::vector<uint8_t>& bytes = small_blob();
    mocap::BlobView blob;
    REQUIRE(mocap::open_blob(bytes.data(), bytes.size(), blob).ok());
    const mocap::sim::PoseSet test_poses = mocap::sim::make_pose_set("left-arm:30:6", body);
    const std::vector<NoiseLevel> levels = parse_noise_levels("flips_tile:0.1,dilate:3,camera_deg:2", 3);

    // When the sweep runs with both methods
    const std::vector<NoiseSweep> sweeps = run_noise_sweep(
        blob, rig, body, test_poses, levels, {EvalMethod::kOutOfSample, EvalMethod::kImageKnn}, 2, false);

    // Then there is one row per level and method, clean first, with per-frame data
    REQUIRE(sweeps.size() == 2);
    for (const NoiseSweep& sweep : sweeps) {
      CAPTURE(sweep.method);
      REQUIRE(sweep.rows.size() == 4);
      const NoiseSweepRow& clean = sweep.rows[0];
      const NoiseSweepRow& flips = sweep.rows[1];
      CHECK(clean.mean_ratio == doctest::Approx(1.0));
      CHECK(clean.error_deg.size() == 30);
      CHECK(clean.confidence.size() == 30);
      // 10 % tile flips: every frame is far from the training images, and the confidence says so
      CHECK(flips.mean_confidence < 0.5 * clean.mean_confidence);
      CHECK(flips.auc_noisy > 0.95);
      CHECK(flips.mean_deg > clean.mean_deg);
      for (const NoiseSweepRow& row : sweep.rows) {
        CHECK(row.max_deg >= row.p95_deg);
        CHECK(row.p95_deg >= 0.0);
      }
      const std::string json = noise_sweep_json(sweep);
      CHECK(json.find("\"auc_noisy\"") != std::string::npos);
      CHECK(json.find("\"auc_error10_pooled\"") != std::string::npos);
      CHECK(json.find("\"kind\": \"camera_deg\"") != std::string::npos);
    }
    // And the same levels give the same numbers again (seeded noise, deterministic estimator)
    const std::vector<NoiseSweep> again =
        run_noise_sweep(blob, rig, body, test_poses, {levels[0], levels[1]}, {EvalMethod::kOutOfSample}, 2, false);
    CHECK(again[0].rows[1].error_deg == sweeps[0].rows[1].error_deg);
    CHECK(again[0].rows[1].confidence == sweeps[0].rows[1].confidence);
  }

  TEST_CASE("mocap-eval --noise-sweep writes the table, the AUCs inside each method's JSON object, the CSV and the figures") {
    // Given the small model as a blob file
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "mocap_test_noise_sweep_cli";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::vector<uint8_t>& bytes = small_blob();
    std::ofstream(dir / "a.blob", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                           static_cast<std::streamsize>(bytes.size()));
    // When the tool runs a two-level sweep with both methods
    const std::string command = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + (dir / "a.blob").string() +
                                "' --test left-arm:12:6 --method oos --method image-knn --threads 2 --quiet "
                                "--noise-sweep flips_tile:0.1 --json '" + (dir / "a.json").string() +
                                "' --noise-sweep-dir '" + (dir / "sweep").string() + "' > '" +
                                (dir / "eval.log").string() + "' 2>&1";
    REQUIRE_MESSAGE(std::system(command.c_str()) == 0, read_text(dir / "eval.log"));
    // Then each method's object carries its sweep with the AUCs, and the files are there
    const std::string json = read_text(dir / "a.json");
    CHECK(json.find("\"method\": \"oos\", \"kind\": \"flips_tile\"") != std::string::npos);
    CHECK(json.find("\"method\": \"image-knn\", \"kind\": \"flips_tile\"") != std::string::npos);
    CHECK(json.find("\"auc_noisy\": ") != std::string::npos);
    CHECK(json.find("\"auc_error10_pooled\": ") != std::string::npos);
    CHECK(read_text(dir / "eval.log").find("noise sweep, oos") != std::string::npos);
    for (const char* method : {"oos", "image-knn"}) {
      const std::string csv = read_text(dir / "sweep" / method / "noise_sweep.csv");
      CHECK(std::count(csv.begin(), csv.end(), '\n') == 3);  // header, clean, flips_tile 0.1
      CHECK(std::filesystem::file_size(dir / "sweep" / method / "roc_noisy.png") > 1000);
      CHECK(std::filesystem::file_size(dir / "sweep" / method / "error_vs_noise.png") > 1000);
    }
    std::filesystem::remove_all(dir);
  }
}
