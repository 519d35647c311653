// Linear blend skinning on the CPU, called once per rendered pose.
#pragma once
#include <mocap/sim/body.h>

#include <Eigen/Core>
#include <vector>

namespace mocap::sim {

/// Deforms the body's bind-pose vertices into `pose` (linear blend skinning, 4 influences).
/// `positions_out` is resized to the vertex count; once it has that size (and after the first call
/// on this thread, which sizes a per-thread joint-matrix buffer) nothing is allocated.
/// Throws Error if the pose does not match the body's skeleton.
void skin(const Body& body, const Pose& pose, std::vector<Eigen::Vector3f>& positions_out);

}  // namespace mocap::sim
