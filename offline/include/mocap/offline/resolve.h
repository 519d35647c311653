// The paper's equation 7, kept as the slow reference for the out-of-sample path: add the new image
// to the image k-NN graph (as a point with no pose), rebuild M^X over n + 1 points, pad M^p with a
// zero row and column, re-solve the (n+1)×(n+1) aligned eigenproblem, and map the new embedding onto
// the trained one by the least-squares affine map between their training rows (the eigenvectors
// are only defined up to such a map). Costs one sparse eigen solve per query.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "mocap/offline/align.h"

namespace mocap::offline {

/// The new image's coordinates in the trained kernel-weight space (comparable with
/// project_out_of_sample). `trained` must come from train_manifold on `problem`.
Eigen::VectorXd resolve_embedding(const LleProblem& problem, const TrainedManifold& trained, const uint64_t* query,
                                  const EigenSolverOptions& eigen);

}  // namespace mocap::offline
