#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <utility>
#include <string>
#include <vector>

#include "blob_writer.h"
#include "mocap/estimator.h"
#include "mocap/popcount.h"
#include "synthetic_model.h"

using namespace mocap;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The bar model over 0.1 .. 1.5 rad, 121 samples: a grid step of 0.67°.
struct BarFixture {
  std::vector<uint8_t> blob = write_blob(test::bar_model(121, 0.1, 1.5, 8, 4));
  BlobView view;
  std::unique_ptr<Estimator> estimator = std::make_unique<Estimator>();  // big: not on the stack
  std::unique_ptr<Estimate> estimate = std::make_unique<Estimate>();
  BarFixture() {
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
  }
};

double angle_of(const Estimate& e) { return std::atan2(e.pose[1], e.pose[0]); }

Status run_scene(Estimator& est, double angle, uint64_t seq, uint64_t t_ns, Estimate& out, int32_t w = 640,
                 int32_t h = 480) {
  const std::vector<test::Mask> masks = test::bar_scene(angle, w, h);
  const FrameView frames[2] = {masks[0].view(), masks[1].view()};
  return est.estimate(frames, 2, seq, t_ns, out);
}

}  // namespace

TEST_SUITE("firmware.estimator") {
  TEST_CASE("the estimator recovers the angle of held-out bars by both methods") {
    BarFixture f;
    for (EstimateMethod method : {EstimateMethod::kOutOfSample, EstimateMethod::kImageKnn}) {
      EstimatorConfig cfg;
      cfg.method = method;
      cfg.filter = false;
      REQUIRE(f.estimator->init(f.view, cfg).ok());
      double worst_deg = 0;
      for (double angle = 0.1 + 0.0031; angle < 1.5; angle += 0.0517) {  // off the training grid
        Estimate& e = *f.estimate;
        REQUIRE(run_scene(*f.estimator, angle, 1, 1000, e).ok());
        worst_deg = std::fmax(worst_deg, std::abs(angle_of(e) - angle) * 180 / kPi);
        CHECK(e.k == 8);
        CHECK(e.k_out == (method == EstimateMethod::kOutOfSample ? 4 : 0));
        CHECK(e.joint_count == 1);
        // The bar's direction is R·x for the rest direction x = (1, 0, 0).
        CHECK(e.joint_directions[0][0] == doctest::Approx(std::cos(angle)).epsilon(0.03).scale(1.0));
        CHECK(e.joint_directions[0][1] == doctest::Approx(std::sin(angle)).epsilon(0.03).scale(1.0));
        CHECK(e.confidence > 0.9f);
        float sum = 0;
        for (int j = 0; j < e.k; ++j) sum += e.neighbour_weights[j];
        CHECK(sum == doctest::Approx(1.0).epsilon(1e-4));
      }
      MESSAGE(std::string(method == EstimateMethod::kOutOfSample ? "oos" : "image-knn") << " worst error " << worst_deg << " deg");
      CHECK(worst_deg < 1.0);  // 1.5 grid steps
    }
  }

  TEST_CASE("an empty camera, a wrong camera count and an uninitialised estimator give statuses") {
    BarFixture f;
    Estimate& e = *f.estimate;
    const std::vector<test::Mask> masks = test::bar_scene(0.5);
    const test::Mask empty = test::blank_mask(200, 160);
    const FrameView frames[2] = {masks[0].view(), empty.view()};
    CHECK(f.estimator->estimate(frames, 2, 1, 1, e).code == StatusCode::kNotInitialised);
    REQUIRE(f.estimator->init(f.view, EstimatorConfig{}).ok());
    const Status st = f.estimator->estimate(frames, 2, 1, 1, e);
    CHECK(st.code == StatusCode::kEmptySilhouette);
    CHECK(st.value == 1);
    CHECK(e.status.code == StatusCode::kEmptySilhouette);
    CHECK(f.estimator->estimate(frames, 1, 1, 1, e).code == StatusCode::kBadValue);
    EstimatorConfig bad;
    bad.k = kMaxK + 1;
    CHECK(f.estimator->init(f.view, bad).code == StatusCode::kAboveCapacity);
    CHECK_FALSE(f.estimator->initialised());
  }

  TEST_CASE("leave-one-out excludes the training sample itself from both neighbour searches") {
    BarFixture f;
    REQUIRE(f.estimator->init(f.view, EstimatorConfig{}).ok());
    const ModelView& mv = f.view.model;
    Estimate& e = *f.estimate;
    const int i = 60;
    const uint64_t* image = mv.packed_images + i * mv.words_per_image;
    REQUIRE(f.estimator->estimate_from_packed(image, mv.words_per_image, EstimateMethod::kOutOfSample, -1, e).ok());
    CHECK(e.neighbours[0] == i);
    CHECK(e.neighbour_hamming[0] == 0);
    REQUIRE(f.estimator->estimate_from_packed(image, mv.words_per_image, EstimateMethod::kOutOfSample, i, e).ok());
    for (int j = 0; j < e.k; ++j) CHECK(e.neighbours[j] != i);
    for (int j = 0; j < e.k_out; ++j) CHECK(e.manifold_neighbours[j] != i);
    // Without itself the nearest samples are one grid step (0.67°) away on either side.
    const double truth = 0.1 + 1.4 * i / 120.0;
    CHECK(std::abs(angle_of(e) - truth) * 180 / kPi < 2 * 0.67);
    CHECK(f.estimator->estimate_from_packed(image, 3, EstimateMethod::kOutOfSample, -1, e).code == StatusCode::kBadValue);
  }

  TEST_CASE("estimate_from_packed of the preprocessed frames equals estimate without the filter") {
    BarFixture f;
    EstimatorConfig cfg;
    cfg.filter = false;
    REQUIRE(f.estimator->init(f.view, cfg).ok());
    Estimate& a = *f.estimate;
    auto b = std::make_unique<Estimate>();
    REQUIRE(run_scene(*f.estimator, 0.9, 1, 1, a).ok());
    REQUIRE(f.estimator->estimate_from_packed(f.estimator->packed(), f.view.model.words_per_image,
                                              EstimateMethod::kOutOfSample, -1, *b).ok());
    for (int c = 0; c < 6; ++c) CHECK(a.pose[c] == b->pose[c]);
    for (int j = 0; j < a.k; ++j) CHECK(a.neighbours[j] == b->neighbours[j]);
  }

  TEST_CASE("the estimator also runs from a ModelView of plain arrays, as the trainer calls it") {
    const BlobContents c = test::bar_model(61, 0.1, 1.5, 8, 4);
    ModelView mv;
    mv.n = c.n; mv.m = c.m; mv.words_per_image = words_per_image(c.m); mv.d = c.d; mv.pose_dim = c.pose_dim;
    mv.k = c.k; mv.k_out = c.k_out; mv.reg = static_cast<float>(c.reg); mv.pose_encoding = c.pose_encoding;
    mv.packed_images = c.packed_images.data();
    mv.kernel_weights = c.kernel_weights.data();
    mv.training_embedding = c.training_embedding.data();
    mv.training_poses = c.training_poses.data();
    auto est = std::make_unique<Estimator>();
    auto e = std::make_unique<Estimate>();
    REQUIRE(est->init(mv, EstimatorConfig{}).ok());
    REQUIRE(run_scene(*est, 0.61, 1, 1, *e).ok());
    CHECK(std::abs(angle_of(*e) - 0.61) * 180 / kPi < 2.0);  // grid step 1.3° here
    mv.kernel_weights = nullptr;
    CHECK(est->init(mv, EstimatorConfig{}).code == StatusCode::kInvalidArgument);
  }

  TEST_CASE("the filter smooths a moving bar and restarts after a dropped trigger") {
    BarFixture f;
    EstimatorConfig cfg;
    cfg.kalman.measurement_std = 0.02f;
    cfg.kalman.acceleration_psd = 1.0f;
    REQUIRE(f.estimator->init(f.view, cfg).ok());
    Estimate& e = *f.estimate;
    uint64_t t_ns = 10'000'000'000ull;
    for (int i = 0; i < 30; ++i, t_ns += 10'000'000) {
      const double angle = 0.4 + 0.2 * i * 0.01;  // 0.2 rad/s
      REQUIRE(run_scene(*f.estimator, angle, 100 + i, t_ns, e, 200, 160).ok());
      CHECK(e.filter_reset == (i == 0));
      CHECK(std::abs(angle_of(e) - angle) * 180 / kPi < 1.5);
      float r[9];
      CHECK(rotation_from_rot6d(e.pose, r));  // filtered output is still a rotation
    }
    REQUIRE(run_scene(*f.estimator, 1.2, 200, t_ns, e, 200, 160).ok());  // sequence jump
    CHECK(e.filter_reset);
    CHECK(std::abs(angle_of(e) - 1.2) * 180 / kPi < 1.0);  // not dragged towards the old track
  }

  TEST_CASE("estimate() gives the smoothed pose of the trigger before, as the filter smooths the unfiltered poses") {
    BarFixture f;
    EstimatorConfig cfg;
    REQUIRE(cfg.kalman.smoothing_lag == 1);
    REQUIRE(f.estimator->init(f.view, cfg).ok());
    // The smoother is a second filter at the smoothing density (TemporalFilter).
    KalmanConfig smoother = cfg.kalman;
    smoother.acceleration_psd = smoother.smoothing_acceleration_psd;
    ConstantVelocityFilter reference;
    REQUIRE(reference.configure(smoother, f.view.model.pose_dim));
    Estimate& e = *f.estimate;
    const int32_t p = f.view.model.pose_dim;
    uint64_t t_ns = 10'000'000'000ull, previous_t_ns = 0;
    for (int i = 0; i < 12; ++i, t_ns += 33'333'333) {
      // Given a bar turning at 3 rad/s, one trigger after another
      const double angle = 0.4 + 0.1 * i;
      REQUIRE(run_scene(*f.estimator, angle, 100 + i, t_ns, e, 200, 160).ok());
      float filtered[kMaxPoseDim], smoothed[kMaxPoseDim];
      (void)reference.update(e.unfiltered_pose, 100 + i, t_ns, filtered);
      // Then from the second trigger on, the estimate carries the first one's smoothed pose: the
      // smoothing filter's own, projected, with its joints
      CHECK(e.smoothed_valid == (i > 0));
      if (i > 0) {
        uint64_t seq = 0;
        REQUIRE(reference.smoothed(smoothed, &seq, nullptr));
        REQUIRE(project_pose(f.view.model.pose_encoding, p, smoothed));
        CHECK(e.smoothed_sequence == 100 + static_cast<uint64_t>(i) - 1);
        CHECK(e.smoothed_timestamp_ns == previous_t_ns);
        for (int32_t c = 0; c < p; ++c) CHECK(e.smoothed_pose[c] == doctest::Approx(smoothed[c]).epsilon(1e-6));
        for (int32_t c = 0; c < 3; ++c)
          CHECK(e.smoothed_joint_directions[0][c] == doctest::Approx(e.smoothed_pose[c]).epsilon(1e-6));
        // and it lies between the previous causal estimate and the measurement after it
        CHECK(std::atan2(e.smoothed_pose[1], e.smoothed_pose[0]) == doctest::Approx(angle - 0.1).epsilon(0.05));
      }
      previous_t_ns = t_ns;
    }
    // After a sequence jump there is no smoothed pose until the new track has two frames
    REQUIRE(run_scene(*f.estimator, 1.2, 300, t_ns, e, 200, 160).ok());
    CHECK_FALSE(e.smoothed_valid);
    // and none without the filter
    cfg.filter = false;
    REQUIRE(f.estimator->init(f.view, cfg).ok());
    for (int i = 0; i < 3; ++i) {
      REQUIRE(run_scene(*f.estimator, 0.5, 400 + i, t_ns + i * 33'333'333ull, e, 200, 160).ok());
      CHECK_FALSE(e.smoothed_valid);
    }
  }
}

