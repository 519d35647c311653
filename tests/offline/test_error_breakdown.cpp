// Where part-knn's error comes from (error_breakdown.h) and how densely the training poses cover a
// pose set (coverage.h), on a small protocol-B-style model of the four-camera ring.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "mocap/knn.h"
#include "mocap/offline/coverage.h"
#include "mocap/offline/error_breakdown.h"
#include "mocap/offline/evaluate.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/training_parts.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/body.h"
#include "mocap/sim/error.h"
#include "mocap/sim/pose_set.h"
#include "mocap/sim/rig.h"
#include "mocap/sim/skeleton.h"
#include "offline_test_support.h"

using namespace mocap::offline;
namespace sim = mocap::sim;

namespace {

struct SmallModel {
  sim::Rig rig = sim::load_rig(MOCAP_DATA_DIR "/rigs/ring_4cam.toml");
  sim::Body body = sim::load_body(sim::default_body_path());
  sim::PoseSet train_poses;
  std::vector<uint8_t> bytes;
  mocap::BlobView blob;
};

// upper-body:600:5 with the side parts, trained without the manifold.
void train_small(SmallModel& m) {
  m.train_poses = sim::make_pose_set("upper-body:600:5", m.body);
  RenderSetOptions options;
  options.crops = upper_body_crops(m.rig, m.body, m.train_poses, 2);
  std::vector<int32_t> active;
  for (const std::string& name : m.train_poses.active_joints) active.push_back(m.body.skeleton.require(name, "test"));
  options.coverage_parts = side_parts(m.body, active);
  TrainingSet train = render_training_set(m.rig, m.body, m.train_poses, 2, false, nullptr, NoiseTarget::kSilhouetteBox, options);
  part_masks_from_coverage(train);
  order_bits_by_part(train);
  test::TestModelOptions model;
  model.protocol = "B";
  model.manifold = false;
  m.bytes = test::train_test_blob(train, m.rig, m.body, model);
  REQUIRE(mocap::open_blob(m.bytes.data(), m.bytes.size(), m.blob).ok());
  REQUIRE(m.blob.model.part_count == 2);
}

// The rest pose with the left arm's upper bone turned onto `upper` and its forearm onto `fore`
// (world directions).
sim::Pose left_arm_pose(const sim::Body& body, const Eigen::Vector3d& upper, const Eigen::Vector3d& fore) {
  sim::Pose pose = sim::rest_pose(body.skeleton);
  const std::vector<Eigen::Vector3d> heads = sim::rest_heads_m(body.skeleton);
  const int32_t s = body.skeleton.require("upperarm01.L", "test"), e = body.skeleton.require("lowerarm01.L", "test");
  const int32_t w = body.skeleton.require("wrist.L", "test");
  const Eigen::Vector3d rest_upper = (heads[static_cast<size_t>(e)] - heads[static_cast<size_t>(s)]).normalized();
  const Eigen::Vector3d rest_fore = (heads[static_cast<size_t>(w)] - heads[static_cast<size_t>(e)]).normalized();
  const Eigen::Quaterniond rs = Eigen::Quaterniond::FromTwoVectors(rest_upper, upper.normalized());
  pose.local_rotation[static_cast<size_t>(s)] = rs;
  pose.local_rotation[static_cast<size_t>(e)] = rs.inverse() * Eigen::Quaterniond::FromTwoVectors(rs * rest_fore, fore.normalized()) * rs;
  return pose;
}

}  // namespace

