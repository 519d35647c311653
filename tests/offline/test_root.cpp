// The actor's root against the simulator's ground truth: the firmware's root stages (root.h),
// fitted by the trainer's fit_root on placed renders, on test renders over the area and yaw range.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "blob_writer.h"
#include "mocap/estimator.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/root_fit.h"
#include "mocap/offline/training_parts.h"
#include "mocap/offline/silhouette_noise.h"
#include "mocap/offline/training_set.h"
#include "mocap/pose.h"
#include "mocap/preprocess.h"
#include "mocap/root.h"
#include "mocap/sim/noise.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/rig.h"
#include "mocap/sim/skinning.h"

using namespace mocap;
using namespace mocap::offline;

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

const sim::Body& body() {
  static const sim::Body b = sim::load_body(sim::default_body_path());
  return b;
}

const sim::Rig& rig() {
  static const sim::Rig r = sim::load_rig(MOCAP_DATA_DIR "/rigs/paper_2cam.toml");
  return r;
}

// A placed pose set rendered with the root measured, as mocap-train and mocap-eval render theirs.
TrainingSet placed_set(const std::string& poses, const std::string& placement, const BlobRoot& band) {
  sim::PoseSet set = sim::make_pose_set(poses, body());
  sim::apply_placement(sim::parse_placement(placement), body(), set);
  RenderSetOptions options;
  options.root = band;
  options.root_cameras = blob_cameras(rig().cameras);
  return render_training_set(rig(), body(), set, 2, false, nullptr, NoiseTarget::kSilhouetteBox, options);
}

// Views of rendered masks, camera order, as a device hands them over.
void frame_views(const std::vector<sim::CameraImage>& images, FrameView* out) {
  for (size_t c = 0; c < images.size(); ++c)
    out[c] = FrameView{images[c].mask.data(), images[c].width_px, images[c].height_px, images[c].width_px};
}

// The root record of the model trained over 1 m x 1 m and ±30° (fitted once).
const BlobRoot& trained_root() {
  static const BlobRoot root = [] {
    const BlobRoot band = root_band(body(), sim::parse_placement("area=1,yaw=30,seed=5"));
    return fit_root(placed_set("left-arm:120:1", "area=1,yaw=30,seed=5", band), band);
  }();
  return root;
}

// The estimate of one pose rendered in the paper rig, from its frames (the device's path).
Status estimate_rendered(Estimator& estimator, sim::Renderer& renderer, const sim::Pose& pose, uint64_t sequence,
                         Estimate& out) {
  std::vector<Eigen::Vector3f> positions;
  std::vector<sim::CameraImage> images;
  sim::skin(body(), pose, positions);
  renderer.render(positions, images);
  FrameView frames[2];
  frame_views(images, frames);
  return estimator.estimate(frames, 2, sequence, 1000 * sequence, out);
}

// An image-knn model of `train` with `root`, bound to an unfiltered estimator.
struct BoundModel {
  std::vector<uint8_t> bytes;
  BlobView blob;
  std::unique_ptr<Estimator> estimator = std::make_unique<Estimator>();
};
std::unique_ptr<BoundModel> image_knn_model(const TrainingSet& train, const BlobRoot& root) {
  BlobContents contents = make_blob_contents(train, rig(), body(), nullptr, 8, 4, 1e-3, "A", 1, "test",
                                             EstimateMethod::kImageKnn);
  contents.root = root;
  auto model = std::make_unique<BoundModel>();
  model->bytes = write_blob(contents);
  REQUIRE(open_blob(model->bytes.data(), model->bytes.size(), model->blob).ok());
  EstimatorConfig config;
  config.method = EstimateMethod::kImageKnn;
  config.filter = false;
  REQUIRE(model->estimator->init(model->blob, config).ok());
  return model;
}

}  // namespace

