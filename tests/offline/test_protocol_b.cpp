// Protocol B (issue 6) end to end at a small scale: the upper body (both shoulders and elbows)
// through the four-camera ring, and the per-joint metrics mocap-eval reports for it.
#include <doctest/doctest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "blob_writer.h"
#include "mocap/offline/align.h"
#include "mocap/offline/evaluate.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/training_set.h"
#include "mocap/pose.h"
#include "mocap/sim/body.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"
#include "offline_test_support.h"

using namespace mocap::offline;

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

// Mean over joints of the geodesic angle (deg) between two pose vectors (6-D per joint).
double pose_distance_deg(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::Index joints = a.size() / 6;
  double sum = 0;
  for (Eigen::Index j = 0; j < joints; ++j) {
    float a6[6], b6[6], ra[9], rb[9];
    for (int c = 0; c < 6; ++c) {
      a6[c] = static_cast<float>(a(6 * j + c));
      b6[c] = static_cast<float>(b(6 * j + c));
    }
    REQUIRE(mocap::rotation_from_rot6d(a6, ra));
    REQUIRE(mocap::rotation_from_rot6d(b6, rb));
    sum += mocap::geodesic_angle_rad(ra, rb) * kDegPerRad;
  }
  return sum / static_cast<double>(joints);
}

// A protocol-B-style split of one train clip's upper body: `sampled` upper-body poses plus every
// 4th clip frame to train on, and the frames halfway between those (never trained on) to test.
struct ClipSplit {
  mocap::sim::PoseSet train_poses, test_poses;
};

ClipSplit split_clip(const mocap::sim::Body& body, const std::string& clip_file, const std::string& sampled) {
  const mocap::sim::PoseSet clip = mocap::sim::make_pose_set("bvh-upper-body:" + clip_file, body);
  ClipSplit split{mocap::sim::make_pose_set(sampled, body), clip};
  split.test_poses.poses.clear();
  for (size_t f = 0; f < clip.poses.size(); ++f) {
    if (f % 4 == 0) split.train_poses.poses.push_back(clip.poses[f]);
    if (f % 8 == 2) split.test_poses.poses.push_back(clip.poses[f]);
  }
  return split;
}

}  // namespace

