// Frame → pose latency of the firmware core, preprocessing included, one thread: from raw 640×480
// masks for n = 1k, 5k, 20k and m = 2, 4, with the exact Hamming scan's bytes/s next to the
// streaming-read bandwidth of the same machine in the same run; or for a trained blob. Every
// configuration also reports scan_bytes_per_frame, the model bytes its scans stream per frame
// (scan_bytes_per_frame below), which a board's memory bandwidth turns into a time budget.
// Prints one JSON object.
//
//   bench_estimator [--frames N] [--quick] [--count-frames N]
//     --frames N        timed frames per configuration (default 1000)
//     --quick           n = 1k, 5k only, 200 frames, 64 MB bandwidth buffer (for qemu)
//     --count-frames N  no timing: set up n = 1000, m = 2 and run N estimates, then exit
//                       (scripts/count-instructions-aarch64.sh diffs two such runs)
//     --blob FILE       only a trained blob (e.g. protocol B's), with every method it allows (oos with the manifold,
//                       image-knn, part-knn with parts). A frame is m drawn masks at the cameras'
//                       resolutions, preprocessed with the blob's crops and bit order, and then the
//                       estimate of one of its training images, left out (estimate_from_packed), so
//                       the scans see real silhouettes; p50_us etc. time both, preprocess_p50_us
//                       the first alone
//     --pool4-candidates N  with --blob: the 4×4 level's candidates of the default part-knn run
//     --stream FILE     with --blob: frame sets from a frame stream (mocap-sim --stream) instead of
//                       drawn masks, timed through the run-time path Estimator::estimate (the root's
//                       measurement, crops that follow it, preprocessing, the scans) per method; beside
//                       it, on the same frames, the root stage alone and the scans alone
//     --peer-candidates P4 P2  with --stream: part-knn once more with P4 4×4 and P2 2×2 candidates,
//                       side by side with the defaults
//
// Training images are random bits: without pruning the scan's cost does not depend on their
// content. One more configuration (n = 20k, m = 2, "bars") trains on drawn bar silhouettes, where
// the exact popcount and partial-distance pruning of the scan can act, as on real silhouettes.
// The queries are drawn bar silhouettes, so preprocessing does real cropping and resizing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <memory>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include "blob_writer.h"
#include "mocap/estimator.h"
#include "mocap/knn.h"
#include "mocap/popcount.h"
#include "mocap/preprocess.h"
#include "mocap/root.h"
#include "mocap/runtime/camera.h"
#include "mocap/statistics.h"
#include "synthetic_model.h"

using namespace mocap;
using Clock = std::chrono::steady_clock;

namespace {

struct Model {
  std::vector<uint8_t> blob;
  BlobView view;
  double open_ms = 0;
};

std::unique_ptr<Model> open_model(const BlobContents& c) {
  auto model = std::make_unique<Model>();
  model->blob = write_blob(c);
  const auto t0 = Clock::now();
  const Status st = open_blob(model->blob.data(), model->blob.size(), model->view);
  model->open_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!st.ok()) {
    char msg[256];
    std::fprintf(stderr, "bench_estimator: %s\n", st.format(msg, sizeof msg));
    std::exit(1);
  }
  return model;
}

std::unique_ptr<Model> make_model(int32_t n, int32_t m, uint64_t seed) {
  BlobContents c;
  c.n = n;
  c.m = m;
  c.d = 3;
  c.pose_dim = 6;
  c.k = 12;
  c.k_out = 8;
  const int32_t words = words_per_image(m);
  std::mt19937_64 rng(seed);
  c.packed_images.resize(static_cast<size_t>(n) * words);
  const int32_t spare = words * 64 - m * kTileBits;
  for (int32_t j = 0; j < n; ++j) {
    uint64_t* row = c.packed_images.data() + static_cast<size_t>(j) * words;
    for (int32_t w = 0; w < words; ++w) row[w] = rng();
    if (spare > 0) row[words - 1] &= ~uint64_t(0) >> spare;
  }
  std::normal_distribution<float> normal(0, 1);
  for (int32_t j = 0; j < n * c.d; ++j) c.kernel_weights.push_back(normal(rng));
  c.training_embedding = c.kernel_weights;
  c.training_poses.resize(static_cast<size_t>(n) * 6);
  for (int32_t j = 0; j < n; ++j) test::rot6d_about_z(normal(rng), c.training_poses.data() + static_cast<size_t>(j) * 6);
  const double k_matrix[9] = {600, 0, 320, 0, 600, 240, 0, 0, 1};
  const double dist[5] = {0, 0, 0, 0, 0};
  const double pose[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 3.2};
  for (int32_t i = 0; i < m; ++i)
    c.cameras.push_back(make_blob_camera("cam_" + std::to_string(i), 640, 480, k_matrix, dist, pose));
  const float zero[3] = {0, 0, 0}, x_axis[3] = {1, 0, 0};
  c.joints.push_back(make_blob_joint("joint", -1, true, zero, x_axis));
  c.eigenvalues = {1e-6, 2e-6, 3e-6};
  c.metadata = make_blob_metadata("bench-random", "bench", seed, 1.0);
  return open_model(c);
}