namespace {

// A blob of the two-bar scene (synthetic_model.h): 120 random angle pairs over 0.1 .. 1.5 rad, so
// each limb's angle is sampled 120 times but a pair of angles only sparsely (about 11 per axis).
struct TwoBarFixture {
  std::vector<uint8_t> blob = write_blob(test::two_bar_model(120, 0.1, 1.5, 77, 8, 4));
  BlobView view;
  std::unique_ptr<Estimator> estimator = std::make_unique<Estimator>();
  std::unique_ptr<Estimate> estimate = std::make_unique<Estimate>();
  TwoBarFixture() { REQUIRE(open_blob(blob.data(), blob.size(), view).ok()); }
};

// `image` (tile order) with tile bit b moved to bit order[b], as pack_tiles(…, order) packs it.
std::vector<uint64_t> reorder_bits(const uint64_t* image, int32_t m, const std::vector<uint16_t>& order) {
  std::vector<uint64_t> out(static_cast<size_t>(words_per_image(m)), 0);
  for (int32_t b = 0; b < m * kTileBits; ++b)
    if ((image[b / 64] >> (b % 64)) & 1u) {
      const uint32_t at = order[static_cast<size_t>(b)];
      out[at / 64] |= uint64_t(1) << (at % 64);
    }
  return out;
}

double joint_angle(const Estimate& e, int joint) { return std::atan2(e.pose[6 * joint + 1], e.pose[6 * joint]); }

// Part 0's neighbours as part-knn must choose them when every other image is a candidate: the k
// of least exact masked distance + pooled_weight × the distance of the 2×2-pooled images (+ with
// `previous`, bits × the squared distance of part 0's joints from it), ties to the nearer image
// and then the lower index; listed nearest first. Checks `e`'s neighbours and their distances.
void check_part0_choice(const Estimator& estimator, const ModelView& mv, const uint64_t* packed, int32_t self,
                        float pooled_weight, float bits, const float* previous, const Estimate& e) {
  const Pooled2Parts& pooled = estimator.pool2_parts();
  std::vector<uint64_t> query(static_cast<size_t>(pooled.words(0)));
  pooled.pool(packed, 0, query.data());
  const int32_t first = static_cast<int32_t>(mv.parts[0].first_joint) * 6;
  const int32_t end = first + static_cast<int32_t>(mv.parts[0].joint_count) * 6;
  struct Scored {
    float cost;
    uint32_t distance;
    int32_t index;
  };
  std::vector<Scored> all;
  for (int32_t i = 0; i < mv.n; ++i) {
    if (i == self) continue;
    const uint32_t d = hamming_masked(packed, mv.packed_images + int64_t(i) * mv.words_per_image, mv.part_masks,
                                      mv.words_per_image);
    const uint32_t p = hamming(query.data(), pooled.images(0) + int64_t(i) * pooled.words(0), pooled.words(0));
    float moved_sq = 0;
    for (int32_t c = first; previous != nullptr && c < end; ++c) {
      const float delta = mv.training_poses[int64_t(i) * mv.pose_dim + c] - previous[c];
      moved_sq += delta * delta;
    }
    all.push_back({static_cast<float>(d) + pooled_weight * static_cast<float>(p) + bits * moved_sq, d, i});
  }
  std::sort(all.begin(), all.end(), [](const Scored& a, const Scored& b) {
    return a.cost < b.cost || (a.cost == b.cost && (a.distance < b.distance || (a.distance == b.distance && a.index < b.index)));
  });
  std::vector<Scored> chosen(all.begin(), all.begin() + mv.k);
  std::sort(chosen.begin(), chosen.end(), [](const Scored& a, const Scored& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
  });
  REQUIRE(e.part_k == mv.k);
  for (int32_t i = 0; i < mv.k; ++i) CHECK(e.part_neighbours[0][i] == chosen[static_cast<size_t>(i)].index);
  for (int32_t i = 0; i < mv.k; ++i) CHECK(e.part_neighbour_hamming[0][i] == chosen[static_cast<size_t>(i)].distance);
}

}  // namespace