TEST_SUITE("offline.protocol_b") {
  TEST_CASE("a small upper-body model on the four-camera ring estimates unseen clip frames far better than chance") {
    // Given the ring rig, 150 sampled upper-body poses plus every 4th frame of a train clip's upper
    // body, and as test set the frames halfway between those clip frames (never trained on)
    const mocap::sim::Rig rig = mocap::sim::load_rig(MOCAP_DATA_DIR "/rigs/ring_4cam.toml");
    const mocap::sim::Body body = mocap::sim::load_body(mocap::sim::default_body_path());
    const ClipSplit split = split_clip(body, MOCAP_DATA_DIR "/bvh/train/cmu_02_01_from_amc.bvh", "upper-body:150:5");
    const mocap::sim::PoseSet& test_poses = split.test_poses;
    const TrainingSet train = render_training_set(rig, body, split.train_poses, 2, false);
    const TrainingSet test = render_training_set(rig, body, test_poses, 2, false);
    // When mu and k_out are validated on the training set (d = 8) and the blob is written and read back
    test::TestModelOptions options;
    options.dim = 8;
    options.protocol = "B";
    AlignmentChoice choice;
    const std::vector<uint8_t> bytes = test::train_test_blob(train, rig, body, options, &choice);
    mocap::BlobView blob;
    REQUIRE(mocap::open_blob(bytes.data(), bytes.size(), blob).ok());
    const EvaluationResult oos = evaluate_blob(blob, test, EvalMethod::kOutOfSample, 0, &body);
    const EvaluationResult knn = evaluate_blob(blob, test, EvalMethod::kImageKnn, 0, &body);
    const double oos_mm = mpjpe_mm(body, test_poses.poses, test.active_joints, oos);
    // Then both methods are far closer than a random training pose (chance), in angle and position
    std::mt19937_64 rng(3);
    double chance_sum = 0;
    for (int32_t q = 0; q < test.n; ++q)
      chance_sum += pose_distance_deg(train.poses.row(static_cast<Eigen::Index>(rng() % static_cast<uint64_t>(train.n))),
                                      test.poses.row(q));
    const double chance = chance_sum / test.n;
    INFO("n " << train.n << ", " << test.n << " test frames, mu " << choice.mu << ", k_out " << choice.k_out
              << ": oos geodesic " << oos.mean_geodesic_deg << " deg, " << oos_mm << " mm, over 15 deg "
              << oos.frac_over_threshold << "; image-knn " << knn.mean_geodesic_deg << " deg; chance " << chance << " deg");
    CHECK(oos.mean_geodesic_deg < 6.0);
    CHECK(knn.mean_geodesic_deg < 6.0);
    CHECK(oos_mm < 25.0);
    CHECK(chance > 30.0);
  }

  TEST_CASE("the per-joint errors average to the pose error and the share over 15 deg counts poses with any joint above it") {
    // Given a small upper-body model on the paper rig (sampled poses and every 4th clip frame) and
    // the clip frames halfway between as test set
    const mocap::sim::Rig rig = mocap::sim::load_rig(MOCAP_DATA_DIR "/rigs/paper_2cam.toml");
    const mocap::sim::Body body = mocap::sim::load_body(mocap::sim::default_body_path());
    const ClipSplit split = split_clip(body, MOCAP_DATA_DIR "/bvh/train/cmu_02_04_from_amc.bvh", "upper-body:100:5");
    const mocap::sim::PoseSet& test_poses = split.test_poses;
    const TrainingSet train = render_training_set(rig, body, split.train_poses, 2, false);
    const TrainingSet test = render_training_set(rig, body, test_poses, 2, false);
    test::TestModelOptions options;
    options.dim = 6;
    options.mu = 0.1;
    options.protocol = "B";
    const std::vector<uint8_t> bytes = test::train_test_blob(train, rig, body, options);
    mocap::BlobView blob;
    REQUIRE(mocap::open_blob(bytes.data(), bytes.size(), blob).ok());
    // When it is evaluated
    const EvaluationResult r = evaluate_blob(blob, test, EvalMethod::kImageKnn, 0, &body);
    std::vector<double> end_mm;
    const double mm = mpjpe_mm(body, test_poses.poses, test.active_joints, r, &end_mm);
    // Then every per-joint figure is consistent with the pose-level ones and with the estimates
    REQUIRE(r.joints == 4);
    REQUIRE(r.joint_geodesic_error_deg.size() == static_cast<size_t>(4 * test.n));
    REQUIRE(end_mm.size() == static_cast<size_t>(4 * test.n));
    int32_t over = 0;
    for (int32_t q = 0; q < test.n; ++q) {
      double sum = 0, worst = 0;
      for (int32_t a = 0; a < 4; ++a) {
        const double e = r.joint_geodesic_error_deg[static_cast<size_t>(4 * q + a)];
        sum += e;
        worst = std::max(worst, e);
      }
      CHECK(sum / 4 == doctest::Approx(r.geodesic_error_deg[static_cast<size_t>(q)]).epsilon(1e-12));
      over += worst > kJointErrorThresholdDeg ? 1 : 0;
      // The estimate's own joint error, recomputed from the shipped pose vector
      Eigen::VectorXd estimate(24);
      for (int32_t c = 0; c < 24; ++c) estimate(c) = r.estimates[static_cast<size_t>(24 * q + c)];
      CHECK(pose_distance_deg(estimate, test.poses.row(q)) == doctest::Approx(r.geodesic_error_deg[static_cast<size_t>(q)]).epsilon(1e-4));
    }
    CHECK(r.frac_over_threshold == doctest::Approx(static_cast<double>(over) / test.n).epsilon(1e-12));
    CHECK(over > 0);          // the bound separates: some poses over it ...
    CHECK(over < test.n);     // ... and some under it
    double joint_mean_sum = 0;
    for (double m : r.mean_joint_geodesic_deg) joint_mean_sum += m;
    CHECK(joint_mean_sum / 4 == doctest::Approx(r.mean_geodesic_deg).epsilon(1e-9));
    CHECK(std::accumulate(end_mm.begin(), end_mm.end(), 0.0) / static_cast<double>(end_mm.size()) == doctest::Approx(mm).epsilon(1e-9));
  }
}