// m masks per scene: the bar scene's two views, then variants of them for m = 4.
std::vector<std::vector<test::Mask>> make_scenes(int32_t m, int32_t count) {
  std::vector<std::vector<test::Mask>> scenes;
  for (int32_t i = 0; i < count; ++i) {
    const double angle = 0.1 + 1.4 * i / count;
    std::vector<test::Mask> a = test::bar_scene(angle, 640, 480);
    std::vector<test::Mask> masks;
    for (int32_t c = 0; c < m; ++c) masks.push_back(c < 2 ? a[static_cast<size_t>(c)] : test::bar_scene(angle + 0.3 * c, 640, 480)[static_cast<size_t>(c % 2)]);
    scenes.push_back(std::move(masks));
  }
  return scenes;
}

// m masks per scene for a trained blob, each at its camera's resolution: an ellipse (a body) and
// a bar (an arm) at a different angle per scene, centred in the camera's fixed crop when it has
// one (else in the frame), so preprocessing crops and resizes a real silhouette.
std::vector<std::vector<test::Mask>> blob_scenes(const BlobView& blob, int32_t count) {
  std::vector<std::vector<test::Mask>> scenes;
  for (int32_t i = 0; i < count; ++i) {
    std::vector<test::Mask> masks;
    for (int32_t c = 0; c < blob.model.m; ++c) {
      const BlobCamera& camera = blob.cameras[c];
      test::Mask mask = test::blank_mask(static_cast<int32_t>(camera.width_px), static_cast<int32_t>(camera.height_px));
      const PixelBox box = blob.model.fixed_crop ? blob.model.crop[c]
                                                 : PixelBox{0, 0, mask.width - 1, mask.height - 1};
      const double w = box.x1 - box.x0 + 1, h = box.y1 - box.y0 + 1;
      const double cx = box.x0 + 0.5 * w, cy = box.y0 + 0.5 * h;
      test::fill_ellipse(mask, cx, cy, 0.12 * w, 0.3 * h);
      test::fill_bar(mask, cx, cy - 0.15 * h, 0.2 + 2.7 * i / count + 0.4 * c, 0.5 * w, 0.04 * h + 2);
      masks.push_back(std::move(mask));
    }
    scenes.push_back(std::move(masks));
  }
  return scenes;
}

// mocap::percentile (nearest rank) over a sample, which it reorders.
double percentile_of(std::vector<double>& v, double p) { return percentile(v.data(), static_cast<int32_t>(v.size()), p); }

