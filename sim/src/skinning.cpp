#include <mocap/sim/skinning.h>

#include <mocap/sim/error.h>

namespace mocap::sim {
namespace {

// One skinning matrix as four float columns padded to 4 lanes, so each vertex costs a handful of
// 4-wide multiply-adds.
struct JointMatrix {
  Eigen::Vector4f column[4];
};

}  // namespace

void skin(const Body& body, const Pose& pose, std::vector<Eigen::Vector3f>& positions_out) {
  // Per-thread buffers: sized on the first call, reused (no allocation) afterwards.
  thread_local std::vector<Eigen::Isometry3d> world;
  thread_local std::vector<JointMatrix> matrices;
  world_from_joint(body.skeleton, pose, world);
  const size_t joint_count = world.size();
  if (body.joint_from_mesh.size() != joint_count) {
    throw error_at(body.source_path, 0, "body has no bind matrix per joint");
  }
  matrices.resize(joint_count);
  for (size_t j = 0; j < joint_count; ++j) {
    const Eigen::Matrix4f m = (world[j] * body.joint_from_mesh[j]).matrix().cast<float>();
    for (int c = 0; c < 4; ++c) matrices[j].column[c] = m.col(c);
  }

  const size_t n = body.rest_positions_m.size();
  positions_out.resize(n);
  const Eigen::Vector3f* rest = body.rest_positions_m.data();
  const std::array<uint16_t, 4>* joints = body.skin_joints.data();
  const std::array<float, 4>* weights = body.skin_weights.data();
  const JointMatrix* m = matrices.data();
  for (size_t v = 0; v < n; ++v) {
    const float x = rest[v].x();
    const float y = rest[v].y();
    const float z = rest[v].z();
    Eigen::Vector4f blended = Eigen::Vector4f::Zero();
    for (size_t k = 0; k < 4; ++k) {
      const float w = weights[v][k];
      // Most vertices have one or two influences: skipping the zero ones halves the work.
      if (w == 0.0f) continue;
      const JointMatrix& jm = m[joints[v][k]];
      blended += w * (jm.column[0] * x + jm.column[1] * y + jm.column[2] * z + jm.column[3]);
    }
    positions_out[v] = blended.head<3>();
  }
}

}  // namespace mocap::sim
