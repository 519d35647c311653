#include "mocap/offline/train.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mocap/capacity.h"
#include "mocap/estimator.h"
#include "mocap/method.h"
#include "mocap/offline/align.h"
#include "mocap/offline/exr_frames.h"
#include "mocap/offline/heldout.h"
#include "mocap/offline/model_blob.h"
#include "mocap/offline/npy.h"
#include "mocap/offline/root_fit.h"
#include "mocap/offline/training_parts.h"
#include "mocap/offline/training_set.h"
#include "mocap/pose.h"
#include "mocap/preprocess.h"
#include "mocap/sim/error.h"
#include "mocap/sim/noise.h"

namespace mocap::offline {

namespace {

constexpr const char* kToolVersion = "mocap-train 0.3.0";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Mean geodesic angle (degrees) over the active joints between a shipped 6-D pose and the truth.
PoseError geodesic_error_deg(int32_t joints) {
  return [joints](const float* estimate, const double* truth) {
    double sum = 0;
    for (int32_t j = 0; j < joints; ++j) {
      float t6[6], r_est[9], r_true[9];
      for (int32_t c = 0; c < 6; ++c) t6[c] = static_cast<float>(truth[6 * j + c]);
      if (!rotation_from_rot6d(estimate + 6 * j, r_est) || !rotation_from_rot6d(t6, r_true)) return 180.0;
      sum += geodesic_angle_rad(r_est, r_true) * (180.0 / 3.14159265358979323846);
    }
    return sum / joints;
  };
}

std::string values_text(const Eigen::VectorXd& v, double next) {
  std::string s;
  char buf[32];
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.4g", i ? ", " : "", v(i));
    s += buf;
  }
  std::snprintf(buf, sizeof buf, " (next %.4g)", next);
  return s + buf;
}

// The options with every unset value taken from the protocol, checked against each other.
struct ResolvedOptions {
  ProtocolDefaults protocol;
  std::string poses, rig_path, crop, parts, mu;
  uint32_t mask_cleanup = 0;
  std::string train_noise;
  double train_noise_fraction = 0;
  sim::PlacementSpec placement;
  int32_t k = 0, k_pose = 0, dim = 0, k_out = 0;
  bool manifold = true, poses_from_headers = false;
};

ResolvedOptions resolve(const TrainOptions& o) {
  ResolvedOptions r;
  r.protocol = protocol_defaults(o.protocol);
  const ProtocolDefaults& p = r.protocol;
  const bool frames = !o.frames_dir.empty();
  if (frames && o.rig_path) throw sim::Error("--rig with --frames: the cameras come from the EXR headers in " + o.frames_dir);
  r.poses_from_headers = frames && !o.poses;
  r.poses = o.poses.value_or(frames ? std::string() : p.poses);
  r.rig_path = o.rig_path.value_or(p.rig);
  r.k = o.k.value_or(p.k);
  r.k_pose = o.k_pose.value_or(p.k_pose);
  r.dim = o.dim.value_or(p.dim);
  r.mu = o.mu.value_or(p.mu);
  r.k_out = o.k_out.value_or(p.k_out);
  r.placement = sim::parse_placement(o.placement);
  if (frames && r.placement.kind != sim::PlacementSpec::Kind::kNone)
    throw sim::Error("--placement with --frames " + o.frames_dir + ": the frames are rendered already");
  r.crop = o.crop.value_or(frames ? "silhouette" : p.crop);
  r.parts = o.parts.value_or(frames ? "none" : p.parts);
  // Validating mu or k_out needs the manifold; asking for it turns the manifold on unless refused.
  const bool validate = r.mu == "auto" || r.k_out == 0;
  r.manifold = o.manifold.value_or(p.manifold || validate);
  if (!r.manifold && validate)
    throw sim::Error("--manifold off with --mu auto or --k-out 0: validation chooses the manifold's mu and k_out");
  const std::string cleanup = o.mask_cleanup.value_or(p.mask_cleanup);
  r.mask_cleanup = 0;
  while (known_mask_cleanup(r.mask_cleanup) && cleanup != mask_cleanup_name(r.mask_cleanup)) ++r.mask_cleanup;
  if (!known_mask_cleanup(r.mask_cleanup))
    throw sim::Error("--mask-cleanup " + cleanup + ": expected none or dense-box");
  r.train_noise = o.train_noise.value_or(frames ? "" : p.train_noise);
  if (r.train_noise == "none") r.train_noise.clear();
  r.train_noise_fraction = o.train_noise_fraction.value_or(p.train_noise_fraction);
  if (frames && !r.train_noise.empty())
    throw sim::Error("--train-noise " + r.train_noise + " with --frames " + o.frames_dir + ": the noise goes on masks rendered here");
  if (!r.train_noise.empty()) (void)training_noise(sim::parse_noise_spec(r.train_noise), r.train_noise_fraction, 1);
  if (o.outline_px < -kBlobMaxOutlinePx || o.outline_px > kBlobMaxOutlinePx)
    throw sim::Error("--outline-px " + std::to_string(o.outline_px) + ": expected -" + std::to_string(kBlobMaxOutlinePx) +
                     ".." + std::to_string(kBlobMaxOutlinePx) + " pixels");
  if (o.outline_px != 0 && frames)
    throw sim::Error("--outline-px with --frames " + o.frames_dir + ": the frames' masks are the rig's already");
  if (o.outline_px != 0 && !r.train_noise.empty())
    throw sim::Error("--outline-px with --train-noise " + r.train_noise + ": one segmenter per model");
  if (r.crop != "silhouette" && r.crop != "upper-body")
    throw sim::Error("--crop " + r.crop + ": expected silhouette or upper-body");
  if (r.parts != "none" && r.parts != "sides") throw sim::Error("--parts " + r.parts + ": expected none or sides");
  if (r.parts == "sides" && r.crop == "silhouette")
    throw sim::Error("--parts sides needs a fixed crop (--crop upper-body): a part's tile bits must see the same rays in every frame");
  if (frames && (r.crop != "silhouette" || r.parts != "none"))
    throw sim::Error("--frames " + o.frames_dir + ": --crop upper-body and --parts need the training poses rendered here");
  if (r.mu != "auto") {
    size_t used = 0;
    double mu = -1;
    try {
      mu = std::stod(r.mu, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != r.mu.size() || !(mu >= 0)) throw sim::Error("--mu " + r.mu + ": expected 'auto' or a number >= 0");
  }
  // The held-out CMU clips are evaluation-only (data/bvh/heldout/README.md): training on them would
  // make every held-out figure meaningless.
  if (names_heldout_clip(r.poses))
    throw sim::Error("--poses '" + r.poses + "': clips under heldout/ are evaluation-only; train on data/bvh/train/");
  return r;
}

// The training set, rendered here or read from EXR frames, with its parts' masks and bit order.
// Rendered here, `root_set` gets the root's own renders (render_root_set) to fit it on.
TrainingSet make_training_set(const TrainOptions& o, const ResolvedOptions& r, const sim::Body& body, sim::Rig& rig,
                              std::FILE* log, std::optional<TrainingSet>& root_set) {
  sim::PoseSet pose_set;
  if (!r.poses_from_headers) pose_set = sim::make_pose_set(r.poses, body);
  // A fixed crop follows the root (root_crop): it is cut for the actor turned on the centre spot,
  // and each placed sample's crop is moved from there, as the device moves it.
  const bool follow = r.crop == "upper-body";
  sim::PlacementSpec turn_only = r.placement;
  if (follow && turn_only.kind == sim::PlacementSpec::Kind::kRandom) turn_only.area_m = 0;
  if (follow && turn_only.kind == sim::PlacementSpec::Kind::kFixed) turn_only.x_m = turn_only.z_m = 0;
  // The first pose on the centre spot, facing +Z: the crop anchor's reference.
  const sim::Pose centre_pose = pose_set.poses.empty() ? sim::Pose{} : pose_set.poses.front();
  const sim::PoseSet root_poses = pose_set.poses.empty() ? sim::PoseSet{} : root_set_poses(pose_set);
  sim::apply_placement(follow ? turn_only : r.placement, body, pose_set);
  std::vector<TrainingPart> parts;  // checked before any rendering
  if (r.parts == "sides") {
    std::vector<int32_t> active;
    for (const std::string& name : pose_set.active_joints) active.push_back(body.skeleton.require(name, r.poses));
    parts = side_parts(body, active);
    if (parts.empty()) throw sim::Error("--parts sides: the pose set '" + r.poses + "' moves joints of fewer than two sides");
  }
  TrainingSet set;
  if (!o.frames_dir.empty()) {
    set = load_training_set(o.frames_dir, body, r.poses_from_headers ? nullptr : &pose_set, o.threads, o.progress, rig,
                            r.mask_cleanup);
    const std::string clip = heldout_clip_of_poses(set, body);
    if (!clip.empty())
      throw sim::Error("--frames " + o.frames_dir + ": the frames' poses are those of the held-out clip " + clip +
                       " (evaluation-only; train on data/bvh/train/)");
    std::fprintf(log, "mocap-train: %d frames x %d cameras from %s (poses: %s), body %s\n", set.n, set.cameras,
                 o.frames_dir.c_str(), r.poses_from_headers ? "EXR headers" : r.poses.c_str(), o.body_path.c_str());
    std::fprintf(log, "  read + preprocess (mask clean-up %s): %.2f s (%.2f ms per frame)\n", mask_cleanup_name(r.mask_cleanup),
                 set.render_s, 1e3 * set.render_s / set.n);
    return set;
  }
  rig = sim::load_rig(r.rig_path);
  std::fprintf(log, "mocap-train: %zu poses (%s), %zu cameras (%s), body %s, placement %s, mask clean-up %s\n",
               pose_set.poses.size(), r.poses.c_str(), rig.cameras.size(), r.rig_path.c_str(), o.body_path.c_str(),
               o.placement.empty() ? "none" : o.placement.c_str(), mask_cleanup_name(r.mask_cleanup));
  if (static_cast<int64_t>(pose_set.poses.size()) > kMaxN)
    throw sim::Error("--poses: n = " + std::to_string(pose_set.poses.size()) + " is above the compiled capacity " +
                     std::to_string(kMaxN));
  RenderSetOptions render_options;
  if (r.crop == "upper-body") {
    const auto t0 = std::chrono::steady_clock::now();
    render_options.crops = upper_body_crops(rig, body, pose_set, o.threads);
    std::fprintf(log, "  upper-body crops (%.2f s):", seconds_since(t0));
    for (const PixelBox& b : render_options.crops) std::fprintf(log, " [%d,%d]-[%d,%d]", b.x0, b.y0, b.x1, b.y1);
    std::fprintf(log, "\n");
  }
  render_options.coverage_parts = parts;
  render_options.mask_cleanup = r.mask_cleanup;
  if (!r.train_noise.empty()) {
    render_options.sample_noise = training_noise(sim::parse_noise_spec(r.train_noise), r.train_noise_fraction,
                                                 static_cast<int32_t>(pose_set.poses.size()));
    std::fprintf(log, "  training noise: %s on %.0f %% of the samples\n", r.train_noise.c_str(), 100 * r.train_noise_fraction);
  }
  std::optional<sim::NoiseSpec> outline;  // every mask as the rig's segmenter gives it, the root's own renders too
  if (o.outline_px != 0) {
    outline.emplace();
    (o.outline_px < 0 ? outline->erode_px : outline->dilate_px) = std::abs(o.outline_px);
    render_options.sample_noise.assign(pose_set.poses.size(), *outline);
    std::fprintf(log, "  outline: every mask %s by %d px\n", o.outline_px < 0 ? "eroded" : "dilated", std::abs(o.outline_px));
  }
  render_options.root = root_band(body, r.placement);
  render_options.root_cameras = blob_cameras(rig.cameras);
  if (follow) {
    set_crops_follow_root(*render_options.root, rig, body, centre_pose, o.threads);
    // Then onto the placements' spots: the turn is applied already.
    for (size_t i = 0; i < pose_set.poses.size(); ++i) {
      double x = 0, z = 0, yaw = 0;
      sim::placement_of(r.placement, i, x, z, yaw);
      pose_set.poses[i].root_translation_m += Eigen::Vector3d(x, 0, z);
    }
  }
  set = render_training_set(rig, body, pose_set, o.threads, o.progress, nullptr, NoiseTarget::kSilhouetteBox, render_options);
  std::fprintf(log, "  render + preprocess: %.2f s (%.2f ms per pose)\n", set.render_s, 1e3 * set.render_s / set.n);
  root_set = render_root_set(rig, body, root_poses, *render_options.root, o.threads, outline ? &*outline : nullptr);
  std::fprintf(log, "  the root's own renders: %d over the accepted area and turn (%.2f s)\n", root_set->n,
               root_set->render_s);
  if (!set.parts.empty()) {
    part_masks_from_coverage(set);
    order_bits_by_part(set);
    for (size_t p = 0; p < set.parts.size(); ++p) {
      int32_t bits = 0;
      for (uint64_t w : set.parts[p].mask) bits += __builtin_popcountll(w);
      std::fprintf(log, "  part %zu: joints %d..%d, %d of %d tile bits\n", p, set.parts[p].first_joint,
                   set.parts[p].first_joint + set.parts[p].joint_count - 1, bits, set.cameras * kTileBits);
    }
  }
  return set;
}

// images.npy (uint8 n × D, one byte per tile bit) and poses.npy (float64 n × P), for the sklearn peer.
void export_npy(const TrainingSet& set, const std::string& dir) {
  const int32_t bits = set.cameras * kTileBits;
  std::vector<uint8_t> unpacked(static_cast<size_t>(set.n) * bits);
  for (int32_t i = 0; i < set.n; ++i)
    for (int32_t b = 0; b < bits; ++b)
      unpacked[static_cast<size_t>(i) * bits + b] =
          static_cast<uint8_t>((set.images[static_cast<size_t>(i) * set.words_per_image + b / 64] >> (b % 64)) & 1u);
  write_npy(dir + "/images.npy", NpyType::kUint8, unpacked.data(), set.n, bits);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> p = set.poses;
  write_npy(dir + "/poses.npy", NpyType::kFloat64, p.data(), p.rows(), p.cols());
}

void report_manifold(const TrainedManifold& t, const ResolvedOptions& r, double mu, std::FILE* log) {
  const Connectivity image_c = graph_connectivity(t.image_graph), pose_c = graph_connectivity(t.pose_graph);
  std::fprintf(log, "  k-NN graphs: %.3f s (image k = %d: %d component; pose k = %d: %d component)\n", t.knn_s, r.k,
               image_c.components, r.k_pose, pose_c.components);
  std::fprintf(log, "  weights and M: %.3f s (nnz M^X %lld, M^p %lld)\n", t.weights_s,
               static_cast<long long>(t.m_image.nonZeros()), static_cast<long long>(t.m_pose.nonZeros()));
  std::fprintf(log, "  eigenvalues M^X: %s\n", values_text(t.image_spectrum.values, t.image_spectrum.next_value).c_str());
  std::fprintf(log, "  eigenvalues M^p: %s\n", values_text(t.pose_spectrum.values, t.pose_spectrum.next_value).c_str());
  std::fprintf(log, "  scales: s_X %.4g, s_p %.4g (%.3f s)\n", t.scale_image, t.scale_pose, t.scales_s);
  std::fprintf(log, "  aligned (mu %g) eigenvalues: %s, eigengap %.3g (%.3f s, shift %.3g, %lld solves)\n", mu,
               values_text(t.embedding.values, t.embedding.next_value).c_str(),
               t.embedding.next_value / t.embedding.values(r.dim - 1), t.eigen_s, t.embedding.shift,
               static_cast<long long>(t.embedding.operations));
}

// The runtime's default method: the one with the lowest mean error on the validation points,
// every method predicting them from the same fit points only (out-of-sample from the validation;
// the image methods from a model of the fit points' images and poses).
EstimateMethod validated_default_method(const TrainingSet& set, const BlobContents& contents,
                                        const std::vector<int32_t>& validation, double oos_validation_mean,
                                        std::FILE* log) {
  std::vector<uint8_t> held(static_cast<size_t>(set.n), 0);
  for (int32_t i : validation) held[static_cast<size_t>(i)] = 1;
  const size_t words = static_cast<size_t>(set.words_per_image);
  std::vector<uint64_t> fit_images;
  std::vector<float> fit_poses;
  for (int32_t i = 0; i < set.n; ++i) {
    if (held[static_cast<size_t>(i)]) continue;
    fit_images.insert(fit_images.end(), set.images.begin() + static_cast<ptrdiff_t>(i * words),
                      set.images.begin() + static_cast<ptrdiff_t>((i + 1) * words));
    for (Eigen::Index c = 0; c < set.poses.cols(); ++c) fit_poses.push_back(static_cast<float>(set.poses(i, c)));
  }
  BlobView full;
  const std::vector<uint8_t> bytes = write_blob(contents);
  if (!open_blob(bytes.data(), bytes.size(), full).ok()) throw sim::Error("the trained blob does not open");
  // Through the blob's skeleton, as the firmware runs it (part-knn's limbs need the joints). The
  // image methods never read the manifold: the fit model has none.
  BlobView fit_blob = full;
  fit_blob.model.n = set.n - static_cast<int32_t>(validation.size());
  fit_blob.model.packed_images = fit_images.data();
  fit_blob.model.training_poses = fit_poses.data();
  fit_blob.model.d = 0;
  fit_blob.model.kernel_weights = fit_blob.model.training_embedding = nullptr;
  auto estimator = std::make_unique<Estimator>();
  EstimatorConfig config;
  config.filter = false;
  config.method = EstimateMethod::kImageKnn;
  if (!estimator->init(fit_blob, config).ok()) throw sim::Error("the validation model's estimator does not start");
  const PoseError error = geodesic_error_deg(static_cast<int32_t>(set.active_joints.size()));
  double best = oos_validation_mean;
  EstimateMethod chosen = EstimateMethod::kOutOfSample;
  std::fprintf(log, "  default method by validation (mean geodesic error, deg): %s %.3f",
               estimate_method_name(EstimateMethod::kOutOfSample), best);
  for (EstimateMethod method : {EstimateMethod::kImageKnn, EstimateMethod::kPartKnn}) {
    if (method == EstimateMethod::kPartKnn && set.parts.empty()) continue;
    double sum = 0;
    Estimate e;
    for (int32_t i : validation) {
      if (!estimator->estimate_from_packed(set.images.data() + static_cast<size_t>(i) * words, set.words_per_image,
                                           method, -1, e).ok())
        throw sim::Error("validation estimate of training sample " + std::to_string(i) + " failed");
      const Eigen::VectorXd truth = set.poses.row(i).transpose();
      sum += error(e.unfiltered_pose, truth.data());
    }
    const double mean = sum / static_cast<double>(validation.size());
    std::fprintf(log, ", %s %.3f", estimate_method_name(method), mean);
    if (mean < best) {
      best = mean;
      chosen = method;
    }
  }
  std::fprintf(log, " -> %s\n", estimate_method_name(chosen));
  return chosen;
}

}  // namespace

ProtocolDefaults protocol_defaults(const std::string& protocol) {
  ProtocolDefaults p;
  if (protocol == "A") {
    p.poses = "left-arm:4000:1";
    p.rig = MOCAP_DATA_DIR "/rigs/paper_2cam.toml";
    // The silhouette crop is the person's box: a single speck off the person would stretch it.
    p.mask_cleanup = "dense-box";
    return p;
  }
  if (protocol == "B") {
    // Sampled arms (three quarters uniform, a quarter within 30° of the train clips' arms) and the
    // train clips themselves: n = 76 296, inside kMaxN. part-knn, the default, reads no manifold,
    // so none is learnt unless asked (--manifold on); mu and k_out are then the ones validated on
    // the training set at a smaller n.
    const std::string clips = MOCAP_DATA_DIR "/bvh/train/*.bvh:4";
    p.poses = "upper-body-elbow:54750:1:" + clips + "+upper-body-elbow-near:18250:2:30:" + clips + "+bvh-upper-body:" + clips;
    p.rig = MOCAP_DATA_DIR "/rigs/ring_4cam.toml";
    p.k = 24;
    p.dim = 12;
    p.crop = "upper-body";
    p.parts = "sides";
    p.mu = "0.01";
    p.k_out = 8;
    p.manifold = false;
    return p;
  }
  throw sim::Error("--protocol: unknown protocol '" + protocol + "' (known: A, B)");
}

void train_model(const TrainOptions& options, std::FILE* log) {
  const ResolvedOptions r = resolve(options);
  const sim::BodyShape body_shape = sim::parse_body_shape(options.body_shape);
  const auto t_total = std::chrono::steady_clock::now();
  const sim::Body body = sim::shape_body(sim::load_body(options.body_path), body_shape);
  sim::Rig rig;
  std::optional<TrainingSet> root_set;
  const TrainingSet set = make_training_set(options, r, body, rig, log, root_set);
  if (set.n > kMaxN)
    throw sim::Error("n = " + std::to_string(set.n) + " is above the compiled capacity " + std::to_string(kMaxN));
  if (!options.export_npy_dir.empty()) export_npy(set, options.export_npy_dir);

  LleProblem problem = lle_problem(set);
  problem.k = r.k;
  problem.k_pose = r.k_pose;
  problem.dim = r.dim;
  problem.reg = options.reg;
  problem.threads = options.threads;
  problem.progress = options.progress;

  double mu = r.mu == "auto" ? 0 : std::stod(r.mu);
  int32_t k_out = r.k_out;
  std::vector<int32_t> validation;
  double oos_validation_mean = NAN;
  if (r.mu == "auto" || r.k_out == 0) {
    AlignmentSearch search;
    search.seed = options.seed;
    if (r.mu != "auto") search.mu_grid = {mu};
    search.k_out_min = r.k_out != 0 ? r.k_out : r.protocol.k_out_min;
    search.k_out_max = r.k_out != 0 ? r.k_out : r.protocol.k_out_max;
    const auto t0 = std::chrono::steady_clock::now();
    LleProblem quiet_problem = problem;
    quiet_problem.progress = false;
    const AlignmentChoice choice = choose_alignment(quiet_problem, search, EigenSolverOptions{},
                                                    geodesic_error_deg(static_cast<int32_t>(set.active_joints.size())));
    std::fprintf(log, "  validation (%d fit, %d held out, mean geodesic error in deg): %.2f s\n", choice.n_fit,
                 choice.n_validation, seconds_since(t0));
    for (const AlignmentCandidate& c : choice.table)
      if (c.k_out == choice.k_out)
        std::fprintf(log, "    mu %-8g k_out %2d: mean %.3f  p95 %.3f  max %.3f\n", c.mu, c.k_out, c.mean_error,
                     c.p95_error, c.max_error);
    mu = choice.mu;
    k_out = choice.k_out;
    validation = choice.validation;
    oos_validation_mean = choice.mean_error;
    std::fprintf(log, "  chosen by mean: mu %g, k_out %d (validation mean %.3f deg)\n", mu, k_out, choice.mean_error);
  }

  std::unique_ptr<TrainedManifold> trained;
  if (r.manifold) {
    trained = std::make_unique<TrainedManifold>(train_manifold(problem, mu, EigenSolverOptions{}));
    report_manifold(*trained, r, mu, log);
  } else {
    std::fprintf(log, "  manifold: off (the blob serves image-knn and part-knn, not oos)\n");
  }

  const auto t0 = std::chrono::steady_clock::now();
  BlobContents contents = make_blob_contents(set, rig, body, trained.get(), r.k, k_out, options.reg, options.protocol,
                                             options.seed, kToolVersion);
  set_blob_body_shape(contents.metadata, body_shape);
  contents.metadata.outline_px = options.outline_px;
  // Without validation: part-knn when there are parts, else out-of-sample (image-knn without a manifold).
  EstimateMethod default_method = !set.parts.empty() ? EstimateMethod::kPartKnn
                                  : trained           ? EstimateMethod::kOutOfSample
                                                      : EstimateMethod::kImageKnn;
  if (!validation.empty()) default_method = validated_default_method(set, contents, validation, oos_validation_mean, log);
  contents.metadata.default_method = static_cast<uint32_t>(default_method);
  if (!set.root_measurements.empty()) {
    contents.root = fit_root(root_set ? *root_set : set, *set.root);
    const BlobRoot& root = *contents.root;
    std::fprintf(log, "  root: shin band %.3f..%.3f m, trained area +-%.3f x +-%.3f m, yaw +-%.1f deg, pelvis offset "
                      "(%.4f, %.4f) m\n", root.band_low_m, root.band_high_m, root.area_half_m[0], root.area_half_m[1],
                 root.yaw_half_rad * 180.0 / 3.14159265358979323846, root.offset_body_m[0], root.offset_body_m[1]);
  }
  save_blob(options.out_path, contents);
  std::fprintf(log, "  blob: %s (%.3f s)\n", options.out_path.c_str(), seconds_since(t0));
  std::fprintf(log, "mocap-train: done in %.2f s\n", seconds_since(t_total));
}

}  // namespace mocap::offline