// The model bytes one estimate's scans stream, deterministic for the model and configuration,
// without the exact pruning (which only skips rows: an upper bound of what is read):
//  - the whole-image scan, n' rows of words_per_image words (out-of-sample and image-knn; part-knn
//    only when a joint is outside every part), and for out-of-sample the embedding's n' rows of d
//    floats;
//  - per part of part-knn, exact (pool2_candidates 0): n' rows of the words between the part
//    mask's first and last nonzero word (mask_word_span); pooled: n' rows of the first pooled level
//    (Pooled4Parts with pool4_candidates, else Pooled2Parts), then the candidates' rows of the next
//    finer level: min(pool4_candidates, n') rows of Pooled2Parts, min(pool2_candidates, those) of
//    the mask's span;
// with n' = n, or n − 1 when a training image is left out (the scans skip its row).
// Not counted: the popcount tables of the pruning, the Gram's k(k−1)/2 pair distances and the k
// pose rows, each O(k) or O(k²) rows.
int64_t scan_bytes_per_frame(const Estimator& estimator, EstimateMethod method, bool leave_one_out) {
  const ModelView& mv = estimator.model();
  const EstimatorConfig& config = estimator.config();
  const int64_t n = leave_one_out ? mv.n - 1 : mv.n;
  const int32_t per_joint = pose_encoding_floats_per_joint(mv.pose_encoding);
  int32_t part_joints = 0;
  for (int32_t p = 0; p < mv.part_count; ++p) part_joints += static_cast<int32_t>(mv.parts[p].joint_count);
  const bool whole_image = method != EstimateMethod::kPartKnn || part_joints * per_joint != mv.pose_dim;
  int64_t bytes = whole_image ? n * mv.words_per_image * 8 : 0;
  if (method == EstimateMethod::kOutOfSample) bytes += n * mv.d * static_cast<int64_t>(sizeof(float));
  if (method != EstimateMethod::kPartKnn) return bytes;
  const bool pool2 = config.pool2_candidates > 0, pool4 = pool2 && config.pool4_candidates > 0;
  for (int32_t p = 0; p < mv.part_count; ++p) {
    int32_t first = 0, end = 0;
    mask_word_span(mv.part_masks + int64_t(p) * mv.words_per_image, mv.words_per_image, first, end);
    const int64_t span = end - first;
    if (!pool2) {
      bytes += n * span * 8;
      continue;
    }
    int64_t pool2_rows = n;
    if (pool4) {
      bytes += n * estimator.pool4_parts().words(p) * 8;
      pool2_rows = std::min<int64_t>(config.pool4_candidates, n);
    }
    bytes += pool2_rows * estimator.pool2_parts().words(p) * 8;
    bytes += std::min<int64_t>(config.pool2_candidates, pool2_rows) * span * 8;
  }
  return bytes;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

// Streaming-read bandwidth: a summing read over `bytes` (far above the caches), timed per 16 MB
// chunk over three passes; the best chunk is reported, so a preemption on this shared machine
// spoils one chunk rather than the figure. The buffer is cold for every chunk: the passes in
// between evict it.
double stream_read_gbps(size_t bytes) {
  std::vector<uint64_t> buf(bytes / 8);
  for (size_t i = 0; i < buf.size(); ++i) buf[i] = i * 0x9E3779B97F4A7C15ull;
  const size_t chunk = (16u << 20) / 8;
  double best = 0;
  volatile uint64_t sink = 0;
  for (int pass = 0; pass < 3; ++pass)
    for (size_t begin = 0; begin + chunk <= buf.size(); begin += chunk) {
      const auto t0 = Clock::now();
      uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
      for (size_t i = begin; i < begin + chunk; i += 4) {
        s0 += buf[i];
        s1 += buf[i + 1];
        s2 += buf[i + 2];
        s3 += buf[i + 3];
      }
      sink = sink + s0 + s1 + s2 + s3;
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      best = std::max(best, static_cast<double>(chunk * 8) / s / 1e9);
    }
  return best;
}

// The 1-minute load average: the machine is shared, and the tail latencies depend on it.
double load_average() {
  double load = -1;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1;
    std::fclose(f);
  }
  return load;
}

Estimator g_estimator;  // static, as the Estimator header asks
Estimate g_estimate;

// Every frame set of a frame stream, masks copied out (camera order).
struct StreamFrames {
  int32_t m = 0;
  int32_t width[kMaxCameras] = {}, height[kMaxCameras] = {};
  std::vector<std::vector<uint8_t>> masks;  // per frame set, m masks back to back
};

bool read_stream(const std::string& path, StreamFrames& out) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) {
    std::fprintf(stderr, "bench_estimator: %s: cannot open the frame stream\n", path.c_str());
    return false;
  }
  StreamCameraSource source(fd, path.c_str());
  bool ok = source.open();
  if (ok) {
    out.m = source.camera_count();
    bool advance[kMaxCameras];
    std::fill(advance, advance + kMaxCameras, true);
    FrameSet set;
    PullResult r;
    while ((r = source.next_frames(advance, set)) == PullResult::kOk || r == PullResult::kInterrupted) {
      if (r == PullResult::kInterrupted) continue;
      std::vector<uint8_t> masks;
      for (int32_t c = 0; c < out.m; ++c) {
        const Frame& f = set.frames[c];
        out.width[c] = f.width;
        out.height[c] = f.height;
        masks.insert(masks.end(), f.pixels, f.pixels + static_cast<size_t>(f.width) * f.height);
      }
      out.masks.push_back(std::move(masks));
    }
    ok = r == PullResult::kEnd && !out.masks.empty();
  }
  if (!ok) std::fprintf(stderr, "bench_estimator: %s\n", source.error()[0] ? source.error() : "the frame stream has no frame set");
  ::close(fd);
  return ok;
}

