#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "mocap/blob.h"
#include "mocap/estimator.h"
#include "mocap/offline/evaluate.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/pose_set.h"

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A 0/255 mask with one filled rectangle [x0, x1] × [y0, y1].
std::vector<uint8_t> rectangle(int32_t w, int32_t h, int32_t x0, int32_t y0, int32_t x1, int32_t y1) {
  std::vector<uint8_t> m(static_cast<size_t>(w) * h, 0);
  for (int32_t y = y0; y <= y1; ++y)
    for (int32_t x = x0; x <= x1; ++x) m[static_cast<size_t>(y) * w + x] = 255;
  return m;
}

}  // namespace

TEST_SUITE("offline.tools") {
  TEST_CASE("silhouette-local pixel flips stay inside the person's bounding box and flip about the asked fraction") {
    // Given a 640×480 mask with a 100×200 person box
    std::vector<uint8_t> mask = rectangle(640, 480, 300, 100, 399, 299);
    // When 5 % flips are applied the silhouette-local way
    mocap::sim::NoiseSpec noise;
    noise.flip_fraction = 0.05;
    std::mt19937_64 rng(7);
    mocap::offline::apply_silhouette_noise(noise, mask, 640, 480, rng);
    // Then nothing outside the box changed (so the preprocessing's crop is the clean one), and inside
    // about 5 % of the 20000 pixels are background now
    int32_t outside = 0, cleared = 0;
    for (int32_t y = 0; y < 480; ++y)
      for (int32_t x = 0; x < 640; ++x) {
        const bool in_box = x >= 300 && x <= 399 && y >= 100 && y <= 299;
        const uint8_t v = mask[static_cast<size_t>(y) * 640 + x];
        if (!in_box && v) ++outside;
        if (in_box && !v) ++cleared;
      }
    CHECK(outside == 0);
    CHECK(cleared > 800);   // 5 % of 20000 = 1000, ± 6.5 sigma
    CHECK(cleared < 1200);
  }

  TEST_CASE("tile flips change about the asked fraction of the image bits and never the padding bits") {
    // Given two cameras' tiles packed into 113 words (7200 bits + 32 padding bits), all zero
    const int32_t bits = 2 * 3600, words = (bits + 63) / 64;
    std::vector<uint64_t> packed(static_cast<size_t>(words), 0);
    std::mt19937_64 rng(11);
    mocap::offline::flip_tile_bits(packed.data(), bits, 0.05, rng);
    int32_t set_bits = 0;
    for (uint64_t w : packed) set_bits += __builtin_popcountll(w);
    CHECK(set_bits > 290);  // 5 % of 7200 = 360, ± 3.8 sigma
    CHECK(set_bits < 430);
    CHECK((packed.back() >> (bits % 64)) == 0);
  }

  TEST_CASE("MPJPE of an upper-arm estimate is the elbow's chord 2 L sin(angle / 2) about the fixed shoulder (L: shoulder to elbow)") {
    // Given two left-arm poses and the body's upper-arm length L
    const mocap::sim::Body body = mocap::sim::load_body(mocap::sim::default_body_path());
    const mocap::sim::PoseSet set = mocap::sim::make_pose_set("left-arm:2:4", body);
    const std::vector<int32_t> active{body.skeleton.require("upperarm01.L", "test")};
    const int32_t j = active[0];
    const std::vector<Eigen::Vector3d> heads = mocap::sim::rest_heads_m(body.skeleton);
    const double length_m =
        (heads[static_cast<size_t>(body.skeleton.require("lowerarm01.L", "test"))] - heads[static_cast<size_t>(j)]).norm();
    mocap::offline::EvaluationResult r;
    r.n_test = 2;
    // When the estimate of each pose is the other pose
    for (int32_t q : {1, 0}) {
      const Eigen::VectorXd v = mocap::offline::pose_vector(set.poses[static_cast<size_t>(q)], active);
      for (Eigen::Index c = 0; c < v.size(); ++c) r.estimates.push_back(static_cast<float>(v(c)));
    }
    const double mpjpe = mocap::offline::mpjpe_mm(body, set.poses, active, r);
    // Then it equals the chord between the two elbow positions (float rotations: 0.1 mm)
    const double angle = std::acos(std::clamp(mocap::sim::left_upper_arm_direction(body, set.poses[0])
                                                  .dot(mocap::sim::left_upper_arm_direction(body, set.poses[1])), -1.0, 1.0));
    CHECK(mpjpe == doctest::Approx(1e3 * 2 * length_m * std::sin(angle / 2)).epsilon(1e-3));
    // And an exact estimate has zero error
    mocap::offline::EvaluationResult exact = r;
    std::swap_ranges(exact.estimates.begin(), exact.estimates.begin() + 6, exact.estimates.begin() + 6);
    CHECK(mocap::offline::mpjpe_mm(body, set.poses, active, exact) < 0.1);
  }

  TEST_CASE("dilation noise grows the silhouette past its box instead of being clipped to it") {
    std::vector<uint8_t> mask = rectangle(200, 200, 80, 80, 119, 119);
    mocap::sim::NoiseSpec noise;
    noise.dilate_px = 3;
    std::mt19937_64 rng(1);
    mocap::offline::apply_silhouette_noise(noise, mask, 200, 200, rng);
    CHECK(mask[static_cast<size_t>(100) * 200 + 77] == 255);  // 3 px left of the box
    CHECK(mask[static_cast<size_t>(100) * 200 + 76] == 0);    // 4 px: outside the disc
  }

  TEST_CASE("mocap-train on protocol A defaults and mocap-eval write a blob, the JSON summary and the paper's figures") {
    // Given a scratch directory
    const fs::path dir = fs::temp_directory_path() / ("mocap_tools_test_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir);
    const std::string blob = (dir / "a.blob").string(), json = (dir / "a.json").string(), plots = (dir / "plots").string();
    // When a small protocol A model is trained (every other default from --protocol A) and evaluated
    const std::string train = std::string("'") + MOCAP_TRAIN_EXE + "' --poses left-arm:300:5 --threads 2 --quiet --out '" +
                              blob + "' > '" + (dir / "train.log").string() + "' 2>&1";
    REQUIRE(std::system(train.c_str()) == 0);
    const std::string eval = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + blob +
                             "' --test left-arm:40:6 --method oos --method image-knn --threads 2 --quiet --json '" +
                             json + "' --plots '" + plots + "' > '" + (dir / "eval.log").string() + "' 2>&1";
    REQUIRE(std::system(eval.c_str()) == 0);
    // Then the trainer logged the protocol's k, d and validated k_out, and the JSON has every field
    const std::string log = read_text(dir / "train.log");
    INFO(log);
    CHECK(log.find("image k = 12") != std::string::npos);
    CHECK(log.find("chosen by mean") != std::string::npos);
    const std::string summary = read_text(json);
    INFO(summary);
    for (const char* field : {"\"protocol\": \"A\"", "\"method\": \"oos\"", "\"method\": \"image-knn\"", "\"n_train\": 300",
                              "\"n_test\": 40", "\"bone_direction_error_deg\": {\"mean\": ", "\"geodesic_error_deg\": {\"mean\": ",
                              "\"p95\": ", "\"max\": ", "\"precision150_manifold\"", "\"precision150_image\""})
      CHECK(summary.find(field) != std::string::npos);
    // And the five figures are non-trivial PNG files
    for (const char* png : {"fig5_manifold_image_only.png", "fig7_manifold_aligned.png", "fig8_neighbours_manifold.png",
                            "fig9_neighbours_image.png", "fig10_error_per_test_pose.png"}) {
      const fs::path p = fs::path(plots) / png;
      REQUIRE(fs::exists(p));
      CHECK(fs::file_size(p) > 10000);
      CHECK(read_text(p).substr(1, 3) == "PNG");
    }
    fs::remove_all(dir);
  }

  TEST_CASE("mocap-train refuses a held-out clip in any pose spec and writes no blob") {
    const fs::path dir = fs::temp_directory_path() / ("mocap_heldout_test_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir);
    const fs::path blob = dir / "h.blob", log = dir / "train.log";
    const std::string heldout = std::string(MOCAP_DATA_DIR) + "/bvh/heldout/cmu_07_05_from_amc.bvh";
    // Every clip kind, inside a joined spec, behind a "../" and as a '*' pattern
    for (const std::string& spec :
         {"bvh:" + heldout + ":10", "bvh-upper-body:" + heldout + ":4", "upper-body:10:1+bvh-upper-body:" + heldout,
          "bvh-upper-body:" + std::string(MOCAP_DATA_DIR) + "/bvh/train/../heldout/cmu_07_05_from_amc.bvh",
          "upper-body-elbow-near:10:1:5:" + std::string(MOCAP_DATA_DIR) + "/bvh/heldout/*.bvh",
          "upper-body-elbow:10:1:" + heldout + ":4"}) {
      INFO(spec);
      const std::string train = std::string("'") + MOCAP_TRAIN_EXE + "' --poses '" + spec + "' --quiet --out '" +
                                blob.string() + "' > '" + log.string() + "' 2>&1";
      CHECK(std::system(train.c_str()) != 0);
      const std::string text = read_text(log);
      CHECK(text.find("clips under heldout/ are evaluation-only") != std::string::npos);
      CHECK(std::count(text.begin(), text.end(), '\n') == 1);
      CHECK_FALSE(fs::exists(blob));
    }
    fs::remove_all(dir);
  }

  TEST_CASE("mocap-train --protocol B writes the upper-body crops, two side parts and a validated default method that mocap-eval runs") {
    // Given a scratch directory
    const fs::path dir = fs::temp_directory_path() / ("mocap_protocol_b_tool_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir);
    const std::string blob = (dir / "b.blob").string(), json = (dir / "b.json").string();
    // When a small protocol B model is trained with its defaults (crop upper-body, parts sides, d = 12),
    // but with mu and k_out validated again (the protocol fixes them at 0.01 and 8)
    const std::string train = std::string("'") + MOCAP_TRAIN_EXE +
                              "' --protocol B --poses upper-body:400:3 --mu auto --k-out 0 --threads 2 --out '" +
                              blob + "' > '" + (dir / "train.log").string() + "' 2>&1";
    REQUIRE(std::system(train.c_str()) == 0);
    const std::string log = read_text(dir / "train.log");
    INFO(log);
    // Then the log names the crops, both parts and the method validation chose among all three
    CHECK(log.find("upper-body crops") != std::string::npos);
    CHECK(log.find("part 0: joints 0..1") != std::string::npos);
    CHECK(log.find("part 1: joints 2..3") != std::string::npos);
    CHECK(log.find("default method by validation") != std::string::npos);
    CHECK(log.find("part-knn") != std::string::npos);
    // And the blob holds them: fixed crops inside every image, two parts, a bit order
    mocap::MappedFile file;
    REQUIRE(file.open(blob.c_str()).ok());
    mocap::BlobView view;
    REQUIRE(mocap::open_blob(file.data(), file.size(), view).ok());
    CHECK(view.model.fixed_crop);
    CHECK(view.model.part_count == 2);
    CHECK(view.model.bit_order != nullptr);
    CHECK(view.model.k == 24);  // the protocol's k
    CHECK(view.model.d == 12);  // validation turned the manifold on
    CHECK(log.find("validation (") != std::string::npos);
    for (int32_t c = 0; c < view.model.m; ++c) {
      CHECK(view.model.crop[c].x0 >= 0);
      CHECK(view.model.crop[c].x1 < static_cast<int32_t>(view.cameras[c].width_px));
      CHECK(view.model.crop[c].y1 > view.model.crop[c].y0);
    }
    // And mocap-eval renders a test set with the blob's preprocessing and runs every method
    const std::string eval = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + blob +
                             "' --test upper-body:20:9 --method oos --method image-knn --method part-knn --threads 2 --quiet --json '" +
                             json + "' > '" + (dir / "eval.log").string() + "' 2>&1";
    REQUIRE(std::system(eval.c_str()) == 0);
    const std::string summary = read_text(json);
    INFO(summary);
    CHECK(summary.find("\"method\": \"part-knn\"") != std::string::npos);
    CHECK(summary.find("\"protocol\": \"B\"") != std::string::npos);
    // with each quantity under its own name: per joint, the bone direction, geodesic and twist errors
    for (const char* field : {"\"bone_direction_error_deg\": {\"mean\": ", "\"geodesic_error_deg\": {\"mean\": ",
                              "\"per_joint_mean\": [", "\"frac_poses_over_15deg\": ", "\"twist_error_deg\": {",
                              "\"segment_end_error_mm\": {\"mean\": ", "\"nearest_training_pose_geodesic_error_deg\": {",
                              "\"nearest_training_part_pose_geodesic_error_deg\": {"})
      CHECK(summary.find(field) != std::string::npos);
    // And without --method it runs the blob's default method only, as mocapd does
    const std::string default_json = (dir / "default.json").string();
    const std::string eval_default = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + blob +
                                     "' --test upper-body:10:9 --threads 2 --quiet --json '" + default_json + "' > '" +
                                     (dir / "default.log").string() + "' 2>&1";
    REQUIRE(std::system(eval_default.c_str()) == 0);
    const std::string default_summary = read_text(default_json);
    INFO(default_summary);
    const std::string shipped = mocap::estimate_method_name(mocap::Estimator::default_method(view));
    CHECK(default_summary.find("\"method\": \"" + shipped + "\"") != std::string::npos);
    CHECK(default_summary.find("\"method\": ", default_summary.find("\"method\": ") + 1) == std::string::npos);
    fs::remove_all(dir);
  }

  TEST_CASE("mocap-train --protocol B learns no manifold unless asked, and ships part-knn") {
    const fs::path dir = fs::temp_directory_path() / ("mocap_b_fixed_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir);
    const std::string blob = (dir / "b.blob").string();
    const std::string train = std::string("'") + MOCAP_TRAIN_EXE + "' --protocol B --poses upper-body:300:3 --threads 2 --out '" +
                              blob + "' > '" + (dir / "train.log").string() + "' 2>&1";
    REQUIRE(std::system(train.c_str()) == 0);
    const std::string log = read_text(dir / "train.log");
    INFO(log);
    CHECK(log.find("validation (") == std::string::npos);
    CHECK(log.find("aligned (mu") == std::string::npos);
    CHECK(log.find("manifold: off") != std::string::npos);
    mocap::MappedFile file;
    REQUIRE(file.open(blob.c_str()).ok());
    mocap::BlobView view;
    REQUIRE(mocap::open_blob(file.data(), file.size(), view).ok());
    CHECK(view.header->without_manifold == 1);
    CHECK(view.model.d == 0);
    CHECK(view.model.k == 24);
    CHECK(mocap::Estimator::default_method(view) == mocap::EstimateMethod::kPartKnn);
    // mocap-eval runs the blob's part-knn by default and refuses oos on it in one line
    const std::string eval = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + blob + "' --test upper-body:10:9 --quiet --json '" +
                             (dir / "e.json").string() + "' > /dev/null 2>&1";
    CHECK(std::system(eval.c_str()) == 0);
    const std::string json = read_text(dir / "e.json");
    CHECK(json.find("\"method\": \"part-knn\"") != std::string::npos);
    CHECK(json.find("\"precision150_manifold\": null") != std::string::npos);
    const std::string oos = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + blob + "' --test upper-body:10:9 --method oos 2> '" +
                            (dir / "oos.err").string() + "'";
    CHECK(std::system(oos.c_str()) != 0);
    CHECK(read_text(dir / "oos.err") ==
          "mocap-eval: " + blob + ": --method oos: the blob was trained without the aligned manifold (--manifold off)\n");
    // mocap-eval --breakdown writes a row per test pose and arm, prints the summary and puts it in the JSON
    const std::string csv = (dir / "b.csv").string();
    const std::string breakdown = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + blob +
                                  "' --test upper-body:12:9 --method part-knn --threads 2 --quiet --breakdown '" + csv +
                                  "' --json '" + (dir / "bd.json").string() + "' > '" + (dir / "bd.log").string() + "' 2>&1";
    REQUIRE(std::system(breakdown.c_str()) == 0);
    const std::string rows = read_text(csv);
    CHECK(std::count(rows.begin(), rows.end(), '\n') == 1 + 2 * 12);
    CHECK(rows.rfind("pose,part,error_deg,", 0) == 0);
    CHECK(read_text(dir / "bd.log").find("error breakdown (part-knn") != std::string::npos);
    CHECK(read_text(dir / "bd.json").find("\"error_breakdown\": {\"bound_ratio\": 1.5") != std::string::npos);
    // ... and refuses to break down another method, in one line, before rendering anything
    const std::string other = std::string("'") + MOCAP_EVAL_EXE + "' --blob '" + blob +
                              "' --test upper-body:12:9 --method image-knn --breakdown '" + csv + "' 2> '" +
                              (dir / "bd.err").string() + "'";
    CHECK(std::system(other.c_str()) != 0);
    CHECK(read_text(dir / "bd.err") == "mocap-eval: --breakdown: needs --method part-knn\n");
    // mocap-coverage gives each arm's nearest training pose over a pose set, from the blob or from
    // the same training spec before rendering, alike
    const std::string coverage = std::string("'") + MOCAP_COVERAGE_EXE + "' --blob '" + blob +
                                 "' --poses upper-body:50:9 --json '" + (dir / "c1.json").string() + "' > /dev/null 2>&1";
    REQUIRE(std::system(coverage.c_str()) == 0);
    const std::string from_spec = std::string("'") + MOCAP_COVERAGE_EXE +
                                  "' --train-poses upper-body:300:3 --poses upper-body:50:9 --csv '" + (dir / "c.csv").string() +
                                  "' --json '" + (dir / "c2.json").string() + "' > /dev/null 2>&1";
    REQUIRE(std::system(from_spec.c_str()) == 0);
    const std::string c1 = read_text(dir / "c1.json");
    INFO(c1);
    CHECK(c1.find("{\"poses\": 50, \"nearest_deg\": [{\"part\": \"upperarm01.L\", \"p50\": ") == 0);
    CHECK(c1 == read_text(dir / "c2.json"));
    const std::string coverage_rows = read_text(dir / "c.csv");
    CHECK(std::count(coverage_rows.begin(), coverage_rows.end(), '\n') == 1 + 2 * 50);
    // ... and refuses both sources, none, or a bad pose spec in one line
    for (const std::string& args : {"--blob '" + blob + "' --train-poses upper-body:300:3 --poses upper-body:5:9",
                                    std::string("--poses upper-body:5:9"),
                                    "--blob '" + blob + "' --poses upper-body:0:9"}) {
      const std::string bad = std::string("'") + MOCAP_COVERAGE_EXE + "' " + args + " 2> '" + (dir / "c.err").string() + "' > /dev/null";
      CHECK(std::system(bad.c_str()) != 0);
      const std::string err = read_text(dir / "c.err");
      INFO(args << ": " << err);
      CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    }
    fs::remove_all(dir);
  }

  TEST_CASE("mocap-train refuses parts without a fixed crop, crops, parts, training noise or an outline with --frames, and unknown values, in one line") {
    const fs::path dir = fs::temp_directory_path() / ("mocap_parts_refused_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir);
    const fs::path blob = dir / "p.blob", log = dir / "train.log";
    const std::pair<std::string, std::string> cases[] = {
        {"--protocol B --crop silhouette", "--parts sides needs a fixed crop"},
        {"--protocol B --parts arms", "--parts arms: expected none or sides"},
        {"--protocol B --crop box", "--crop box: expected silhouette or upper-body"},
        {"--frames '" + dir.string() + "' --crop upper-body", "--crop upper-body and --parts need the training poses rendered here"},
        {"--protocol A --parts sides --crop upper-body", "moves joints of fewer than two sides"},
        {"--frames '" + dir.string() + "' --train-noise erode=1", "the noise goes on masks rendered here"},
        {"--protocol A --train-noise jitter_deg=1", "camera jitter"},
        {"--protocol A --train-noise erode=x", "'erode' needs a number"},
        {"--protocol A --outline-px 4", "--outline-px 4: expected -3..3 pixels"},
        {"--protocol A --outline-px -1 --train-noise erode=1", "--outline-px with --train-noise erode=1: one segmenter per model"},
        {"--frames '" + dir.string() + "' --outline-px 1", "--outline-px with --frames"},
    };
    for (const auto& [args, message] : cases) {
      INFO(args);
      const std::string train = std::string("'") + MOCAP_TRAIN_EXE + "' " + args + " --quiet --out '" + blob.string() +
                                "' > '" + log.string() + "' 2>&1";
      CHECK(std::system(train.c_str()) != 0);
      const std::string text = read_text(log);
      INFO(text);
      CHECK(text.find(message) != std::string::npos);
      CHECK(std::count(text.begin(), text.end(), '\n') == 1);
      CHECK_FALSE(fs::exists(blob));
    }
    fs::remove_all(dir);
  }

  TEST_CASE("mocap-train --frames refuses frames whose poses are a held-out clip's, in one line, and writes no blob") {
    // Given mocap-sim's EXR frames of every 40th frame of a held-out clip (rendering is allowed)
    const fs::path dir = fs::temp_directory_path() / ("mocap_heldout_frames_" + std::to_string(std::random_device{}()));
    const fs::path frames = dir / "frames", blob = dir / "h.blob", log = dir / "train.log";
    fs::create_directories(frames);
    const std::string clip = std::string(MOCAP_DATA_DIR) + "/bvh/heldout/cmu_07_05_from_amc.bvh";
    const std::string sim = std::string("'") + MOCAP_SIM_EXE + "' --rig '" + MOCAP_DATA_DIR +
                            "/rigs/paper_2cam.toml' --poses 'bvh-upper-body:" + clip + ":40' --threads 2 --quiet --out '" +
                            frames.string() + "' > '" + (dir / "sim.log").string() + "' 2>&1";
    REQUIRE(std::system(sim.c_str()) == 0);
    // When mocap-train is given the directory (poses from the EXR headers, which do not name the clip)
    const std::string train = std::string("'") + MOCAP_TRAIN_EXE + "' --frames '" + frames.string() +
                              "' --mu 0.1 --k-out 8 --threads 2 --quiet --out '" + blob.string() + "' > '" + log.string() +
                              "' 2>&1";
    CHECK(std::system(train.c_str()) != 0);
    // Then it names the clip the poses belong to, in one line, and writes nothing
    const std::string text = read_text(log);
    INFO(text);
    CHECK(text.find("the frames' poses are those of the held-out clip") != std::string::npos);
    CHECK(text.find("cmu_07_05_from_amc.bvh") != std::string::npos);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(blob));
    fs::remove_all(dir);
  }

  TEST_CASE("a model trained from EXR frames on disk equals the model trained from the same poses rendered in memory") {
    // Given mocap-sim's EXR frames of a small left-arm set in a scratch directory
    const fs::path dir = fs::temp_directory_path() / ("mocap_frames_test_" + std::to_string(std::random_device{}()));
    const fs::path frames = dir / "frames";
    fs::create_directories(frames);
    const std::string sim = std::string("'") + MOCAP_SIM_EXE + "' --rig '" + MOCAP_DATA_DIR +
                            "/rigs/paper_2cam.toml' --poses left-arm:150:5 --threads 2 --quiet --out '" + frames.string() +
                            "' > '" + (dir / "sim.log").string() + "' 2>&1";
    REQUIRE(std::system(sim.c_str()) == 0);
    // When one model is trained from the files (cameras and poses from their headers) and one from
    // the pose spec, with the same fixed mu and k_out
    const auto train = [&](const std::string& source, const std::string& name) {
      const std::string cmd = std::string("'") + MOCAP_TRAIN_EXE + "' " + source +
                              " --mu 0.1 --k-out 10 --threads 2 --quiet --out '" + (dir / name).string() + "' > '" +
                              (dir / (name + ".log")).string() + "' 2>&1";
      return std::system(cmd.c_str());
    };
    REQUIRE(train("--frames '" + frames.string() + "'", "disk.blob") == 0);
    REQUIRE(train("--poses left-arm:150:5", "memory.blob") == 0);
    // Then the images are the same bits and the poses the same up to the float quaternions of the
    // EXR header
    mocap::MappedFile disk_file, memory_file;
    REQUIRE(disk_file.open((dir / "disk.blob").string().c_str()).ok());
    REQUIRE(memory_file.open((dir / "memory.blob").string().c_str()).ok());
    mocap::BlobView disk, memory;
    REQUIRE(mocap::open_blob(disk_file.data(), disk_file.size(), disk).ok());
    REQUIRE(mocap::open_blob(memory_file.data(), memory_file.size(), memory).ok());
    REQUIRE(disk.model.n == 150);
    REQUIRE(memory.model.n == 150);
    REQUIRE(disk.model.m == memory.model.m);
    const auto same = [](const void* a, const void* b, size_t bytes) { return std::memcmp(a, b, bytes) == 0; };
    const mocap::ModelView& d = disk.model;
    CHECK(same(d.packed_images, memory.model.packed_images, sizeof(uint64_t) * size_t(d.n) * d.words_per_image));
    float pose_difference = 0;
    for (int64_t i = 0; i < int64_t(d.n) * d.pose_dim; ++i)
      pose_difference = std::max(pose_difference, std::fabs(d.training_poses[i] - memory.model.training_poses[i]));
    CHECK(pose_difference < 1e-6f);
    for (int32_t c = 0; c < d.m; ++c) CHECK(std::string(disk.cameras[c].name) == memory.cameras[c].name);
    // And both models estimate every training image, left out, as the same pose
    static mocap::Estimator from_disk, from_memory;  // ~63 MB each: not on the stack
    mocap::EstimatorConfig config;
    config.filter = false;
    REQUIRE(from_disk.init(disk, config).ok());
    REQUIRE(from_memory.init(memory, config).ok());
    float estimate_difference = 0;
    for (int32_t i = 0; i < d.n; ++i) {
      mocap::Estimate a, b;
      const uint64_t* image = d.packed_images + size_t(i) * d.words_per_image;
      REQUIRE(from_disk.estimate_from_packed(image, d.words_per_image, mocap::EstimateMethod::kOutOfSample, i, a).ok());
      REQUIRE(from_memory.estimate_from_packed(image, d.words_per_image, mocap::EstimateMethod::kOutOfSample, i, b).ok());
      for (int32_t c = 0; c < d.pose_dim; ++c) estimate_difference = std::max(estimate_difference, std::fabs(a.pose[c] - b.pose[c]));
    }
    CHECK(estimate_difference < 1e-3f);

    // And a missing file or a camera that changes mid-set is a one-line error naming the file
    fs::remove(frames / "frame_000042_cam1.exr");
    CHECK(train("--frames '" + frames.string() + "'", "broken.blob") != 0);
    const std::string missing = read_text(dir / "broken.blob.log");
    CHECK(missing.find("frame_000042_cam1.exr: missing") != std::string::npos);
    CHECK(std::count(missing.begin(), missing.end(), '\n') == 1);
    fs::copy_file(frames / "frame_000042_cam0.exr", frames / "frame_000042_cam1.exr");
    CHECK(train("--frames '" + frames.string() + "'", "broken.blob") != 0);
    const std::string moved = read_text(dir / "broken.blob.log");
    CHECK(moved.find("frame_000042_cam1.exr: camera_name") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "broken.blob"));
    fs::remove_all(dir);
  }
}