TEST_SUITE("firmware.estimator.part_knn") {
  TEST_CASE("init refuses part-knn on a model without parts, naming the reason") {
    BarFixture f;
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    const Status st = f.estimator->init(f.view, cfg);
    CHECK(st.code == StatusCode::kBadValue);
    CHECK(std::string(st.field) == "config.method (part-knn needs a blob with parts)");
    CHECK(st.value == 2);
    CHECK(st.limit == 1);
    CHECK_FALSE(f.estimator->initialised());
    CHECK(Estimator::default_method(f.view) == EstimateMethod::kOutOfSample);
    // Nor from a packed image, when initialised for another method.
    REQUIRE(f.estimator->init(f.view, EstimatorConfig{}).ok());
    const ModelView& mv = f.view.model;
    CHECK(f.estimator->estimate_from_packed(mv.packed_images, mv.words_per_image, EstimateMethod::kPartKnn, -1,
                                            *f.estimate).code == StatusCode::kBadValue);
  }

  TEST_CASE("one part of every joint with an all-ones mask gives exactly image-knn") {
    BlobContents c = test::bar_model(121, 0.1, 1.5, 8, 4);
    BlobPart all{};
    all.first_joint = 0;
    all.joint_count = 1;
    c.parts = {all};
    c.part_masks = test::tile_columns_mask(c.m, 0, kTileSide);
    const std::vector<uint8_t> blob = write_blob(c);
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    REQUIRE(view.model.part_count == 1);
    EstimatorConfig cfg;
    cfg.filter = false;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.pooled_distance_weight = 0;  // image-knn ranks by the exact distance alone
    auto est = std::make_unique<Estimator>();
    REQUIRE(est->init(view, cfg).ok());
    auto part = std::make_unique<Estimate>();
    auto image = std::make_unique<Estimate>();
    int compared = 0;
    for (double angle = 0.1 + 0.0031; angle < 1.5; angle += 0.0517) {
      REQUIRE(run_scene(*est, angle, 1, 1, *part).ok());
      REQUIRE(est->estimate_from_packed(est->packed(), view.model.words_per_image, EstimateMethod::kImageKnn, -1,
                                        *image).ok());
      CHECK(part->method == EstimateMethod::kPartKnn);
      for (int i = 0; i < 6; ++i) CHECK(part->pose[i] == image->pose[i]);
      REQUIRE(part->part_count == 1);
      REQUIRE(part->part_k == image->k);
      for (int j = 0; j < image->k; ++j) CHECK(part->part_neighbours[0][j] == image->neighbours[j]);
      CHECK(part->confidence == image->confidence);
      ++compared;
    }
    CHECK(compared == 28);
    // Leave-one-out too: both leave the sample out of their searches.
    const uint64_t* sample = view.model.packed_images + 40 * view.model.words_per_image;
    REQUIRE(est->estimate_from_packed(sample, view.model.words_per_image, EstimateMethod::kPartKnn, 40, *part).ok());
    REQUIRE(est->estimate_from_packed(sample, view.model.words_per_image, EstimateMethod::kImageKnn, 40, *image).ok());
    for (int i = 0; i < 6; ++i) CHECK(part->pose[i] == image->pose[i]);
  }

  TEST_CASE("on two independent limbs part-knn recovers pairs of angles never trained far better than image-knn") {
    TwoBarFixture f;
    CHECK(f.view.model.fixed_crop);
    CHECK(Estimator::default_method(f.view) == EstimateMethod::kPartKnn);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> angle(0.15, 1.45);
    std::vector<std::pair<double, double>> tests;
    for (int i = 0; i < 60; ++i) tests.emplace_back(angle(rng), angle(rng));
    double mean_deg[2] = {0, 0}, worst_deg[2] = {0, 0};
    const EstimateMethod methods[2] = {EstimateMethod::kImageKnn, EstimateMethod::kPartKnn};
    for (int mi = 0; mi < 2; ++mi) {
      EstimatorConfig cfg;
      cfg.method = methods[mi];
      cfg.filter = false;
      REQUIRE(f.estimator->init(f.view, cfg).ok());
      for (const auto& [a, b] : tests) {
        const std::vector<test::Mask> masks = test::two_bar_scene(a, b);
        const FrameView frames[2] = {masks[0].view(), masks[1].view()};
        Estimate& e = *f.estimate;
        REQUIRE(f.estimator->estimate(frames, 2, 1, 1, e).ok());
        REQUIRE(e.joint_count == 2);
        for (int joint = 0; joint < 2; ++joint) {
          const double err = std::abs(joint_angle(e, joint) - (joint == 0 ? a : b)) * 180 / kPi;
          mean_deg[mi] += err / (2.0 * static_cast<double>(tests.size()));
          worst_deg[mi] = std::fmax(worst_deg[mi], err);
        }
      }
    }
    MESSAGE("image-knn mean " << mean_deg[0] << " worst " << worst_deg[0] << " deg; part-knn mean " << mean_deg[1]
                              << " worst " << worst_deg[1] << " deg");
    // The bounds hold on x86-64 and on aarch64 and armhf under qemu, whose rounding differs.
    CHECK(mean_deg[1] < 0.2);
    CHECK(worst_deg[1] < 2.0);
    CHECK(mean_deg[0] > 3.0 * mean_deg[1]);
    CHECK(worst_deg[0] > worst_deg[1]);
  }

  TEST_CASE("part-knn's pooled scan gives the exact scan's estimate when every image is a candidate") {
    TwoBarFixture f;
    REQUIRE(f.view.model.n <= kMaxPool2Candidates);
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.filter = false;
    cfg.pooled_distance_weight = 0;  // the exact scan has no pooled distances to rank by
    auto exact = std::make_unique<Estimator>();
    cfg.pool2_candidates = 0;
    REQUIRE(exact->init(f.view, cfg).ok());
    // Both levels (4x4 then 2x2), and the 2x2 level alone.
    for (int32_t pool4 : {kMaxPool4Candidates, 0}) {
      CAPTURE(pool4);
      cfg.pool2_candidates = kMaxPool2Candidates;
      cfg.pool4_candidates = pool4;
      REQUIRE(f.estimator->init(f.view, cfg).ok());
      CHECK(f.estimator->pool4_parts().part_count() == (pool4 > 0 ? f.view.model.part_count : 0));
      auto e = std::make_unique<Estimate>();
      const ModelView& mv = f.view.model;
      for (int32_t j = 0; j < mv.n; j += 7) {
        const uint64_t* packed = mv.packed_images + int64_t(j) * mv.words_per_image;
        REQUIRE(exact->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, j, *e).ok());
        REQUIRE(f.estimator->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, j, *f.estimate).ok());
        for (int c = 0; c < 12; ++c) CHECK(f.estimate->pose[c] == e->pose[c]);
        REQUIRE(e->part_count == 2);
        for (int p = 0; p < e->part_count; ++p)
          for (int i = 0; i < e->part_k; ++i) CHECK(f.estimate->part_neighbours[p][i] == e->part_neighbours[p][i]);
        CHECK(f.estimate->confidence == e->confidence);
      }
    }
  }

  TEST_CASE("with fewer candidates than images the pooled scan finds the exact neighbours and angles") {
    // 4000 training pairs, queries never trained: the pooled bits must still rank the right images
    // among the first 64 (the default) of 3999, with the 4x4 level's 512 (the default) before
    // them, or fewer.
    const std::vector<uint8_t> blob = write_blob(test::two_bar_model(4000, 0.1, 1.5, 78, 8, 4));
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.filter = false;
    // The recall of the exact ranking: the pooled term would rank by another distance.
    cfg.pooled_distance_weight = 0;
    REQUIRE(cfg.pool2_candidates == 64);
    REQUIRE(cfg.pool4_candidates == 512);
    auto exact = std::make_unique<Estimator>();
    cfg.pool2_candidates = 0;
    REQUIRE(exact->init(view, cfg).ok());
    for (int32_t pool4 : {512, 0, 128}) {
      CAPTURE(pool4);
      cfg.pool2_candidates = 64;
      cfg.pool4_candidates = pool4;
      auto pooled = std::make_unique<Estimator>();
      REQUIRE(pooled->init(view, cfg).ok());
      auto a = std::make_unique<Estimate>(), b = std::make_unique<Estimate>();
      std::mt19937_64 rng(6);
      std::uniform_real_distribution<double> angle(0.15, 1.45);
      int32_t found = 0, total = 0;
      double worst_difference_deg = 0;
      for (int i = 0; i < 40; ++i) {
        const std::vector<test::Mask> masks = test::two_bar_scene(angle(rng), angle(rng));
        const FrameView frames[2] = {masks[0].view(), masks[1].view()};
        REQUIRE(pooled->estimate(frames, 2, 1, 1, *a).ok());
        REQUIRE(exact->estimate(frames, 2, 1, 1, *b).ok());
        REQUIRE(a->part_count == b->part_count);
        for (int p = 0; p < b->part_count; ++p)
          for (int j = 0; j < b->part_k; ++j) {
            ++total;
            const int32_t* pooled_neighbours = a->part_neighbours[p];
            found += std::count(pooled_neighbours, pooled_neighbours + a->part_k, b->part_neighbours[p][j]) > 0 ? 1 : 0;
          }
        for (int joint = 0; joint < 2; ++joint)
          worst_difference_deg =
              std::fmax(worst_difference_deg, std::abs(joint_angle(*a, joint) - joint_angle(*b, joint)) * 180 / kPi);
      }
      const double recall = static_cast<double>(found) / total;
      MESSAGE("4x4 candidates " << pool4 << ": the parts' neighbours found by the pooled scan: " << recall
                                << "; largest angle difference " << worst_difference_deg << " deg");
      CHECK(recall > 0.95);
      CHECK(worst_difference_deg < 0.5);
    }
  }

  TEST_CASE("the continuity prior takes each part's k candidates of least distance plus continuity_bits x pose distance") {
    // Given the two-limb model, every image a pooled candidate, and a previous pose far from the
    // query's (another training pose)
    TwoBarFixture f;
    const ModelView& mv = f.view.model;
    REQUIRE(mv.n <= kMaxPool2Candidates);
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.filter = false;
    cfg.pool2_candidates = kMaxPool2Candidates;
    cfg.pool4_candidates = 0;
    auto plain = std::make_unique<Estimator>();
    REQUIRE(plain->init(f.view, cfg).ok());
    auto base = std::make_unique<Estimate>();
    for (const float bits : {30.0f, 300.0f, 3000.0f}) {
      CAPTURE(bits);
      cfg.continuity_bits = bits;
      REQUIRE(f.estimator->init(f.view, cfg).ok());
      int32_t moved = 0, queries = 0;
      for (int32_t j = 0; j < mv.n; j += 11) {
        CAPTURE(j);
        const uint64_t* packed = mv.packed_images + int64_t(j) * mv.words_per_image;
        const int32_t other = (j + mv.n / 2) % mv.n;
        const float* previous = mv.training_poses + int64_t(other) * mv.pose_dim;
        REQUIRE(f.estimator->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, j, *f.estimate,
                                                  previous).ok());
        // Then part 0's neighbours are the test's own choice: the k of least masked distance
        // + the pooled term + bits x squared distance of part 0's joint from the previous pose
        check_part0_choice(*f.estimator, mv, packed, j, cfg.pooled_distance_weight, bits, previous, *f.estimate);
        // ... and without a previous pose it is the plain estimate
        REQUIRE(plain->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, j, *base).ok());
        const double to_previous = std::abs(joint_angle(*f.estimate, 0) - std::atan2(previous[1], previous[0]));
        const double plain_to_previous = std::abs(joint_angle(*base, 0) - std::atan2(previous[1], previous[0]));
        if (bits == 3000.0f && plain_to_previous > 0.2) {  // a previous pose far from where the image alone puts the limb
          moved += to_previous < plain_to_previous - 1e-3 ? 1 : 0;
          ++queries;
        }
        REQUIRE(f.estimator->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, j, *f.estimate).ok());
        for (int c = 0; c < 12; ++c) CHECK(f.estimate->pose[c] == base->pose[c]);
      }
      // (and at the largest weight it leans, whenever the previous pose is far)
      if (bits == 3000.0f) {
        REQUIRE(queries > 3);
        CHECK(moved == queries);
      }
    }
  }

  TEST_CASE("pooled_distance_weight ranks each part's candidates by exact + weight x 2x2-pooled distance") {
    // Given the two-limb model and every image a pooled candidate
    TwoBarFixture f;
    const ModelView& mv = f.view.model;
    REQUIRE(mv.n <= kMaxPool2Candidates);
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.filter = false;
    cfg.pool2_candidates = kMaxPool2Candidates;
    cfg.pool4_candidates = 0;
    cfg.pooled_distance_weight = 0;
    auto plain = std::make_unique<Estimator>();
    REQUIRE(plain->init(f.view, cfg).ok());
    auto base = std::make_unique<Estimate>();
    for (const float weight : {0.0f, 1.0f, 4.0f}) {
      CAPTURE(weight);
      cfg.pooled_distance_weight = weight;
      REQUIRE(f.estimator->init(f.view, cfg).ok());
      int32_t differs = 0;
      for (int32_t j = 0; j < mv.n; j += 7) {
        CAPTURE(j);
        const uint64_t* packed = mv.packed_images + int64_t(j) * mv.words_per_image;
        REQUIRE(f.estimator->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, j, *f.estimate).ok());
        // Then part 0's neighbours are the k of least masked distance + weight x the Hamming
        // distance of the 2x2-pooled images, nearest (exact) first
        check_part0_choice(*f.estimator, mv, packed, j, weight, 0.0f, nullptr, *f.estimate);
        // and weight 0 is the plain exact ranking
        REQUIRE(plain->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, j, *base).ok());
        bool same = true;
        for (int32_t i = 0; i < mv.k; ++i) same = same && f.estimate->part_neighbours[0][i] == base->part_neighbours[0][i];
        if (weight == 0.0f) CHECK(same);
        differs += same ? 0 : 1;
      }
      // (a large weight does change some choices)
      if (weight == 4.0f) CHECK(differs > 0);
    }
  }

  TEST_CASE("estimate() keeps the previous pose for the continuity prior while the triggers run on, and drops it after a gap") {
    // Given the continuity prior and three scenes
    TwoBarFixture f;
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.filter = false;
    cfg.continuity_bits = 300;
    REQUIRE(f.estimator->init(f.view, cfg).ok());
    auto reference = std::make_unique<Estimator>();
    REQUIRE(reference->init(f.view, cfg).ok());
    const std::vector<test::Mask> a = test::two_bar_scene(0.3, 1.2), b = test::two_bar_scene(0.8, 0.7),
                                  c = test::two_bar_scene(1.3, 0.2);
    const FrameView fa[2] = {a[0].view(), a[1].view()}, fb[2] = {b[0].view(), b[1].view()}, fc[2] = {c[0].view(), c[1].view()};
    auto first = std::make_unique<Estimate>(), expected = std::make_unique<Estimate>();
    const ModelView& mv = f.view.model;
    // When trigger 2 follows trigger 1, 10 ms later
    REQUIRE(f.estimator->estimate(fa, 2, 1, 1'000'000'000, *first).ok());
    REQUIRE(f.estimator->estimate(fb, 2, 2, 1'010'000'000, *f.estimate).ok());
    // Then its estimate is the one with trigger 1's pose as the previous pose (and it differs from none)
    REQUIRE(reference->estimate(fb, 2, 9, 1, *expected).ok());
    std::vector<uint64_t> packed(reference->packed(), reference->packed() + mv.words_per_image);
    REQUIRE(reference->estimate_from_packed(packed.data(), mv.words_per_image, EstimateMethod::kPartKnn, -1, *expected,
                                            first->unfiltered_pose).ok());
    for (int i = 0; i < 12; ++i) CHECK(f.estimate->unfiltered_pose[i] == expected->unfiltered_pose[i]);
    REQUIRE(reference->estimate_from_packed(packed.data(), mv.words_per_image, EstimateMethod::kPartKnn, -1, *expected).ok());
    bool differs = false;
    for (int i = 0; i < 12; ++i) differs = differs || f.estimate->unfiltered_pose[i] != expected->unfiltered_pose[i];
    CHECK(differs);
    // And after a skipped trigger, a late one or reset_filter() there is no previous pose
    auto fresh = std::make_unique<Estimator>();
    REQUIRE(fresh->init(f.view, cfg).ok());
    REQUIRE(fresh->estimate(fc, 2, 1, 1, *expected).ok());
    REQUIRE(f.estimator->estimate(fc, 2, 4, 1'030'000'000, *f.estimate).ok());  // trigger 3 was lost
    for (int i = 0; i < 12; ++i) CHECK(f.estimate->unfiltered_pose[i] == expected->unfiltered_pose[i]);
    REQUIRE(f.estimator->estimate(fb, 2, 5, 1'030'000'000 + cfg.kalman.max_gap_ns + 1, *f.estimate).ok());  // too late
    REQUIRE(fresh->init(f.view, cfg).ok());
    REQUIRE(fresh->estimate(fb, 2, 1, 1, *expected).ok());
    for (int i = 0; i < 12; ++i) CHECK(f.estimate->unfiltered_pose[i] == expected->unfiltered_pose[i]);
    f.estimator->reset_filter();
    REQUIRE(f.estimator->estimate(fa, 2, 6, 1'200'000'000, *f.estimate).ok());
    REQUIRE(fresh->init(f.view, cfg).ok());
    REQUIRE(fresh->estimate(fa, 2, 1, 1, *expected).ok());
    for (int i = 0; i < 12; ++i) CHECK(f.estimate->unfiltered_pose[i] == expected->unfiltered_pose[i]);
  }

  TEST_CASE("init refuses a negative or non-finite continuity_bits, pooled_distance_weight, twist_fusion and image_reg, naming the field") {
    TwoBarFixture f;
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    for (const float bad : {-1.0f, NAN, INFINITY}) {
      cfg.continuity_bits = bad;
      const Status st = f.estimator->init(f.view, cfg);
      CHECK(st.code == StatusCode::kBadValue);
      CHECK(std::string(st.field) == "config.continuity_bits");
      CHECK_FALSE(f.estimator->initialised());
    }
    cfg.continuity_bits = 0;
    for (const float bad : {-0.5f, NAN, INFINITY}) {
      cfg.pooled_distance_weight = bad;
      const Status st = f.estimator->init(f.view, cfg);
      CHECK(st.code == StatusCode::kBadValue);
      CHECK(std::string(st.field) == "config.pooled_distance_weight");
      CHECK_FALSE(f.estimator->initialised());
    }
    cfg.pooled_distance_weight = 0;
    for (const float bad : {-0.5f, NAN, INFINITY}) {
      cfg.twist_fusion = bad;
      const Status st = f.estimator->init(f.view, cfg);
      CHECK(st.code == StatusCode::kBadValue);
      CHECK(std::string(st.field) == "config.twist_fusion");
      CHECK_FALSE(f.estimator->initialised());
    }
    cfg.twist_fusion = 0;
    for (const float bad : {-0.001f, 1.5f, NAN}) {
      cfg.image_reg = bad;
      const Status st = f.estimator->init(f.view, cfg);
      CHECK(st.code == StatusCode::kBadValue);
      CHECK(std::string(st.field) == "config.image_reg");
    }
    // A larger regulariser evens the weights out (towards 1/k); 0 keeps the model's
    cfg.image_reg = 0;
    cfg.filter = false;
    REQUIRE(f.estimator->init(f.view, cfg).ok());
    const ModelView& mv = f.view.model;
    const uint64_t* packed = mv.packed_images + 5 * mv.words_per_image;
    REQUIRE(f.estimator->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, 5, *f.estimate).ok());
    const auto spread = [&] {
      float sum = 0;
      const Estimate& e = *f.estimate;
      for (int p = 0; p < e.part_count; ++p)
        for (int i = 0; i < e.part_k; ++i) sum += std::abs(e.part_neighbour_weights[p][i] - 1.0f / e.part_k);
      return sum;
    };
    REQUIRE(f.estimate->part_count > 0);
    const float spread_model = spread();
    cfg.image_reg = 1.0f;
    REQUIRE(f.estimator->init(f.view, cfg).ok());
    REQUIRE(f.estimator->estimate_from_packed(packed, mv.words_per_image, EstimateMethod::kPartKnn, 5, *f.estimate).ok());
    const float spread_large = spread();
    CHECK(spread_large < 0.5f * spread_model);
  }

  TEST_CASE("init checks pool2_candidates and pool4_candidates against k, each other and the capacities") {
    TwoBarFixture f;
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    const int32_t k = f.view.model.k;
    // One below the minimum, one above the capacity and a negative count are refused, naming the
    // field; the minimum itself is taken.
    const auto check_bounds = [&](int32_t EstimatorConfig::*count, const char* name, int32_t minimum, int32_t capacity) {
      CAPTURE(name);
      cfg.*count = minimum - 1;
      Status st = f.estimator->init(f.view, cfg);
      CHECK(st.code == StatusCode::kBelowMinimum);
      CHECK(std::string(st.field) == name);
      CHECK(st.limit == minimum);
      CHECK_FALSE(f.estimator->initialised());
      cfg.*count = capacity + 1;
      st = f.estimator->init(f.view, cfg);
      CHECK(st.code == StatusCode::kAboveCapacity);
      CHECK(st.limit == capacity);
      cfg.*count = -1;
      CHECK(f.estimator->init(f.view, cfg).code == StatusCode::kBelowMinimum);
      cfg.*count = minimum;
      CHECK(f.estimator->init(f.view, cfg).ok());
    };
    check_bounds(&EstimatorConfig::pool2_candidates, "config.pool2_candidates", k, kMaxPool2Candidates);
    // The 4x4 level hands the 2x2 one at least the 2x2 level's own count (k here).
    check_bounds(&EstimatorConfig::pool4_candidates, "config.pool4_candidates", cfg.pool2_candidates,
                 kMaxPool4Candidates);
    cfg.pool4_candidates = 0;
    CHECK(f.estimator->init(f.view, cfg).ok());
    CHECK(f.estimator->pool4_parts().part_count() == 0);
  }

  TEST_CASE("a part is a limb when its second joint hangs off its first through inactive joints only") {
    // Given the two-limb model's two joints in one part, as siblings of the root
    const BlobContents model = test::two_bar_model(60, 0.1, 1.5, 77, 8, 4);
    BlobContents c = model;
    test::join_two_bar_parts(c, false);
    const auto limbs_of = [](const BlobContents& contents, bool& limb) {
      const std::vector<uint8_t> bytes = write_blob(contents);
      BlobView view;
      REQUIRE(open_blob(bytes.data(), bytes.size(), view).ok());
      EstimatorConfig cfg;
      cfg.filter = false;
      cfg.method = EstimateMethod::kPartKnn;
      auto est = std::make_unique<Estimator>();
      REQUIRE(est->init(view, cfg).ok());
      limb = est->limb_parts()[0];
      // and part-knn estimates either way
      auto e = std::make_unique<Estimate>();
      CHECK(est->estimate_from_packed(view.model.packed_images, view.model.words_per_image, EstimateMethod::kPartKnn, 0,
                                      *e).ok());
    };
    bool limb = true;
    limbs_of(c, limb);
    CHECK_FALSE(limb);
    // When the second hangs off the first through an inactive joint (root, left, mid, right)
    c = model;
    test::join_two_bar_parts(c, true);
    limbs_of(c, limb);
    CHECK(limb);
    // and when it is the first's child
    BlobContents direct = c;
    direct.joints = {c.joints[0], c.joints[1], c.joints[3]};
    direct.joints[2].parent = 1;
    limbs_of(direct, limb);
    CHECK(limb);
    // But not when the part holds one joint
    BlobContents single = c;
    single.parts[0].joint_count = 1;
    limbs_of(single, limb);
    CHECK_FALSE(limb);
  }

  TEST_CASE("a bit order changes nothing but speed: the reordered two-limb model gives the same part-knn estimates") {
    // The model as trained (bits in tile order, masks in tile order) and the same model with its
    // bits ordered by part: each part's bits, shuffled among themselves, form one run.
    const BlobContents plain = test::two_bar_model(120, 0.1, 1.5, 77, 8, 4);
    const int32_t m = plain.m, words = words_per_image(m), bits = m * kTileBits;
    std::mt19937_64 rng(8);
    std::vector<uint16_t> order(static_cast<size_t>(bits));
    std::vector<int32_t> left, right;
    for (int32_t b = 0; b < bits; ++b) ((plain.part_masks[static_cast<size_t>(b / 64)] >> (b % 64)) & 1u ? left : right).push_back(b);
    REQUIRE(left.size() == right.size());
    std::shuffle(left.begin(), left.end(), rng);
    std::shuffle(right.begin(), right.end(), rng);
    uint16_t next = 0;
    for (int32_t b : left) order[static_cast<size_t>(b)] = next++;
    for (int32_t b : right) order[static_cast<size_t>(b)] = next++;
    BlobContents reordered = plain;
    reordered.bit_order = order;
    for (int32_t j = 0; j < plain.n; ++j) {
      const std::vector<uint64_t> r = reorder_bits(plain.packed_images.data() + int64_t(j) * words, m, order);
      std::copy(r.begin(), r.end(), reordered.packed_images.begin() + int64_t(j) * words);
    }
    for (int32_t p = 0; p < 2; ++p) {
      const std::vector<uint64_t> r = reorder_bits(plain.part_masks.data() + int64_t(p) * words, m, order);
      std::copy(r.begin(), r.end(), reordered.part_masks.begin() + int64_t(p) * words);
    }
    // Part 0's mask is now the first 3600 bits: words [0, 57) with the last one half full.
    CHECK(reordered.part_masks[0] == ~uint64_t(0));
    CHECK(reordered.part_masks[56] == (uint64_t(1) << 16) - 1);
    CHECK(reordered.part_masks[57] == 0);
    const std::vector<uint8_t> blob_plain = write_blob(plain), blob_reordered = write_blob(reordered);
    BlobView view_plain, view_reordered;
    REQUIRE(open_blob(blob_plain.data(), blob_plain.size(), view_plain).ok());
    REQUIRE(open_blob(blob_reordered.data(), blob_reordered.size(), view_reordered).ok());
    REQUIRE(view_reordered.model.bit_order != nullptr);
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.filter = false;
    auto est_plain = std::make_unique<Estimator>(), est_reordered = std::make_unique<Estimator>();
    REQUIRE(est_plain->init(view_plain, cfg).ok());
    REQUIRE(est_reordered->init(view_reordered, cfg).ok());
    const ConfidenceCalibration& cp = est_plain->confidence_calibration();
    const ConfidenceCalibration& cr = est_reordered->confidence_calibration();
    CHECK(cp.typical_part_residual_bits == cr.typical_part_residual_bits);
    CHECK(cp.typical_part_hamming_bits == cr.typical_part_hamming_bits);
    CHECK(cp.score_p95_part_knn == cr.score_p95_part_knn);
    for (int32_t c = 0; c < m; ++c) CHECK(cp.typical_part_camera_residual_bits[c] == cr.typical_part_camera_residual_bits[c]);
    auto a_est = std::make_unique<Estimate>(), b_est = std::make_unique<Estimate>();
    std::uniform_real_distribution<double> angle(0.15, 1.45);
    for (int i = 0; i < 20; ++i) {
      const double a = angle(rng), b = angle(rng);
      CAPTURE(a);
      CAPTURE(b);
      const std::vector<test::Mask> masks = test::two_bar_scene(a, b);
      const FrameView frames[2] = {masks[0].view(), masks[1].view()};
      REQUIRE(est_plain->estimate(frames, 2, 1, 1, *a_est).ok());
      REQUIRE(est_reordered->estimate(frames, 2, 1, 1, *b_est).ok());
      // estimate() packed the frames through the blob's bit order.
      const std::vector<uint64_t> expect = reorder_bits(est_plain->packed(), m, order);
      CHECK(std::equal(expect.begin(), expect.end(), est_reordered->packed()));
      for (int c = 0; c < 12; ++c) CHECK(b_est->pose[c] == a_est->pose[c]);
      REQUIRE(a_est->part_count == 2);
      REQUIRE(b_est->part_count == a_est->part_count);
      REQUIRE(b_est->part_k == a_est->part_k);
      for (int p = 0; p < a_est->part_count; ++p) {
        for (int j = 0; j < a_est->part_k; ++j) {
          CHECK(b_est->part_neighbours[p][j] == a_est->part_neighbours[p][j]);
          CHECK(b_est->part_neighbour_hamming[p][j] == a_est->part_neighbour_hamming[p][j]);
          CHECK(b_est->part_neighbour_weights[p][j] == a_est->part_neighbour_weights[p][j]);
        }
        CHECK(b_est->part_residual_bits[p] == a_est->part_residual_bits[p]);
      }
      CHECK(b_est->confidence == a_est->confidence);
      // The per-camera residual counts each camera's bits wherever the bit order put them.
      REQUIRE(b_est->camera_count == m);
      for (int32_t c = 0; c < m; ++c) CHECK(b_est->camera_residual[c] == a_est->camera_residual[c]);
    }
  }

  TEST_CASE("a joint outside every part comes from image-knn, the parts' joints from their masks") {
    // The two-limb model with a third active joint (rotation about z by a + b) in no part.
    BlobContents c = test::two_bar_model(120, 0.1, 1.5, 77, 8, 4);
    std::vector<float> poses;
    for (int32_t j = 0; j < c.n; ++j) {
      const float* p = c.training_poses.data() + int64_t(j) * 12;
      poses.insert(poses.end(), p, p + 12);
      float six[6];
      test::rot6d_about_z(std::atan2(double(p[1]), double(p[0])) + std::atan2(double(p[7]), double(p[6])), six);
      poses.insert(poses.end(), six, six + 6);
    }
    c.training_poses = poses;
    c.pose_dim = 18;
    const float zero[3] = {0, 0, 0}, x_axis[3] = {1, 0, 0};
    c.joints.push_back(make_blob_joint("third", 0, true, zero, x_axis));
    const std::vector<uint8_t> blob = write_blob(c);
    BlobView view;
    REQUIRE(open_blob(blob.data(), blob.size(), view).ok());
    REQUIRE(view.model.part_count == 2);
    EstimatorConfig cfg;
    cfg.method = EstimateMethod::kPartKnn;
    cfg.filter = false;
    auto est = std::make_unique<Estimator>();
    REQUIRE(est->init(view, cfg).ok());
    // The same model with its parts only: part-knn's limbs do not depend on the third joint.
    const std::vector<uint8_t> blob2 = write_blob(test::two_bar_model(120, 0.1, 1.5, 77, 8, 4));
    BlobView view2;
    REQUIRE(open_blob(blob2.data(), blob2.size(), view2).ok());
    auto est2 = std::make_unique<Estimator>();
    REQUIRE(est2->init(view2, cfg).ok());
    auto part = std::make_unique<Estimate>(), image = std::make_unique<Estimate>(), two = std::make_unique<Estimate>();
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> angle(0.15, 1.45);
    int differs = 0;
    for (int i = 0; i < 20; ++i) {
      const double a = angle(rng), b = angle(rng);
      CAPTURE(a);
      CAPTURE(b);
      const std::vector<test::Mask> masks = test::two_bar_scene(a, b);
      const FrameView frames[2] = {masks[0].view(), masks[1].view()};
      REQUIRE(est->estimate(frames, 2, 1, 1, *part).ok());
      REQUIRE(part->joint_count == 3);
      REQUIRE(est->estimate_from_packed(est->packed(), view.model.words_per_image, EstimateMethod::kImageKnn, -1,
                                        *image).ok());
      REQUIRE(est2->estimate(frames, 2, 1, 1, *two).ok());
      for (int c6 = 12; c6 < 18; ++c6) CHECK(part->pose[c6] == image->pose[c6]);
      for (int c6 = 0; c6 < 12; ++c6) CHECK(part->pose[c6] == two->pose[c6]);
      for (int c6 = 0; c6 < 12; ++c6) differs += part->pose[c6] != image->pose[c6];
      // The whole-image fields are image-knn's; the parts' are those of the model with parts only,
      // which scans no whole image.
      REQUIRE(part->k == image->k);
      for (int j = 0; j < part->k; ++j) CHECK(part->neighbours[j] == image->neighbours[j]);
      CHECK(part->image_residual_bits == image->image_residual_bits);
      CHECK(two->k == 0);
      REQUIRE(part->part_count == 2);
      REQUIRE(two->part_count == 2);
      for (int p = 0; p < 2; ++p) {
        for (int j = 0; j < part->part_k; ++j) CHECK(part->part_neighbours[p][j] == two->part_neighbours[p][j]);
        CHECK(part->part_residual_bits[p] == two->part_residual_bits[p]);
      }
      CHECK(part->confidence == two->confidence);
    }
    CHECK(differs > 0);  // the limbs are part-knn's, not image-knn's
  }
}