// The stream's frame sets through the run-time path, per method the blob allows, each frame
// `repeats` times; beside it the root stage (measure_root + estimate_root) and the scans
// (estimate_from_packed of the image the run-time path packed) alone. Prints one JSON object.
int run_stream(const std::string& blob_path, const BlobView& view, const std::string& stream_path, int32_t frames,
               int32_t peer_pool2, int32_t peer_pool4) {
  StreamFrames stream;
  if (!read_stream(stream_path, stream)) return 1;
  const ModelView& mv = view.model;
  if (stream.m != mv.m) {
    std::fprintf(stderr, "bench_estimator: %s: %d cameras; the blob has %d\n", stream_path.c_str(), stream.m, mv.m);
    return 1;
  }
  const double load_start = load_average();
  const int32_t sets = static_cast<int32_t>(stream.masks.size());
  std::string methods_json;
  int32_t failures = 0;
  // Every method at the defaults; with peer candidate counts, part-knn once more with those.
  struct StreamRun {
    EstimateMethod method;
    int32_t pool2, pool4;
  };
  const EstimatorConfig defaults;
  std::vector<StreamRun> runs = {{EstimateMethod::kOutOfSample, defaults.pool2_candidates, defaults.pool4_candidates},
                                 {EstimateMethod::kImageKnn, defaults.pool2_candidates, defaults.pool4_candidates},
                                 {EstimateMethod::kPartKnn, defaults.pool2_candidates, defaults.pool4_candidates}};
  if (peer_pool2 > 0) runs.push_back({EstimateMethod::kPartKnn, peer_pool2, peer_pool4});
  for (const StreamRun& run : runs) {
    const EstimateMethod method = run.method;
    if (method == EstimateMethod::kPartKnn && mv.part_count == 0) continue;
    if (method == EstimateMethod::kOutOfSample && mv.d == 0) continue;
    EstimatorConfig config;
    config.filter = false;
    config.method = method;
    config.pool2_candidates = run.pool2;
    config.pool4_candidates = run.pool4;
    if (!g_estimator.init(view, config).ok()) return 1;
    std::vector<double> total_us, root_us, scan_us;
    for (int32_t f = -20; f < frames; ++f) {  // 20 warm-up frames
      const std::vector<uint8_t>& masks = stream.masks[static_cast<size_t>(f + 20) % static_cast<size_t>(sets)];
      FrameView views[kMaxCameras];
      size_t offset = 0;
      for (int32_t c = 0; c < mv.m; ++c) {
        views[c] = FrameView{masks.data() + offset, stream.width[c], stream.height[c], stream.width[c]};
        offset += static_cast<size_t>(stream.width[c]) * stream.height[c];
      }
      const auto t0 = Clock::now();
      const bool ok = g_estimator.estimate(views, mv.m, static_cast<uint64_t>(f + 21), 0, g_estimate).ok();
      const auto t1 = Clock::now();
      bool root_ok = true;
      if (mv.root != nullptr) {
        static RootMeasurement measurement;
        static RootEstimate root;
        root_ok = measure_root(views, mv.m, mv.cameras, *mv.root, config.threshold, measurement).ok() &&
                  estimate_root(measurement, *mv.root, root).ok();
      }
      const auto t2 = Clock::now();
      static uint64_t packed[kMaxWordsPerImage];
      std::copy(g_estimator.packed(), g_estimator.packed() + mv.words_per_image, packed);
      const auto t3 = Clock::now();
      const bool scan_ok = g_estimator.estimate_from_packed(packed, mv.words_per_image, method, -1, g_estimate).ok();
      const auto t4 = Clock::now();
      if (!ok || !root_ok || !scan_ok) ++failures;
      if (f < 0) continue;
      total_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      root_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
      scan_us.push_back(std::chrono::duration<double, std::micro>(t4 - t3).count());
    }
    const double max_us = *std::max_element(total_us.begin(), total_us.end());
    char entry[384];
    std::snprintf(entry, sizeof entry,
                  "%s{\"method\": \"%s\", \"pool2_candidates\": %d, \"pool4_candidates\": %d, \"p50_us\": %.1f, "
                  "\"p99_us\": %.1f, \"max_us\": %.1f, \"root_p50_us\": %.1f, \"root_p99_us\": %.1f, \"scan_p50_us\": %.1f, "
                  "\"scan_p99_us\": %.1f}",
                  methods_json.empty() ? "" : ", ", estimate_method_name(method), run.pool2, run.pool4, percentile_of(total_us, 0.5),
                  percentile_of(total_us, 0.99), max_us, mv.root ? percentile_of(root_us, 0.5) : 0.0,
                  mv.root ? percentile_of(root_us, 0.99) : 0.0, percentile_of(scan_us, 0.5), percentile_of(scan_us, 0.99));
    methods_json += entry;
  }
  std::printf("{\"benchmark\": \"bench_estimator\", \"blob\": \"%s\", \"stream\": \"%s\", \"frame_sets\": %d, "
              "\"n\": %d, \"m\": %d, \"width\": %d, \"height\": %d, \"root\": %s, \"frames\": %d, \"popcount_backend\": \"%s\", "
              "\"methods\": [%s], \"failures\": %d, \"load_average_1min_at_start\": %.2f, \"load_average_1min_at_end\": %.2f}\n",
              blob_path.c_str(), stream_path.c_str(), sets, mv.n, mv.m, stream.width[0], stream.height[0],
              mv.root ? "true" : "false", frames, popcount_backend(), methods_json.c_str(), failures, load_start, load_average());
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int32_t frames = 1000;
  bool quick = false;
  int32_t count_frames = -1;
  std::string blob_path, stream_path;
  int32_t pool4_candidates = EstimatorConfig{}.pool4_candidates;  // --blob runs: the default part-knn run's 4x4 count
  int32_t peer_pool2 = 0, peer_pool4 = 0;  // --stream runs: part-knn once more with these candidate counts
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--frames" && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (arg == "--quick") quick = true;
    else if (arg == "--count-frames" && i + 1 < argc) count_frames = std::atoi(argv[++i]);
    else if (arg == "--blob" && i + 1 < argc) blob_path = argv[++i];
    else if (arg == "--stream" && i + 1 < argc) stream_path = argv[++i];
    else if (arg == "--pool4-candidates" && i + 1 < argc) pool4_candidates = std::atoi(argv[++i]);
    else if (arg == "--peer-candidates" && i + 2 < argc) {
      peer_pool4 = std::atoi(argv[++i]);
      peer_pool2 = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--frames N] [--quick] [--count-frames N] [--blob FILE [--pool4-candidates N] [--stream FILE "
                   "[--peer-candidates POOL4 POOL2]]]\n", argv[0]);
      return 2;
    }
  }

  if (!blob_path.empty()) {
    MappedFile file;
    BlobView view;
    char msg[256];
    if (const Status st = file.open(blob_path.c_str()); !st.ok()) {
      std::fprintf(stderr, "bench_estimator: %s: %s\n", blob_path.c_str(), st.format(msg, sizeof msg));
      return 1;
    }
    if (const Status st = open_blob(file.data(), file.size(), view); !st.ok()) {
      std::fprintf(stderr, "bench_estimator: %s: %s\n", blob_path.c_str(), st.format(msg, sizeof msg));
      return 1;
    }
    if (!stream_path.empty()) return run_stream(blob_path, view, stream_path, frames, peer_pool2, peer_pool4);
    EstimatorConfig config;
    config.filter = false;
    config.method = Estimator::default_method(view);
    config.pool4_candidates = pool4_candidates;
    if (const Status st = g_estimator.init(view, config); !st.ok()) {
      std::fprintf(stderr, "bench_estimator: %s: %s\n", blob_path.c_str(), st.format(msg, sizeof msg));
      return 1;
    }
    const ModelView& mv = view.model;
    const int32_t n = mv.n, words = mv.words_per_image;
    const auto scenes = blob_scenes(view, 16);
    int32_t failures = 0, preprocess_failures = 0;
    const double load_start = load_average();
    // Every method the blob allows, on the same queries, one after another: the default method
    // beside its peers in one run on one machine state.
    std::string methods_json;
    // part-knn four times: from the 4×4 level (the default), with the continuity prior, from the
    // 2×2 level and one exact scan, their peer; the exact run, last, counts how many of each
    // part's k neighbours the two pooled runs found.
    struct Run {
      EstimateMethod method;
      const char* variant;  // "", "-continuity", "-no-pool4" (no 4×4 level) or "-exact"
      int32_t pool2_candidates, pool4_candidates;
      bool continuity = false;  // the previous frame's estimate as the continuity prior's pose, as on the device
    };
    EstimatorConfig defaults;
    defaults.pool4_candidates = pool4_candidates;
    int32_t pool2_words = 0, pool4_words = 0;  // all parts' pooled words per training image
    for (int32_t p = 0; p < g_estimator.pool2_parts().part_count(); ++p) pool2_words += g_estimator.pool2_parts().words(p);
    for (int32_t p = 0; p < g_estimator.pool4_parts().part_count(); ++p)
      pool4_words += g_estimator.pool4_parts().words(p);
    // Per pooled run (0: from 4×4, 1: from 2×2), one neighbour list per frame (part p's neighbour
    // j as p·n + j), empty on a failure, so frame f of the exact run meets frame f.
    std::vector<std::vector<int64_t>> pooled_neighbours[2];
    int64_t exact_neighbours = 0, found_neighbours[2] = {0, 0};
    const Run runs[] = {{EstimateMethod::kOutOfSample, "", defaults.pool2_candidates, defaults.pool4_candidates},
                        {EstimateMethod::kImageKnn, "", defaults.pool2_candidates, defaults.pool4_candidates},
                        {EstimateMethod::kPartKnn, "", defaults.pool2_candidates, defaults.pool4_candidates},
                        {EstimateMethod::kPartKnn, "-continuity", defaults.pool2_candidates, defaults.pool4_candidates, true},
                        {EstimateMethod::kPartKnn, "-no-pool4", defaults.pool2_candidates, 0},
                        {EstimateMethod::kPartKnn, "-exact", 0, 0}};
    const auto neighbour_list = [&](const Estimate& e) {
      std::vector<int64_t> list;
      for (int32_t p = 0; p < e.part_count; ++p)
        for (int32_t j = 0; j < e.part_k; ++j) list.push_back(int64_t(p) * n + e.part_neighbours[p][j]);
      return list;
    };
    for (const Run& run : runs) {
      const EstimateMethod method = run.method;
      if (method == EstimateMethod::kPartKnn && mv.part_count == 0) continue;
      if (method == EstimateMethod::kOutOfSample && mv.d == 0) continue;  // a blob without the manifold
      const bool exact = run.pool2_candidates == 0;
      const int32_t pooled_run = run.pool4_candidates > 0 ? 0 : 1;
      if (config.pool2_candidates != run.pool2_candidates || config.pool4_candidates != run.pool4_candidates) {
        config.pool2_candidates = run.pool2_candidates;
        config.pool4_candidates = run.pool4_candidates;
        if (!g_estimator.init(view, config).ok()) return 1;
      }
      std::vector<double> total_us, preprocess_us;
      static float previous_pose[kMaxPoseDim] = {};
      for (int32_t f = -20; f < frames; ++f) {  // 20 warm-up frames; queries spread over the set
        // One frame: preprocess m drawn masks as the device would, then estimate a training image
        // left out of the model (the masks' own pose is not in it), timed as one.
        const auto& masks = scenes[static_cast<size_t>(f + 20) % scenes.size()];
        FrameView views[kMaxCameras];
        for (int32_t c = 0; c < mv.m; ++c) views[c] = masks[static_cast<size_t>(c)].view();
        const int32_t i = static_cast<int32_t>((static_cast<int64_t>(f + 20) * 7919) % n);
        const uint64_t* packed = mv.packed_images + static_cast<int64_t>(i) * words;
        uint64_t preprocessed[kMaxWordsPerImage];
        const auto t0 = Clock::now();
        const bool pre_ok = preprocess_frames(views, mv.m, config.threshold, preprocessed,
                                              mv.fixed_crop ? mv.crop : nullptr, mv.bit_order,
                                              static_cast<MaskCleanup>(mv.mask_cleanup)).ok();
        const auto t1 = Clock::now();
        const bool ok =
            g_estimator.estimate_from_packed(packed, words, method, i, g_estimate, run.continuity ? previous_pose : nullptr).ok();
        const auto t2 = Clock::now();
        if (!ok) ++failures;
        if (!pre_ok) ++preprocess_failures;
        std::copy(g_estimate.unfiltered_pose, g_estimate.unfiltered_pose + mv.pose_dim, previous_pose);
        if (f < 0) continue;
        total_us.push_back(std::chrono::duration<double, std::micro>(t2 - t0).count());
        preprocess_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        if (method != EstimateMethod::kPartKnn || run.continuity) continue;
        if (!exact) {
          pooled_neighbours[pooled_run].push_back(ok ? neighbour_list(g_estimate) : std::vector<int64_t>{});
        } else if (ok) {
          for (const int64_t neighbour : neighbour_list(g_estimate)) {
            ++exact_neighbours;
            for (int c = 0; c < 2; ++c) {
              if (static_cast<size_t>(f) >= pooled_neighbours[c].size()) continue;
              const std::vector<int64_t>& pooled = pooled_neighbours[c][static_cast<size_t>(f)];
              found_neighbours[c] += std::count(pooled.begin(), pooled.end(), neighbour) > 0;
            }
          }
        }
      }
      const double max_us = *std::max_element(total_us.begin(), total_us.end());
      char entry[384];
      std::snprintf(entry, sizeof entry,
                    "%s{\"method\": \"%s%s\", \"p50_us\": %.1f, \"p99_us\": %.1f, \"max_us\": %.1f, "
                    "\"preprocess_p50_us\": %.1f, \"scan_bytes_per_frame\": %lld}",
                    methods_json.empty() ? "" : ", ", estimate_method_name(method), run.variant,
                    percentile_of(total_us, 0.5), percentile_of(total_us, 0.99), max_us,
                    percentile_of(preprocess_us, 0.5), static_cast<long long>(scan_bytes_per_frame(g_estimator, method, true)));
      methods_json += entry;
    }
    const auto recall = [&](int c) {
      return exact_neighbours > 0 ? static_cast<double>(found_neighbours[c]) / static_cast<double>(exact_neighbours) : 1.0;
    };
    std::printf("{\"benchmark\": \"bench_estimator\", \"blob\": \"%s\", \"n\": %d, \"m\": %d, \"d\": %d, \"k\": %d, "
                "\"k_out\": %d, \"parts\": %d, \"default_method\": \"%s\", \"frames\": %d, \"popcount_backend\": \"%s\", "
                "\"methods\": [%s], \"pool2_candidates\": %d, \"pool4_candidates\": %d, \"pool2_words_per_image\": %d, "
                "\"pool4_words_per_image\": %d, \"part_knn_neighbour_recall\": %.4f, \"part_knn_no_pool4_neighbour_recall\": %.4f, "
                "\"failures\": %d, \"preprocess_failures\": %d, \"load_average_1min_at_start\": %.2f, "
                "\"load_average_1min_at_end\": %.2f}\n",
                blob_path.c_str(), n, mv.m, mv.d, mv.k, mv.k_out, mv.part_count,
                estimate_method_name(Estimator::default_method(view)), frames, popcount_backend(), methods_json.c_str(),
                defaults.pool2_candidates, defaults.pool4_candidates, pool2_words, pool4_words, recall(0), recall(1),
                failures, preprocess_failures, load_start, load_average());
    return failures == 0 && preprocess_failures == 0 ? 0 : 1;
  }

  if (count_frames >= 0) {
    const auto model = make_model(1000, 2, 1);
    // Rectangles, not the trigonometric bar drawing: under instruction logging the set-up must be
    // cheap (it is subtracted, but it still has to be executed and logged).
    std::vector<std::vector<test::Mask>> scenes;
    for (int32_t i = 0; i < 4; ++i) {
      std::vector<test::Mask> masks(2, test::blank_mask(640, 480));
      for (auto& mask : masks) {
        test::fill_rect(mask, 280, 100, 360, 420);             // body
        test::fill_rect(mask, 360, 120, 400 + 40 * i, 140);  // arm, a different length per scene
      }
      scenes.push_back(std::move(masks));
    }
    if (!g_estimator.init(model->view, EstimatorConfig{}).ok()) return 1;
    int ok = 0;
    for (int32_t f = 0; f < count_frames; ++f) {
      const auto& s = scenes[static_cast<size_t>(f) % scenes.size()];
      const FrameView views[2] = {s[0].view(), s[1].view()};
      ok += g_estimator.estimate(views, 2, static_cast<uint64_t>(f), 1000000ull * f, g_estimate).ok();
    }
    std::printf("{\"count_frames\": %d, \"ok\": %d}\n", count_frames, ok);
    return ok == count_frames ? 0 : 1;
  }

  if (quick) frames = std::min(frames, 200);
  const double bandwidth = stream_read_gbps((quick ? 64u : 256u) << 20);
  std::printf("{\n  \"benchmark\": \"bench_estimator\",\n  \"popcount_backend\": \"%s\",\n", popcount_backend());
  std::printf("  \"stream_read_GBps\": %.2f,\n  \"load_average_1min_at_start\": %.2f,\n", bandwidth, load_average());
  std::printf("  \"frames_per_config\": %d,\n  \"results\": [\n", frames);
  struct Config {
    int32_t n, m;
    bool bars;
  };
  std::vector<Config> configs;
  for (int32_t m : {2, 4})
    for (int32_t n : {1000, 5000, 20000})
      if (!quick || n < 20000) configs.push_back({n, m, false});
  if (!quick) configs.push_back({20000, 2, true});
  bool first = true;
  {
    for (const Config& cfg : configs) {
      const int32_t n = cfg.n, m = cfg.m;
      const auto scenes = make_scenes(m, 16);
      // Bars: training frames at 100 × 80 keep drawing 20k scenes to seconds; the crop normalises.
      const auto model = cfg.bars ? open_model(test::bar_model(n, 0.1, 1.5, 12, 8, 100, 80))
                                  : make_model(n, m, static_cast<uint64_t>(n * 10 + m));
      if (!g_estimator.init(model->view, EstimatorConfig{}).ok()) return 1;
      std::vector<double> total_us, preprocess_us, scan_us, pruned_scan_us;
      std::vector<uint32_t> popcounts;
      for (int32_t j = 0; j < n; ++j)
        popcounts.push_back(image_popcount(model->view.model.packed_images + int64_t(j) * model->view.model.words_per_image,
                                           model->view.model.words_per_image));
      uint64_t packed[kMaxWordsPerImage];
      HammingNeighbour nn[kMaxK];
      int32_t failures = 0;
      const int32_t words = model->view.model.words_per_image;
      for (int32_t f = -20; f < frames; ++f) {  // 20 warm-up frames
        const auto& s = scenes[static_cast<size_t>(f + 20) % scenes.size()];
        FrameView views[kMaxCameras];
        for (int32_t c = 0; c < m; ++c) views[c] = s[static_cast<size_t>(c)].view();
        const auto t0 = Clock::now();
        const bool ok = g_estimator.estimate(views, m, static_cast<uint64_t>(f + 20), 1000000ull * (f + 20), g_estimate).ok();
        const auto t1 = Clock::now();
        // The two dominant stages on their own, for the breakdown and the scan's bandwidth.
        const bool pre_ok = preprocess_frames(views, m, 1, packed).ok();
        const auto t2 = Clock::now();
        const int32_t found = knn_hamming(packed, model->view.model.packed_images, n, words, 12, -1, nn);
        const auto t3 = Clock::now();
        const int32_t found_pruned =
            knn_hamming(packed, model->view.model.packed_images, n, words, 12, -1, nn, popcounts.data());
        const auto t4 = Clock::now();
        if (!ok || !pre_ok || found != 12 || found_pruned != 12) ++failures;
        if (f < 0) continue;
        total_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        preprocess_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
        scan_us.push_back(std::chrono::duration<double, std::micro>(t3 - t2).count());
        pruned_scan_us.push_back(std::chrono::duration<double, std::micro>(t4 - t3).count());
      }
      const double image_bytes = static_cast<double>(n) * words * 8;
      const double scan_p50 = percentile_of(scan_us, 0.5);
      const double scan_gbps = image_bytes / (scan_p50 * 1e-6) / 1e9;
      std::printf("%s    {\"training_images\": \"%s\", \"n\": %d, \"m\": %d, \"words_per_image\": %d, \"image_bytes\": %.0f, \"blob_open_ms\": %.2f,\n"
                  "     \"min_us\": %.1f, \"p50_us\": %.1f, \"p99_us\": %.1f, \"mean_us\": %.1f, \"max_us\": %.1f,\n"
                  "     \"preprocess_p50_us\": %.1f, \"full_scan_p50_us\": %.1f, \"pruned_scan_p50_us\": %.1f, \"full_scan_GBps\": %.2f, "
                  "\"full_scan_over_stream_read\": %.2f, \"scan_bytes_per_frame\": %lld, \"failures\": %d}",
                  first ? "" : ",\n", cfg.bars ? "bars" : "random", n, m, words, image_bytes, model->open_ms,
                  *std::min_element(total_us.begin(), total_us.end()), percentile_of(total_us, 0.5),
                  percentile_of(total_us, 0.99),
                  mean(total_us), *std::max_element(total_us.begin(), total_us.end()),
                  percentile_of(preprocess_us, 0.5), scan_p50, percentile_of(pruned_scan_us, 0.5), scan_gbps, scan_gbps / bandwidth,
                  static_cast<long long>(scan_bytes_per_frame(g_estimator, g_estimator.config().method, false)), failures);
      first = false;
    }
  }
  std::printf("\n  ],\n  \"load_average_1min_at_end\": %.2f\n}\n", load_average());
  return 0;
}
