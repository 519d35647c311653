#include "mocap/offline/model_blob.h"

#include <algorithm>
#include <vector>

#include "mocap/offline/root_fit.h"
#include "mocap/sim/error.h"
#include "mocap/sim/skeleton.h"

namespace mocap::offline {

BlobContents make_blob_contents(const TrainingSet& set, const sim::Rig& rig, const sim::Body& body,
                                const TrainedManifold* trained, int32_t k, int32_t k_out, double reg,
                                const std::string& protocol, uint64_t seed, const std::string& tool_version,
                                EstimateMethod default_method) {
  BlobContents b;
  b.n = set.n;
  b.m = set.cameras;
  b.d = trained != nullptr ? static_cast<int32_t>(trained->kernel_weights.cols()) : 0;
  b.pose_dim = static_cast<int32_t>(set.poses.cols());
  b.k = k;
  b.k_out = k_out;
  b.reg = reg;
  b.pose_encoding = kPoseEncodingRot6d;
  b.packed_images = set.images;
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> pf = set.poses.cast<float>();
  if (trained != nullptr) {
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> kf = trained->kernel_weights.cast<float>();
    b.kernel_weights.assign(kf.data(), kf.data() + kf.size());
    b.training_embedding = b.kernel_weights;  // the manifold search runs in the kernel-weight space
    b.eigenvalues.assign(trained->embedding.values.data(),
                         trained->embedding.values.data() + trained->embedding.values.size());
  }
  b.training_poses.assign(pf.data(), pf.data() + pf.size());
  for (const sim::Camera& c : rig.cameras) {
    b.cameras.push_back(blob_camera(c));
    if (!set.crops.empty()) {
      // Inclusive in the trainer, half-open in the blob.
      const PixelBox& crop = set.crops[b.cameras.size() - 1];
      BlobCamera& cam = b.cameras.back();
      cam.crop[0] = static_cast<uint16_t>(crop.x0);
      cam.crop[1] = static_cast<uint16_t>(crop.y0);
      cam.crop[2] = static_cast<uint16_t>(crop.x1 + 1);
      cam.crop[3] = static_cast<uint16_t>(crop.y1 + 1);
    }
  }
  for (const TrainingPart& part : set.parts) {
    if (part.mask.size() != static_cast<size_t>(set.words_per_image))
      throw BlobWriteError("blob field parts: part mask of " + std::to_string(part.mask.size()) + " words, expected " +
                           std::to_string(set.words_per_image));
    BlobPart record{};
    record.first_joint = static_cast<uint32_t>(part.first_joint);
    record.joint_count = static_cast<uint32_t>(part.joint_count);
    b.parts.push_back(record);
    b.part_masks.insert(b.part_masks.end(), part.mask.begin(), part.mask.end());
  }
  b.bit_order = set.bit_order;
  const std::vector<Eigen::Vector3d> heads = sim::rest_heads_m(body.skeleton);
  for (int32_t j = 0; j < body.skeleton.joint_count(); ++j) {
    const bool active = std::find(set.active_joints.begin(), set.active_joints.end(), j) != set.active_joints.end();
    float offset[3], direction[3] = {0, 0, 0};
    const Eigen::Vector3d bone = body.rest_tail_m[static_cast<size_t>(j)] - heads[static_cast<size_t>(j)];
    for (int c = 0; c < 3; ++c) {
      offset[c] = static_cast<float>(body.skeleton.rest_offset_m[static_cast<size_t>(j)][c]);
      if (bone.norm() > 1e-9) direction[c] = static_cast<float>(bone[c] / bone.norm());
    }
    b.joints.push_back(make_blob_joint(body.skeleton.names[static_cast<size_t>(j)],
                                       body.skeleton.parent[static_cast<size_t>(j)], active, offset, direction));
  }
  b.metadata = make_blob_metadata(protocol, tool_version, seed, trained != nullptr ? trained->mu : 0.0);
  b.metadata.default_method = static_cast<uint32_t>(default_method);
  b.metadata.mask_cleanup = set.mask_cleanup;
  return b;
}

void set_blob_body_shape(BlobMetadata& metadata, const sim::BodyShape& shape) {
  const double factors[kBlobBodyShapeFactors] = {shape.height, shape.arms, shape.legs, shape.shoulders, shape.girth};
  for (int32_t i = 0; i < kBlobBodyShapeFactors; ++i) metadata.body_shape[i] = static_cast<float>(factors[i]);
}

sim::BodyShape blob_body_shape(const BlobMetadata& metadata) {
  double factors[kBlobBodyShapeFactors];
  for (int32_t i = 0; i < kBlobBodyShapeFactors; ++i) {
    const float f = metadata.body_shape[i];
    factors[i] = f == 0.0f ? 1.0 : static_cast<double>(f);
  }
  sim::BodyShape shape;
  shape.height = factors[0], shape.arms = factors[1], shape.legs = factors[2], shape.shoulders = factors[3], shape.girth = factors[4];
  return shape;
}

RenderSetOptions blob_preprocessing(const ModelView& model) {
  RenderSetOptions options;
  options.mask_cleanup = model.mask_cleanup;
  if (model.fixed_crop) options.crops.assign(model.crop, model.crop + model.m);
  if (model.bit_order != nullptr) options.bit_order.assign(model.bit_order, model.bit_order + model.m * kTileBits);
  if (model.root != nullptr && model.cameras != nullptr) {
    options.root = *model.root;
    options.root_cameras.assign(model.cameras, model.cameras + model.m);
  }
  return options;
}

sim::Rig rig_from_blob(const BlobView& blob, const std::string& source_path) {
  sim::Rig rig;
  rig.source_path = source_path;
  for (int32_t c = 0; c < blob.model.m; ++c) {
    const BlobCamera& b = blob.cameras[c];
    sim::Camera cam;
    cam.name = b.name;
    cam.width_px = static_cast<int32_t>(b.width_px);
    cam.height_px = static_cast<int32_t>(b.height_px);
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) cam.intrinsics(r, col) = b.matrix[r * 3 + col];
    for (int i = 0; i < 5; ++i) cam.distortion[static_cast<size_t>(i)] = b.distortions[i];
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 4; ++col) t(r, col) = b.camera_from_world[r * 4 + col];
    cam.camera_from_world = Eigen::Isometry3d(t);
    rig.cameras.push_back(cam);
  }
  return rig;
}

BlobView open_blob_file(const std::string& path, MappedFile& file) {
  char message[160];
  if (const Status s = file.open(path.c_str()); !s.ok()) throw sim::error_at(path, 0, s.format(message, sizeof message));
  BlobView blob;
  if (const Status s = open_blob(file.data(), file.size(), blob); !s.ok())
    throw sim::error_at(path, 0, s.format(message, sizeof message));
  return blob;
}

}  // namespace mocap::offline