TEST_SUITE("offline.root") {
  TEST_CASE("the root is within 2 cm and 2 degrees of the truth anywhere in 1 m x 1 m, turned up to 30 degrees") {
    const BlobRoot& root = trained_root();
    const TrainingSet test = placed_set("left-arm:60:9", "area=1,yaw=30,seed=77", root);
    double position_sum_mm = 0, yaw_sum_deg = 0, position_max_mm = 0;
    for (int32_t q = 0; q < test.n; ++q) {
      CAPTURE(q);
      REQUIRE(test.root_status[static_cast<size_t>(q)].ok());
      RootEstimate estimate;
      REQUIRE(estimate_root(test.root_measurements[static_cast<size_t>(q)], root, estimate).ok());
      const sim::PlacementTruth& truth = test.root_truth[static_cast<size_t>(q)];
      const Eigen::Vector3d position(estimate.position_m[0], estimate.position_m[1], estimate.position_m[2]);
      const double error_mm = 1e3 * (position - truth.root_position_m).norm();
      position_sum_mm += error_mm;
      position_max_mm = std::max(position_max_mm, error_mm);
      yaw_sum_deg += std::abs(estimate.yaw_rad - truth.root_yaw_rad) * kDegPerRad;
    }
    MESSAGE("root position error mean " << position_sum_mm / test.n << " mm, max " << position_max_mm
                                        << " mm; yaw error mean " << yaw_sum_deg / test.n << " deg");
    CHECK(position_sum_mm / test.n < 20.0);
    CHECK(yaw_sum_deg / test.n < 2.0);
  }

  TEST_CASE("the estimator's root from the frames is the root the offline stages give, bit for bit") {
    const BlobRoot& root = trained_root();
    TrainingSet train = placed_set("left-arm:40:3", "area=1,yaw=30,seed=5", root);
    const auto model = image_knn_model(train, root);
    const BlobView& blob = model->blob;
    Estimator* estimator = model->estimator.get();

    sim::PoseSet set = sim::make_pose_set("left-arm:5:11", body());
    sim::apply_placement(sim::parse_placement("area=1,yaw=30,seed=12"), body(), set);
    RenderSetOptions options = blob_preprocessing(blob.model);
    const TrainingSet offline = render_training_set(rig(), body(), set, 1, false, nullptr, NoiseTarget::kSilhouetteBox, options);
    sim::Renderer renderer(rig(), body().triangles, static_cast<uint32_t>(body().vertex_count()));
    Estimate e;
    for (int32_t q = 0; q < 5; ++q) {
      CAPTURE(q);
      REQUIRE(estimate_rendered(*estimator, renderer, set.poses[static_cast<size_t>(q)], static_cast<uint64_t>(q), e).ok());
      RootEstimate expected;
      REQUIRE(estimate_root(offline.root_measurements[static_cast<size_t>(q)], root, expected).ok());
      CHECK(e.root_valid);
      for (int c = 0; c < 3; ++c) CHECK(e.unfiltered_root_position_m[c] == expected.position_m[c]);
      CHECK(e.unfiltered_root_yaw_rad == expected.yaw_rad);
      // Without the filter the output is the measurement.
      CHECK(e.root_position_m[0] == expected.position_m[0]);
    }
  }

  TEST_CASE("a camera that sees nothing, a frame of the wrong size or a root off the trained area gives a status, not a root") {
    const BlobRoot& root = trained_root();
    sim::PoseSet set = sim::make_pose_set("left-arm:1:4", body());
    sim::Renderer renderer(rig(), body().triangles, static_cast<uint32_t>(body().vertex_count()));
    std::vector<Eigen::Vector3f> positions;
    std::vector<sim::CameraImage> images;
    const std::vector<BlobCamera> cameras = blob_cameras(rig().cameras);
    const auto measure = [&](const std::string& placement, RootMeasurement& out, bool blank_camera_1,
                             int32_t width_cut) {
      sim::PoseSet placed = set;
      sim::apply_placement(sim::parse_placement(placement), body(), placed);
      sim::skin(body(), placed.poses[0], positions);
      renderer.render(positions, images);
      if (blank_camera_1) std::fill(images[1].mask.begin(), images[1].mask.end(), 0);
      FrameView frames[2];
      frame_views(images, frames);
      for (FrameView& f : frames) f.width -= width_cut;
      return measure_root(frames, 2, cameras.data(), root, 1, out);
    };
    RootMeasurement m;
    Status st = measure("none", m, true, 0);
    CHECK(st.code == StatusCode::kEmptySilhouette);
    CHECK(st.value == 1);
    st = measure("none", m, false, 8);
    CHECK(st.code == StatusCode::kBadValue);
    CHECK(std::string(st.field) == "frame[0].width");
    REQUIRE(measure("x=0.8,z=0.1", m, false, 0).ok());
    RootEstimate estimate;
    st = estimate_root(m, root, estimate);
    CHECK(st.code == StatusCode::kOutsideTrainedArea);
    CHECK(std::string(st.field) == "root x (mm from the centre)");
    REQUIRE(measure("x=0.1,z=-0.75", m, false, 0).ok());
    st = estimate_root(m, root, estimate);
    CHECK(st.code == StatusCode::kOutsideTrainedArea);
    CHECK(std::string(st.field) == "root z (mm from the centre)");
  }

  TEST_CASE("a model trained on the centre spot measures a turn: it takes it out of the pose within the margin, refuses it beyond") {
    // Given a centre-spot model whose root was fitted on its own turned renders
    const BlobRoot band = root_band(body(), sim::PlacementSpec{});
    TrainingSet train = placed_set("left-arm:1500:1", "none", band);
    const sim::PoseSet unplaced = sim::make_pose_set("left-arm:1500:1", body());
    const BlobRoot root = fit_root(render_root_set(rig(), body(), root_set_poses(unplaced), band, 2), band);
    const auto model = image_knn_model(train, root);
    const BlobView& blob = model->blob;
    Estimator* estimator = model->estimator.get();
    float rest[3] = {};
    for (int32_t j = 0; j < blob.joint_count; ++j)
      if (blob.joints[j].active)
        for (int c = 0; c < 3; ++c) rest[c] = blob.joints[j].rest_bone_direction[c];
    const auto direction_error_deg = [&](const float* six, const Eigen::VectorXd& truth) {
      float r[9], t6[6], rt[9];
      for (int c = 0; c < 6; ++c) t6[c] = static_cast<float>(truth(c));
      REQUIRE(rotation_from_rot6d(six, r));
      REQUIRE(rotation_from_rot6d(t6, rt));
      double dot = 0;
      for (int row = 0; row < 3; ++row)
        dot += double(r[3 * row] * rest[0] + r[3 * row + 1] * rest[1] + r[3 * row + 2] * rest[2]) *
               double(rt[3 * row] * rest[0] + rt[3 * row + 1] * rest[1] + rt[3 * row + 2] * rest[2]);
      return std::acos(std::clamp(dot, -1.0, 1.0)) * kDegPerRad;
    };

    // When actors turned by 4 degrees (inside the 5 degree margin) are estimated from their frames
    sim::PoseSet set = sim::make_pose_set("left-arm:24:13", body());
    sim::apply_placement(sim::parse_placement("yaw=4"), body(), set);
    const TrainingSet offline = render_training_set(rig(), body(), set, 1, false, nullptr, NoiseTarget::kSilhouetteBox,
                                                    blob_preprocessing(blob.model));
    sim::Renderer renderer(rig(), body().triangles, static_cast<uint32_t>(body().vertex_count()));
    Estimate e, found;
    double turned_sum = 0, found_sum = 0, yaw_error_max = 0;
    for (int32_t q = 0; q < offline.n; ++q) {
      CAPTURE(q);
      REQUIRE(estimate_rendered(*estimator, renderer, set.poses[static_cast<size_t>(q)], static_cast<uint64_t>(q), e).ok());
      yaw_error_max = std::max(yaw_error_max, std::abs(e.root_yaw_rad * kDegPerRad - 4.0));
      // The same tiles through the packed path keep the pose in the images' frame
      const uint64_t* packed = offline.images.data() + static_cast<size_t>(q) * offline.words_per_image;
      REQUIRE(estimator->estimate_from_packed(packed, offline.words_per_image, EstimateMethod::kImageKnn, -1, found).ok());
      float turned[6];
      std::copy(found.pose, found.pose + 6, turned);
      RootEstimate r;
      r.yaw_rad = e.root_yaw_rad;
      estimator->take_out_turn(r, turned);
      for (int c = 0; c < 6; ++c) CHECK(e.pose[c] == doctest::Approx(turned[c]).epsilon(1e-6));
      turned_sum += direction_error_deg(e.pose, offline.poses.row(q).transpose());
      found_sum += direction_error_deg(found.pose, offline.poses.row(q).transpose());
    }
    // Then the root sees the turn and the arm's error drops by much of it
    MESSAGE("yaw error max " << yaw_error_max << " deg; arm direction error " << found_sum / offline.n
                             << " deg in the images' frame, " << turned_sum / offline.n << " deg with the turn taken out");
    CHECK(yaw_error_max < 0.5);
    CHECK(turned_sum / offline.n < found_sum / offline.n - 1.5);

    // And a turn beyond the margin is refused, not estimated
    sim::PoseSet far = sim::make_pose_set("left-arm:1:13", body());
    sim::apply_placement(sim::parse_placement("yaw=12"), body(), far);
    const Status st = estimate_rendered(*estimator, renderer, far.poses[0], 100, e);
    CHECK(st.code == StatusCode::kOutsideTrainedArea);
    CHECK(std::string(st.field) == "root yaw (0.1 deg)");
  }
}

