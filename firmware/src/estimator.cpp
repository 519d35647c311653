// The Estimator (estimator.h): init, the run-time path (preprocess, the method, the filter) and the
// dispatch by method. The neighbour search, part-knn and the confidence have files of their own.
#include "mocap/estimator.h"

#include <cmath>

#include "mocap/knn.h"
#include "mocap/popcount.h"
#include "mocap/project.h"
#include "mocap/root.h"
#include "mocap/weights.h"

namespace mocap {

EstimateMethod Estimator::default_method(const BlobView& blob) {
  // open_blob has checked the value against the parts.
  return blob.metadata != nullptr ? static_cast<EstimateMethod>(blob.metadata->default_method)
                                  : EstimateMethod::kOutOfSample;
}

namespace {

bool known_method(EstimateMethod method, const ModelView& model) {
  return (method == EstimateMethod::kOutOfSample && model.d > 0) || method == EstimateMethod::kImageKnn ||
         (method == EstimateMethod::kPartKnn && model.part_count > 0);
}

// Why `method` is not one of the model's (known_method is false): the Status field.
const char* unknown_method_field(EstimateMethod method, const char* field, const char* no_parts, const char* no_manifold) {
  return method == EstimateMethod::kPartKnn ? no_parts : method == EstimateMethod::kOutOfSample ? no_manifold : field;
}

// The nearest active ancestor of skeleton joint `j`, through inactive joints (-1: none, up to the
// root). The walk is bounded by the joint count, whatever the parents say (open_blob checked their
// range).
int32_t active_ancestor(const BlobView& blob, int32_t j) {
  int32_t a = blob.joints[j].parent;
  for (int32_t steps = 0; steps < blob.joint_count && a >= 0 && a < blob.joint_count && blob.joints[a].active == 0; ++steps)
    a = blob.joints[a].parent;
  return a;
}

}  // namespace

Status Estimator::init(const BlobView& blob, const EstimatorConfig& config) {
  if (blob.header == nullptr || blob.joints == nullptr)
    return make_status(StatusCode::kInvalidArgument, "blob (not opened)");
  float rest[kMaxActiveJoints][3] = {};
  int32_t skeleton_index[kMaxActiveJoints] = {};
  int32_t active = 0;
  for (int32_t j = 0; j < blob.joint_count; ++j) {
    if (blob.joints[j].active == 0) continue;
    if (active >= kMaxActiveJoints)
      return make_status(StatusCode::kAboveCapacity, "skeleton active joints", active + 1, kMaxActiveJoints);
    for (int c = 0; c < 3; ++c) rest[active][c] = blob.joints[j].rest_bone_direction[c];
    skeleton_index[active] = j;
    ++active;
  }
  // A limb part: its second joint's ancestors reach its first through inactive joints only.
  bool limb[kMaxParts] = {};
  const int32_t parts = blob.model.part_count < kMaxParts ? blob.model.part_count : kMaxParts;
  for (int32_t p = 0; p < parts && blob.model.parts != nullptr; ++p) {
    const BlobPart& part = blob.model.parts[p];
    if (part.joint_count != 2 || part.first_joint + 1 >= static_cast<uint32_t>(active)) continue;
    limb[p] = active_ancestor(blob, skeleton_index[part.first_joint + 1]) == skeleton_index[part.first_joint];
  }
  // A joint that turns with the root: no active joint above it.
  bool turns[kMaxActiveJoints] = {};
  for (int32_t a = 0; a < active; ++a) turns[a] = active_ancestor(blob, skeleton_index[a]) < 0;
  return init_model(blob.model, config, &rest[0][0], limb, turns);
}

Status Estimator::init(const ModelView& model, const EstimatorConfig& config,
                       const float* rest_bone_directions) {
  return init_model(model, config, rest_bone_directions, nullptr, nullptr);
}

Status Estimator::init_model(const ModelView& model, const EstimatorConfig& config,
                             const float* rest_bone_directions, const bool* part_is_limb,
                             const bool* turns_with_root) {
  initialised_ = false;
  Status st = validate_model(model);
  if (!st.ok()) return st;
  const int32_t k = config.k != 0 ? config.k : model.k;
  const int32_t k_out = config.k_out != 0 ? config.k_out : model.k_out;
  if (k < 1) return make_status(StatusCode::kBelowMinimum, "config.k", k, 1);
  if (k > kMaxK) return make_status(StatusCode::kAboveCapacity, "config.k", k, kMaxK);
  if (k > model.n) return make_status(StatusCode::kAboveCapacity, "config.k", k, model.n);
  if (k_out < 1) return make_status(StatusCode::kBelowMinimum, "config.k_out", k_out, 1);
  if (k_out > kMaxKOut) return make_status(StatusCode::kAboveCapacity, "config.k_out", k_out, kMaxKOut);
  if (k_out > model.n) return make_status(StatusCode::kAboveCapacity, "config.k_out", k_out, model.n);
  if (config.threshold < 1) return make_status(StatusCode::kBelowMinimum, "config.threshold", config.threshold, 1);
  // The ranking's and the limb twist's weights: each non-negative and finite.
  const struct {
    float value;
    const char* field;
  } weights[] = {{config.continuity_bits, "config.continuity_bits"},
                 {config.pooled_distance_weight, "config.pooled_distance_weight"},
                 {config.twist_fusion, "config.twist_fusion"}};
  for (const auto& w : weights)
    if (!(w.value >= 0.0f) || !std::isfinite(w.value))
      return make_status(StatusCode::kBadValue, w.field, std::isfinite(w.value) ? static_cast<int64_t>(w.value) : -1, 0);
  const float image_reg = config.image_reg != 0.0f ? config.image_reg : model.reg;
  if (!(image_reg >= 0.0f) || !(image_reg <= 1.0f))
    return make_status(StatusCode::kBadValue, "config.image_reg", std::isfinite(image_reg) ? static_cast<int64_t>(image_reg * 1e6f) : -1, 0);
  if (!known_method(config.method, model))
    return make_status(StatusCode::kBadValue,
                       unknown_method_field(config.method, "config.method", "config.method (part-knn needs a blob with parts)",
                                            "config.method (oos needs a blob with the aligned manifold)"),
                       static_cast<int64_t>(config.method), model.part_count > 0 ? 2 : 1);
  pool2_ = config.pool2_candidates > 0 && model.part_count > 0;
  if (pool2_ && config.pool2_candidates < k)
    return make_status(StatusCode::kBelowMinimum, "config.pool2_candidates", config.pool2_candidates, k);
  if (config.pool2_candidates > kMaxPool2Candidates)
    return make_status(StatusCode::kAboveCapacity, "config.pool2_candidates", config.pool2_candidates,
                       kMaxPool2Candidates);
  if (config.pool2_candidates < 0)
    return make_status(StatusCode::kBelowMinimum, "config.pool2_candidates", config.pool2_candidates, 0);
  pool4_ = pool2_ && config.pool4_candidates > 0;
  if (pool4_ && config.pool4_candidates < config.pool2_candidates)
    return make_status(StatusCode::kBelowMinimum, "config.pool4_candidates", config.pool4_candidates,
                       config.pool2_candidates);
  if (config.pool4_candidates > kMaxPool4Candidates)
    return make_status(StatusCode::kAboveCapacity, "config.pool4_candidates", config.pool4_candidates,
                       kMaxPool4Candidates);
  if (config.pool4_candidates < 0)
    return make_status(StatusCode::kBelowMinimum, "config.pool4_candidates", config.pool4_candidates, 0);
  pool2_parts_.clear();
  pool4_parts_.clear();
  if (pool2_) {
    st = pool2_parts_.build(model, "pool2 words (n x the parts' 2x2-pooled words)");
    if (!st.ok()) return st;
  }
  if (pool4_) {
    st = pool4_parts_.build(model, "pool4 words (n x the parts' 4x4-pooled words)", kPool4RareShare);
    if (!st.ok()) return st;
  }
  static_assert(Pooled4Parts::kMaxPartWords <= kMaxSelectWords, "select_hamming takes any part's 4x4 rows");
  if (!filter_.configure(config.kalman, model.pose_dim) || !root_filter_.configure(config.kalman, kRootFilterDim))
    return make_status(StatusCode::kBadValue, "config.kalman", -1, 0);
  if (model.root != nullptr && model.cameras == nullptr)
    return make_status(StatusCode::kInvalidArgument, "model.cameras (the root needs them)");
  for (int32_t j = 0; j < model.n; ++j)
    image_popcounts_[j] = image_popcount(model.packed_images + int64_t(j) * model.words_per_image, model.words_per_image);
  for (int32_t p = 0; p < model.part_count; ++p)
    mask_word_span(model.part_masks + int64_t(p) * model.words_per_image, model.words_per_image, part_span_[p][0],
                   part_span_[p][1]);
  for (int32_t p = 0; p < model.part_count; ++p)
    for (int32_t j = 0; j < model.n; ++j)
      part_popcounts_[p][j] = static_cast<uint16_t>(masked_popcount(model.packed_images + int64_t(j) * model.words_per_image,
                                                                    model.part_masks + int64_t(p) * model.words_per_image,
                                                                    model.words_per_image));
  model_ = model;
  config_ = config;
  k_ = k;
  k_out_ = k_out;
  image_reg_ = image_reg;
  joint_count_ = model.pose_dim / pose_encoding_floats_per_joint(model.pose_encoding);
  int32_t part_joints = 0;
  for (int32_t p = 0; p < model.part_count; ++p) part_joints += static_cast<int32_t>(model.parts[p].joint_count);
  parts_cover_all_ = model.part_count > 0 && part_joints == joint_count_;
  has_rest_directions_ = false;
  if (rest_bone_directions != nullptr && model.pose_encoding == kPoseEncodingRot6d) {
    has_rest_directions_ = true;
    for (int32_t j = 0; j < joint_count_; ++j)
      for (int c = 0; c < 3; ++c) rest_bone_directions_[j][c] = rest_bone_directions[j * 3 + c];
  }
  for (int32_t j = 0; j < kMaxActiveJoints; ++j) turns_with_root_[j] = turns_with_root != nullptr && j < joint_count_ && turns_with_root[j];
  for (int32_t p = 0; p < kMaxParts; ++p)
    part_is_limb_[p] = part_is_limb != nullptr && p < model.part_count && has_rest_directions_ && part_is_limb[p];
  build_camera_masks();
  calibrate_confidence();
  initialised_ = true;
  return ok_status();
}

Status Estimator::estimate(const FrameView* frames, int32_t m, uint64_t sequence,
                           uint64_t timestamp_ns, Estimate& out) {
  out.sequence = sequence;
  out.timestamp_ns = timestamp_ns;
  out.filter_reset = false;
  out.smoothed_valid = false;
  out.root_valid = false;
  if (!initialised_) return out.status = make_status(StatusCode::kNotInitialised, "estimator");
  if (frames == nullptr) return out.status = make_status(StatusCode::kInvalidArgument, "frames");
  if (m != model_.m) return out.status = make_status(StatusCode::kBadValue, "frame count m", m, model_.m);
  // The root first: a frame set whose root is not seen, or lies beyond the trained placements,
  // shows an actor the model has no images of, so it gives no pose either.
  RootEstimate root;
  if (model_.root != nullptr) {
    Status st = measure_root(frames, m, model_.cameras, *model_.root, config_.threshold, root_measurement_);
    if (st.ok()) st = estimate_root(root_measurement_, *model_.root, root);
    if (!st.ok()) return out.status = st;
  }
  // Tiles go into members rather than the stack: preprocess_tile already uses ~20 kB of stack.
  const uint8_t* tile_ptrs[kMaxCameras];
  const bool follow = model_.root != nullptr && model_.root->crops_follow_root != 0;
  for (int32_t cam = 0; cam < m; ++cam) {
    PixelBox followed;
    if (follow) {
      const Status st = root_crop(model_.cameras[cam], cam, model_.crop[cam], *model_.root, root_measurement_.anchor_m[cam],
                                  root_measurement_.foot_row_px[cam], followed);
      if (!st.ok()) return out.status = st;
    }
    const Status st = preprocess_tile(frames[cam], config_.threshold, tiles_[cam], nullptr,
                                      follow ? &followed : model_.fixed_crop ? &model_.crop[cam] : nullptr,
                                      static_cast<MaskCleanup>(model_.mask_cleanup));
    if (!st.ok()) return out.status = name_camera(st, cam);
    tile_ptrs[cam] = tiles_[cam];
  }
  pack_tiles(tile_ptrs, m, packed_, model_.bit_order);
  const bool continues = has_previous_ && track_continues(previous_sequence_, previous_timestamp_ns_, sequence,
                                                          timestamp_ns, config_.kalman.max_gap_ns);
  Status st = run(packed_, config_.method, -1, out, continues ? previous_pose_ : nullptr);
  if (!st.ok()) return st;
  for (int32_t c = 0; c < model_.pose_dim; ++c) previous_pose_[c] = out.unfiltered_pose[c];
  has_previous_ = true;
  if (model_.root != nullptr) {
    take_out_turn(root, out.unfiltered_pose);
    for (int32_t c = 0; c < model_.pose_dim; ++c) out.pose[c] = out.unfiltered_pose[c];
  }
  previous_sequence_ = sequence;
  previous_timestamp_ns_ = timestamp_ns;
  if (config_.filter) {
    const TemporalFilter::Step step = filter_.filter_pose(out.unfiltered_pose, sequence, timestamp_ns,
                                                          model_.pose_encoding, model_.pose_dim, out.pose,
                                                          out.smoothed_pose);
    out.filter_reset = step.reset;
    out.smoothed_valid = step.smoothed_valid;
    out.smoothed_sequence = step.smoothed_sequence;
    out.smoothed_timestamp_ns = step.smoothed_timestamp_ns;
    if (out.smoothed_valid) fill_joints(out.smoothed_pose, out.smoothed_joint_rotations, out.smoothed_joint_directions);
  }
  fill_joints(out.pose, out.joint_rotations, out.joint_directions);
  if (model_.root != nullptr) fill_root(root, sequence, timestamp_ns, out);
  return out.status;
}

void Estimator::fill_root(const RootEstimate& root, uint64_t sequence, uint64_t timestamp_ns, Estimate& out) {
  out.root_valid = true;
  const float measured[kRootFilterDim] = {root.position_m[0], root.position_m[1], root.position_m[2], root.yaw_rad};
  float filtered[kRootFilterDim] = {measured[0], measured[1], measured[2], measured[3]};
  float smoothed[kRootFilterDim] = {};
  if (config_.filter) {
    // The root's filter runs on the pose filter's frames with its rule, so the two reset together
    // and the smoothed root belongs to the smoothed pose's trigger.
    root_filter_.update(measured, sequence, timestamp_ns, filtered);
    uint64_t smoothed_sequence = 0, smoothed_timestamp_ns = 0;
    if (out.smoothed_valid && root_filter_.smoothed(smoothed, &smoothed_sequence, &smoothed_timestamp_ns)) {
      for (int c = 0; c < 3; ++c) out.smoothed_root_position_m[c] = smoothed[c];
      out.smoothed_root_yaw_rad = smoothed[3];
    }
  }
  for (int c = 0; c < 3; ++c) {
    out.unfiltered_root_position_m[c] = measured[c];
    out.root_position_m[c] = filtered[c];
  }
  out.unfiltered_root_yaw_rad = measured[3];
  out.root_yaw_rad = filtered[3];
}

Status Estimator::estimate_from_packed(const uint64_t* packed, int32_t words, EstimateMethod method,
                                       int32_t exclude_index, Estimate& out, const float* previous_pose) {
  out.filter_reset = false;
  out.smoothed_valid = false;
  out.root_valid = false;
  if (!initialised_) return out.status = make_status(StatusCode::kNotInitialised, "estimator");
  if (packed == nullptr) return out.status = make_status(StatusCode::kInvalidArgument, "packed");
  if (words != model_.words_per_image)
    return out.status = make_status(StatusCode::kBadValue, "words", words, model_.words_per_image);
  if (exclude_index >= model_.n)
    return out.status = make_status(StatusCode::kAboveCapacity, "exclude_index", exclude_index, model_.n - 1);
  if (!known_method(method, model_))
    return out.status = make_status(StatusCode::kBadValue,
                                    unknown_method_field(method, "method", "method (part-knn needs a blob with parts)",
                                                         "method (oos needs a blob with the aligned manifold)"),
                                    static_cast<int64_t>(method), model_.part_count > 0 ? 2 : 1);
  const Status st = run(packed, method, exclude_index, out, previous_pose);
  if (st.ok()) fill_joints(out.pose, out.joint_rotations, out.joint_directions);
  return st;
}

Status Estimator::run(const uint64_t* packed, EstimateMethod method, int32_t exclude_index, Estimate& out,
                      const float* previous_pose) {
  const ModelView& mv = model_;
  out.method = method;
  out.pose_dim = mv.pose_dim;
  out.d = mv.d;

  // part-knn reads the whole image only for joints outside every part (protocol B has none): the
  // image scan is the larger part of its time, and its parts' scans give the confidence.
  const bool whole_image = method != EstimateMethod::kPartKnn || !parts_cover_all_;
  const int32_t k = k_;
  if (whole_image) {
    const Status st = neighbours_and_weights(packed, -1, exclude_index, out.neighbours, out.neighbour_hamming,
                                             out.neighbour_weights, out.image_residual_bits);
    if (!st.ok()) return out.status = st;
    out.k = k;
  } else {
    out.k = 0;
    out.image_residual_bits = 0.0f;
    for (int32_t j = 0; j < kMaxK; ++j) {
      out.neighbours[j] = 0;
      out.neighbour_hamming[j] = 0;
      out.neighbour_weights[j] = 0.0f;
    }
  }
  if (method != EstimateMethod::kPartKnn) {
    out.part_count = 0;
    out.part_k = 0;
  }
  if (method == EstimateMethod::kImageKnn || method == EstimateMethod::kPartKnn) {
    out.k_out = 0;
    out.manifold_distance = 0.0f;
    for (int32_t c = 0; c < mv.d; ++c) out.manifold_coords[c] = 0.0f;
    if (whole_image)
      combine_poses(mv.training_poses, mv.pose_dim, out.neighbours, out.neighbour_weights, k, out.unfiltered_pose);
    if (method == EstimateMethod::kPartKnn) {
      const Status st = estimate_parts(packed, exclude_index, out, previous_pose);
      if (!st.ok()) return out.status = st;
    }
  } else {
    project_out_of_sample(mv.kernel_weights, mv.d, out.neighbours, out.neighbour_weights, k, out.manifold_coords);
    EuclideanNeighbour manifold_nn[kMaxKOut];
    const int32_t k_out = knn_euclidean(out.manifold_coords, mv.training_embedding, mv.n, mv.d, k_out_,
                                        exclude_index, manifold_nn);
    if (k_out < k_out_)
      return out.status = make_status(StatusCode::kAboveCapacity, "k_out (candidates)", k_out_, k_out);
    out.k_out = k_out;
    for (int32_t j = 0; j < k_out; ++j) out.manifold_neighbours[j] = manifold_nn[j].index;
    out.manifold_distance = std::sqrt(manifold_nn[0].distance_sq);
    float manifold_gram[kMaxKOut * kMaxKOut];
    euclidean_gram(out.manifold_coords, mv.training_embedding, mv.d, out.manifold_neighbours, k_out, manifold_gram);
    if (!reconstruction_weights<float>(manifold_gram, k_out, mv.reg, out.manifold_weights))
      return out.status = make_status(StatusCode::kNumericalFailure, "manifold weights", k_out);
    combine_poses(mv.training_poses, mv.pose_dim, out.manifold_neighbours, out.manifold_weights, k_out,
                  out.unfiltered_pose);
  }
  if (!project_pose(mv.pose_encoding, mv.pose_dim, out.unfiltered_pose))
    return out.status = make_status(StatusCode::kNumericalFailure, "pose projection", mv.pose_dim);
  for (int32_t c = 0; c < mv.pose_dim; ++c) out.pose[c] = out.unfiltered_pose[c];
  out.joint_count = joint_count_;
  score_confidence(out);
  score_camera_residuals(packed, out);
  // The joint rotations are filled by the callers, once, from the pose they output.
  return out.status = ok_status();
}

void Estimator::take_out_turn(const RootEstimate& root, float* pose) const {
  // The images show the actor turned by at most yaw_half_rad; the rest of the turn (up to the
  // margin) the limbs' silhouettes show as their direction in the rig, which the body turns back.
  if (model_.root == nullptr) return;
  const float half = model_.root->yaw_half_rad;
  const float excess = root.yaw_rad > half ? root.yaw_rad - half : root.yaw_rad < -half ? root.yaw_rad + half : 0.0f;
  if (excess == 0.0f) return;
  // R_y(-excess) applied to each column (rot6d) or to the direction (unit-direction).
  const float c = std::cos(excess), s = std::sin(excess);
  const int32_t floats = pose_encoding_floats_per_joint(model_.pose_encoding);
  for (int32_t j = 0; j < joint_count_; ++j) {
    if (!turns_with_root_[j]) continue;
    for (int32_t v = 0; v + 3 <= floats; v += 3) {
      float* a = pose + j * floats + v;
      const float x = a[0], z = a[2];
      a[0] = c * x - s * z;
      a[2] = s * x + c * z;
    }
  }
}

void Estimator::fill_joints(const float* pose, float (*rotations)[4], float (*directions)[3]) const {
  for (int32_t j = 0; j < joint_count_; ++j) {
    if (model_.pose_encoding == kPoseEncodingRot6d) {
      float r[9];
      // The pose is already projected, so Gram–Schmidt cannot fail here; identity if it did.
      if (!rotation_from_rot6d(pose + 6 * j, r)) {
        for (int i = 0; i < 9; ++i) r[i] = (i % 4 == 0) ? 1.0f : 0.0f;
      }
      quaternion_from_rotation(r, rotations[j]);
      const float* rest = rest_bone_directions_[j];
      for (int row = 0; row < 3; ++row)
        directions[j][row] =
            has_rest_directions_ ? r[row * 3] * rest[0] + r[row * 3 + 1] * rest[1] + r[row * 3 + 2] * rest[2] : 0.0f;
    } else {
      for (int c = 0; c < 3; ++c) directions[j][c] = pose[3 * j + c];
      rotations[j][0] = 1.0f;
      rotations[j][1] = rotations[j][2] = rotations[j][3] = 0.0f;
    }
  }
}

}  // namespace mocap