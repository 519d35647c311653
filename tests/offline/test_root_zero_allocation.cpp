// DESIGN §6 with the root: the estimator's frame path, root included, allocates nothing for an
// actor placed anywhere in the trained area (firmware/testing/alloc_counter.h counts every call).
#include <doctest/doctest.h>

#include <vector>

#include "alloc_counter.h"
#include "blob_writer.h"
#include "mocap/estimator.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/root_fit.h"
#include "mocap/offline/training_set.h"
#include "mocap/sim/placement.h"
#include "mocap/sim/renderer.h"
#include "mocap/sim/rig.h"
#include "mocap/sim/skinning.h"

using namespace mocap;
using namespace mocap::offline;
using mocap::testing::allocation_count;
using mocap::testing::reset_allocation_count;
using mocap::testing::set_allocation_counting;

namespace {
Estimator g_estimator;  // static storage, as the header asks
Estimate g_estimate;
}  // namespace

TEST_SUITE("offline.root.zero_allocation") {
  TEST_CASE("estimates with the root of an actor placed over the area allocate nothing, the filter on") {
    // Given a blob with a root trained over 1 m x 1 m and ±30°, and 10 placed frame sets rendered beforehand
    const sim::Body body = sim::load_body(sim::default_body_path());
    const sim::Rig rig = sim::load_rig(MOCAP_DATA_DIR "/rigs/paper_2cam.toml");
    const sim::PlacementSpec placement = sim::parse_placement("area=1,yaw=30,seed=5");
    sim::PoseSet train_poses = sim::make_pose_set("left-arm:80:1", body);
    sim::apply_placement(placement, body, train_poses);
    RenderSetOptions options;
    options.root = root_band(body, placement);
    options.root_cameras = blob_cameras(rig.cameras);
    const TrainingSet train = render_training_set(rig, body, train_poses, 2, false, nullptr, NoiseTarget::kSilhouetteBox, options);
    BlobContents contents = make_blob_contents(train, rig, body, nullptr, 8, 4, 1e-3, "A", 1, "test", EstimateMethod::kImageKnn);
    contents.root = fit_root(train, *options.root);
    const std::vector<uint8_t> blob = write_blob(contents);
    sim::PoseSet test_poses = sim::make_pose_set("left-arm:10:6", body);
    sim::apply_placement(sim::parse_placement("area=1,yaw=30,seed=9"), body, test_poses);
    sim::Renderer renderer(rig, body.triangles, static_cast<uint32_t>(body.vertex_count()));
    std::vector<std::vector<sim::CameraImage>> scenes(10);
    std::vector<Eigen::Vector3f> positions;
    for (size_t q = 0; q < scenes.size(); ++q) {
      sim::skin(body, test_poses.poses[q], positions);
      renderer.render(positions, scenes[q]);
    }

    // When the blob is opened, the estimator initialised and 200 frame sets estimated, counting
    reset_allocation_count();
    set_allocation_counting(true);
    BlobView view;
    const bool opened = open_blob(blob.data(), blob.size(), view).ok();
    EstimatorConfig config;
    config.method = EstimateMethod::kImageKnn;
    const bool initialised = opened && g_estimator.init(view, config).ok();
    int32_t with_root = 0;
    uint64_t t_ns = 1'000'000'000ull;
    for (uint64_t seq = 0; initialised && seq < 200; ++seq, t_ns += 33'000'000) {
      const std::vector<sim::CameraImage>& images = scenes[seq % scenes.size()];
      const FrameView frames[2] = {{images[0].mask.data(), images[0].width_px, images[0].height_px, images[0].width_px},
                                   {images[1].mask.data(), images[1].width_px, images[1].height_px, images[1].width_px}};
      if (g_estimator.estimate(frames, 2, seq, t_ns, g_estimate).ok() && g_estimate.root_valid) ++with_root;
    }
    set_allocation_counting(false);

    // Then every estimate had a root, and nothing was allocated
    REQUIRE(opened);
    REQUIRE(initialised);
    CHECK(with_root == 200);
    CHECK(allocation_count() == 0);
  }
}