TEST_SUITE("offline.root.crops") {
  TEST_CASE("crops that follow the root cut the same tiles offline and in the firmware, bit for bit") {
    // Given a four-camera upper-body model whose fixed crops follow the root, trained over the area
    const sim::Rig ring = sim::load_rig(MOCAP_DATA_DIR "/rigs/ring_4cam.toml");
    const sim::PlacementSpec placement = sim::parse_placement("area=1,yaw=30,seed=5");
    sim::PoseSet train_poses = sim::make_pose_set("upper-body:40:1", body());
    RenderSetOptions options;
    options.crops = upper_body_crops(ring, body(), train_poses, 2);
    options.root = root_band(body(), placement);
    options.root_cameras = blob_cameras(ring.cameras);
    set_crops_follow_root(*options.root, ring, body(), train_poses.poses.front(), 2);
    sim::apply_placement(placement, body(), train_poses);
    const TrainingSet train = render_training_set(ring, body(), train_poses, 2, false, nullptr, NoiseTarget::kSilhouetteBox, options);
    BlobContents contents = make_blob_contents(train, ring, body(), nullptr, 8, 4, 1e-3, "B", 1, "test",
                                               EstimateMethod::kImageKnn);
    contents.root = fit_root(train, *train.root);
    const std::vector<uint8_t> bytes = write_blob(contents);
    BlobView blob;
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
    REQUIRE(blob.model.root->crops_follow_root == 2);
    EstimatorConfig config;
    config.method = EstimateMethod::kImageKnn;
    auto estimator = std::make_unique<Estimator>();
    REQUIRE(estimator->init(blob, config).ok());

    // When placed test poses are rendered offline (the evaluator's path) and estimated from their frames
    sim::PoseSet set = sim::make_pose_set("upper-body:6:21", body());
    sim::apply_placement(sim::parse_placement("area=1,yaw=30,seed=22"), body(), set);
    const TrainingSet offline = render_training_set(ring, body(), set, 1, false, nullptr, NoiseTarget::kSilhouetteBox,
                                                    blob_preprocessing(blob.model));
    sim::Renderer renderer(ring, body().triangles, static_cast<uint32_t>(body().vertex_count()));
    std::vector<Eigen::Vector3f> positions;
    std::vector<sim::CameraImage> images;
    Estimate e;
    int32_t moved = 0;
    for (int32_t q = 0; q < offline.n; ++q) {
      CAPTURE(q);
      REQUIRE(offline.root_status[static_cast<size_t>(q)].ok());
      sim::skin(body(), set.poses[static_cast<size_t>(q)], positions);
      renderer.render(positions, images);
      FrameView frames[4];
      frame_views(images, frames);
      REQUIRE(estimator->estimate(frames, 4, static_cast<uint64_t>(q), 1000 * static_cast<uint64_t>(q), e).ok());
      // Then the packed images agree bit for bit, and the crops did move
      const uint64_t* expected = offline.images.data() + static_cast<size_t>(q) * offline.words_per_image;
      CHECK(std::equal(expected, expected + offline.words_per_image, estimator->packed()));
      PixelBox crop;
      REQUIRE(root_crop(blob.cameras[0], 0, blob.model.crop[0], *blob.model.root,
                        offline.root_measurements[static_cast<size_t>(q)].anchor_m[0],
                        offline.root_measurements[static_cast<size_t>(q)].foot_row_px[0], crop).ok());
      moved += crop.x0 != blob.model.crop[0].x0 ? 1 : 0;
    }
    CHECK(moved == offline.n);
  }

  TEST_CASE("a camera tilted off its calibration moves its crop with the feet, by the rows the tilt moves the body") {
    // Given a four-camera model whose crops follow the root and the feet, trained on the centre spot
    const sim::Rig ring = sim::load_rig(MOCAP_DATA_DIR "/rigs/ring_4cam.toml");
    const sim::PoseSet poses = sim::make_pose_set("upper-body:1:3", body());
    BlobRoot root = root_band(body(), sim::PlacementSpec{});
    const std::vector<BlobCamera> cameras = blob_cameras(ring.cameras);
    set_crops_follow_root(root, ring, body(), poses.poses.front(), 2);
    REQUIRE(root.crops_follow_root == 2);
    const PixelBox trained{160, 60, 479, 329};

    // When camera 0 is really tilted down by 0.5 degrees while the calibration says it is not
    sim::Renderer renderer(ring, body().triangles, static_cast<uint32_t>(body().vertex_count()));
    std::vector<Eigen::Vector3f> positions;
    sim::skin(body(), poses.poses.front(), positions);
    std::vector<sim::CameraImage> level, tilted;
    renderer.render(positions, level);
    sim::Camera moved = ring.cameras[0];
    moved.camera_from_world = Eigen::AngleAxisd(0.5 / kDegPerRad, Eigen::Vector3d::UnitX()) * moved.camera_from_world;
    renderer.set_camera(0, moved);
    renderer.render(positions, tilted);
    const auto lowest_row = [](const sim::CameraImage& im) {
      int32_t lowest = -1;
      for (int32_t y = 0; y < im.height_px; ++y)
        for (int32_t x = 0; x < im.width_px; ++x)
          if (im.mask[static_cast<size_t>(y * im.width_px + x)] != 0) lowest = y;
      return lowest;
    };
    const int32_t body_shift = lowest_row(tilted[0]) - lowest_row(level[0]);
    REQUIRE(std::abs(body_shift) >= 4);

    // Then the crop measured from the tilted frames moves by the body's rows (to a pixel), not sideways
    PixelBox crops[2], without_feet;
    const std::vector<sim::CameraImage>* sets[2] = {&level, &tilted};
    for (int i = 0; i < 2; ++i) {
      FrameView frames[4];
      frame_views(*sets[i], frames);
      RootMeasurement measurement;
      REQUIRE(measure_root(frames, 4, cameras.data(), root, 1, measurement).ok());
      REQUIRE(measurement.foot_row_px[0] >= 0);
      REQUIRE(root_crop(cameras[0], 0, trained, root, measurement.anchor_m[0], measurement.foot_row_px[0], crops[i]).ok());
      if (i == 0) REQUIRE(root_crop(cameras[0], 0, trained, root, measurement.anchor_m[0], -1, without_feet).ok());
    }
    CHECK(std::abs((crops[1].y0 - crops[0].y0) - body_shift) <= 1);
    CHECK(crops[1].y1 - crops[1].y0 == crops[0].y1 - crops[0].y0);
    CHECK(std::abs(crops[1].x0 - crops[0].x0) <= 1);
    // And with the true calibration the feet leave the crop where the root alone puts it
    CHECK(crops[0].y0 == without_feet.y0);
    CHECK(crops[0].x0 == without_feet.x0);
  }

  TEST_CASE("the dense-box clean-up cuts the same tiles offline and in the firmware, bit for bit, on speckled masks") {
    // Given a silhouette-crop model trained with the clean-up
    sim::PoseSet train_poses = sim::make_pose_set("left-arm:40:1", body());
    RenderSetOptions options;
    options.mask_cleanup = static_cast<uint32_t>(MaskCleanup::kDenseBox);
    const TrainingSet train = render_training_set(rig(), body(), train_poses, 2, false, nullptr,
                                                  NoiseTarget::kSilhouetteBox, options);
    const BlobContents contents = make_blob_contents(train, rig(), body(), nullptr, 8, 4, 1e-3, "A", 1, "test",
                                                     EstimateMethod::kImageKnn);
    const std::vector<uint8_t> bytes = write_blob(contents);
    BlobView blob;
    REQUIRE(open_blob(bytes.data(), bytes.size(), blob).ok());
    REQUIRE(blob.model.mask_cleanup == static_cast<uint32_t>(MaskCleanup::kDenseBox));
    EstimatorConfig config;
    config.method = EstimateMethod::kImageKnn;
    auto estimator = std::make_unique<Estimator>();
    REQUIRE(estimator->init(blob, config).ok());

    // When test poses with specks all over the frames are rendered offline (the evaluator's path)
    // and the same speckled masks are estimated from their frames
    const sim::PoseSet set = sim::make_pose_set("left-arm:6:21", body());
    const sim::NoiseSpec noise = sim::parse_noise_spec("speckle=20,seed=4");
    const TrainingSet offline = render_training_set(rig(), body(), set, 1, false, &noise, NoiseTarget::kSilhouetteBox,
                                                    blob_preprocessing(blob.model));
    const TrainingSet unclean = render_training_set(rig(), body(), set, 1, false, &noise, NoiseTarget::kSilhouetteBox,
                                                    blob_preprocessing(ModelView{}));
    sim::Renderer renderer(rig(), body().triangles, static_cast<uint32_t>(body().vertex_count()));
    std::vector<Eigen::Vector3f> positions;
    std::vector<sim::CameraImage> images;
    Estimate e;
    int32_t differs_without = 0;
    for (int32_t q = 0; q < offline.n; ++q) {
      CAPTURE(q);
      sim::skin(body(), set.poses[static_cast<size_t>(q)], positions);
      renderer.render(positions, images);
      for (size_t c = 0; c < images.size(); ++c) {
        std::mt19937_64 rng = sim::noise_rng(noise.seed, static_cast<uint64_t>(q), c);
        apply_silhouette_noise(noise, images[c].mask, images[c].width_px, images[c].height_px, rng);
      }
      FrameView frames[2];
      frame_views(images, frames);
      REQUIRE(estimator->estimate(frames, 2, static_cast<uint64_t>(q), 1000 * static_cast<uint64_t>(q), e).ok());
      // Then the packed images agree bit for bit, where preprocessing without it cuts other tiles
      const uint64_t* expected = offline.images.data() + static_cast<size_t>(q) * offline.words_per_image;
      CHECK(std::equal(expected, expected + offline.words_per_image, estimator->packed()));
      const uint64_t* plain = unclean.images.data() + static_cast<size_t>(q) * unclean.words_per_image;
      differs_without += std::equal(plain, plain + unclean.words_per_image, expected) ? 0 : 1;
    }
    CHECK(differs_without == offline.n);
  }
}
