// Helpers shared by the body, BVH, retargeting and pose-set tests.
#pragma once

#include <mocap/sim/body.h>

#include <Eigen/Core>
#include <functional>
#include <string>

namespace mocap::sim::test {

/// The shipped body (default_body_path()), loaded once for the whole test executable.
const Body& default_body();

/// Angle between two vectors in degrees, accurate also near 0 and 180.
double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

/// The message of the mocap::sim::Error that `f` throws, or "(no error)" if it returns.
std::string error_message(const std::function<void()>& f);

}  // namespace mocap::sim::test
