// The d smallest non-trivial eigenvectors of a sparse symmetric positive semi-definite LLE matrix
// (DESIGN §4.5): Spectra's Lanczos solver in shift-invert mode, (M − σI)^{-1} applied through a
// sparse Cholesky factorisation (CHOLMOD's supernodal LLT through Eigen::CholmodSupernodalLLT) at a
// small negative shift σ. Supernodal, because the LLE graphs' factors fill in heavily: at n ≈ 20 000
// Eigen's SimplicialLDLT took about 5 minutes per factorisation, CHOLMOD seconds.
//
// Numerics: M^X has eigenvalues down to 1e-10 while its largest are O(1..100). In shift-invert mode
// the operator's eigenvalues are 1/(λ − σ); Lanczos separates the wanted λ_1..λ_d from λ_{d+1} at
// the rate (λ_d − σ)/(λ_{d+1} − σ), so σ must be small against the wanted eigenvalues, while
// M − σI stays positive definite (a Cholesky factorisation of a positive definite matrix is backward stable at any
// condition number, so a tiny |σ| costs no accuracy beyond what the problem itself has: a backward
// error of eps·||M|| moves the eigenvalues by that much, for any solver, dense ones included).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "mocap/offline/lle.h"

namespace mocap::offline {

struct EigenSolverOptions {
  int32_t dim = 3;               ///< d, the number of non-trivial eigenvectors wanted
  double shift = 0.0;            ///< σ < 0; 0 picks −kAutoShiftFactor·||M||_∞
  double tolerance = 1e-12;      ///< Spectra's relative tolerance on the shift-inverted Ritz values
  int32_t max_iterations = 1000; ///< Spectra restarts
  int32_t ncv = 0;               ///< Lanczos basis size; 0 picks max(2·nev + 1, 24), at most n
};

/// Automatic shift as a fraction of the matrix's ∞-norm (its largest absolute row sum, an upper
/// bound of the largest eigenvalue). See eigensolver.cpp for the measurement behind the value.
inline constexpr double kAutoShiftFactor = 1e-9;

struct Spectrum {
  Eigen::VectorXd values;    ///< d smallest non-trivial eigenvalues, ascending
  Eigen::MatrixXd vectors;   ///< n × d, orthonormal columns, orthogonal to the constant vector;
                             ///< each column's largest-magnitude entry is positive (a fixed sign)
  double null_value = 0.0;   ///< Rayleigh quotient of the constant vector, 1^T M 1 / n (≈ 0)
  double next_value = 0.0;   ///< the (d+1)-th non-trivial eigenvalue: eigengap = next_value / values(d−1)
  double shift = 0.0;        ///< σ used
  int32_t iterations = 0;    ///< Spectra restarts
  int64_t operations = 0;    ///< shift-invert solves (one per Lanczos step)
};

/// Computes the d + 1 smallest non-trivial eigenpairs (the d wanted and one more for the eigengap)
/// with the constant null vector projected out of the operator (see eigensolver.cpp for why).
/// M must be an LLE matrix (M·1 = 0). Throws mocap::sim::Error when the factorisation fails or
/// Spectra does not converge. Check connectivity first: a disconnected graph has more zero
/// eigenvalues and its embedding is meaningless.
/// A non-empty `progress_stage` prints progress on stderr under that name: the factorisation's
/// time, then the solves' count and rate (no ETA: Spectra restarts until it converges).
Spectrum smallest_eigenvectors(const SparseMatrix& m, const EigenSolverOptions& options,
                               const std::string& progress_stage = {});

/// The same from a dense SelfAdjointEigenSolver: O(n^3), the reference for tests.
Spectrum smallest_eigenvectors_dense(const SparseMatrix& m, int32_t dim);

}  // namespace mocap::offline