TEST_SUITE("offline.error_breakdown") {
  TEST_CASE("a forearm raised overhead stands out in every view, one across the belly in hardly any") {
    // Given the ring's four diagonal cameras and two left-arm poses: the whole arm straight up, and
    // the upper arm down with the forearm across the belly towards the body's right
    const sim::Rig rig = sim::load_rig(MOCAP_DATA_DIR "/rigs/ring_4cam.toml");
    const sim::Body body = sim::load_body(sim::default_body_path());
    sim::PoseSet poses = sim::make_pose_set("upper-body:1:1", body);
    poses.poses = {left_arm_pose(body, {0.05, 1, 0}, {0.05, 1, 0}), left_arm_pose(body, {0.1, -1, 0.25}, {-1, 0.1, 0.35})};
    std::vector<int32_t> active;
    for (const std::string& name : poses.active_joints) active.push_back(body.skeleton.require(name, "test"));
    const std::vector<TrainingPart> parts = side_parts(body, active);
    REQUIRE(parts.size() == 2);
    // When the share of the left forearm and hand outside the rest of the silhouette is measured
    const std::vector<float> share = limb_end_outside_shares(rig, body, poses, active, parts, 2, false);
    REQUIRE(share.size() == 2 * 2 * 4);
    // Then overhead nearly all of it is outside in every view (the head hides a little in one:
    // measured 0.93); across the belly at most one view shows half of it (measured 0.17 at most)
    int32_t across_out = 0;
    for (int32_t c = 0; c < 4; ++c) {
      INFO("camera " << c << ": overhead " << share[static_cast<size_t>(c)] << ", across " << share[static_cast<size_t>(8 + c)]);
      CHECK(share[static_cast<size_t>(c)] > 0.9f);
      across_out += share[static_cast<size_t>(8 + c)] >= kBreakdownOutsideShare ? 1 : 0;
    }
    CHECK(across_out <= 1);
  }

  TEST_CASE("the breakdown sorts every limb into one cause by the bound, the neighbours and the bits") {
    // Given a small model and unseen upper-body poses estimated by part-knn
    SmallModel m;
    train_small(m);
    const sim::PoseSet test_poses = sim::make_pose_set("upper-body:60:77", m.body);
    const TrainingSet test = render_training_set(m.rig, m.body, test_poses, 2, false, nullptr, NoiseTarget::kSilhouetteBox,
                                                 blob_preprocessing(m.blob.model));
    const EvaluationResult r = evaluate_blob(m.blob, test, EvalMethod::kPartKnn, {}, &m.body);
    REQUIRE(r.part_neighbours.size() == static_cast<size_t>(test.n) * 2 * static_cast<size_t>(r.part_k));
    // When the error is broken down
    const ErrorBreakdown b = error_breakdown(m.blob, test, r, m.body, m.rig, test_poses, 2, false);
    // Then every test pose has one row per arm, and each row's cause follows from its own figures
    REQUIRE(b.rows.size() == static_cast<size_t>(2 * test.n));
    CHECK(b.part_names == std::vector<std::string>{"upperarm01.L", "upperarm01.R"});
    const std::vector<int32_t> oracle = nearest_training_part_index(m.blob.model, test);
    int32_t causes[kErrorCauses] = {};
    for (const LimbBreakdown& row : b.rows) {
      const double bound = std::max(kBreakdownBoundRatio * row.oracle_deg, kBreakdownFloorDeg);
      ++causes[static_cast<int32_t>(row.cause)];
      CHECK(row.error_deg >= 0);
      CHECK(row.best_neighbour_deg >= 0);
      // The nearest training pose's bits are its image's masked distance from the test image
      const int32_t o = oracle[static_cast<size_t>(2 * row.pose + row.part)];
      const size_t words = static_cast<size_t>(m.blob.model.words_per_image);
      CHECK(row.oracle_bits == mocap::hamming_masked(test.images.data() + static_cast<size_t>(row.pose) * words,
                                                     m.blob.model.packed_images + static_cast<size_t>(o) * words,
                                                     m.blob.model.part_masks + static_cast<size_t>(row.part) * words,
                                                     m.blob.model.words_per_image));
      switch (row.cause) {
        case ErrorCause::kBound: CHECK(row.error_deg <= bound); break;
        case ErrorCause::kBlend: CHECK(row.error_deg > bound); CHECK(row.best_neighbour_deg <= bound); break;
        case ErrorCause::kSearch:
          CHECK(row.best_neighbour_deg > bound);
          CHECK(row.oracle_bits <= row.farthest_chosen_bits);
          break;
        case ErrorCause::kImage: CHECK(row.best_neighbour_deg > bound); break;
      }
      int32_t views = 0;
      for (int32_t c = 0; c < 4; ++c) views += row.end_outside[static_cast<size_t>(c)] >= kBreakdownOutsideShare ? 1 : 0;
      CHECK(row.views_out == views);
    }
    MESSAGE("causes: bound " << causes[0] << ", blend " << causes[1] << ", search " << causes[2] << ", image " << causes[3]);
    // And at this size most limbs are within the bound, and not all (the test would say nothing)
    CHECK(causes[0] > test.n);
    CHECK(causes[0] < 2 * test.n);
    // And the summary names both arms
    const std::string table = error_breakdown_table(b);
    CHECK(table.find("upperarm01.L") != std::string::npos);
    CHECK(table.find("upperarm01.R") != std::string::npos);
    // And a breakdown of another method's result is refused
    const EvaluationResult knn = evaluate_blob(m.blob, test, EvalMethod::kImageKnn, {}, &m.body);
    CHECK_THROWS_WITH_AS(error_breakdown(m.blob, test, knn, m.body, m.rig, test_poses, 2, false),
                         "error breakdown: needs a part-knn evaluation of the test set", sim::Error);
  }

  TEST_CASE("coverage: the training poses cover themselves exactly, unseen poses at a distance, and an arm overhead is at 90 deg") {
    SmallModel m;
    train_small(m);
    // Given the training poses themselves, then unseen ones
    const CoverageReport self = limb_coverage(coverage_training(m.blob), m.body, m.train_poses);
    const CoverageReport unseen = limb_coverage(coverage_training(m.blob), m.body, sim::make_pose_set("upper-body:200:77", m.body));
    REQUIRE(self.rows.size() == 2 * m.train_poses.poses.size());
    REQUIRE(unseen.rows.size() == 400);
    double self_max = 0, unseen_mean = 0;
    for (const LimbCoverage& c : self.rows) self_max = std::max(self_max, c.nearest_deg);
    for (const LimbCoverage& c : unseen.rows) unseen_mean += c.nearest_deg / 400.0;
    MESSAGE("self max " << self_max << " deg, unseen mean " << unseen_mean << " deg");
    CHECK(self_max < 0.1);
    CHECK(unseen_mean > 3.0);
    // And where a limb is: the left arm straight up is at elevation 90, straight (bend 0), up to
    // the 2° between the blob's rest bone directions and the line of the joints' heads that the
    // pose was built on (the twist bones between them; measured 87.96° and 2.04°)
    sim::PoseSet up = m.train_poses;
    up.poses = {left_arm_pose(m.body, {0, 1, 0}, {0, 1, 0})};
    const CoverageReport one = limb_coverage(coverage_training(m.blob), m.body, up);
    REQUIRE(one.rows.size() == 2);
    CHECK(one.rows[0].elevation_deg > 87.5);
    CHECK(one.rows[0].bend_deg < 2.5);
  }
}
