#include "mocap/offline/eigensolver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/CholmodSupport>
#include <Spectra/SymEigsShiftSolver.h>

#include "mocap/sim/error.h"

namespace mocap::offline {
namespace {

// Spectra's shift-solve operator concept: y = P (M − σI)^{-1} P x through one sparse Cholesky, with
// P = I − 11^T/n. The constant vector is an exact null vector of M (rows of W sum to 1), so P
// commutes with M and the operator keeps every other eigenpair while mapping the constant one to 0.
// Deflating it explicitly matters when the graph is nearly disconnected: then λ_1 is so close to 0
// that the constant vector and the first non-trivial one cannot be told apart numerically, and
// "compute d + 1, drop the smallest" returns a mixture of the two.
class CholeskyShiftSolve {
 public:
  using Scalar = double;
  CholeskyShiftSolve(const SparseMatrix& m, std::string progress_stage) : m_(m), stage_(std::move(progress_stage)) {}
  Eigen::Index rows() const { return m_.rows(); }
  Eigen::Index cols() const { return m_.cols(); }
  void set_shift(double sigma) {
    SparseMatrix shifted = m_;
    for (Eigen::Index i = 0; i < shifted.rows(); ++i) shifted.coeffRef(i, i) -= sigma;
    if (!stage_.empty()) std::fprintf(stderr, "%s: factorising M - sigma I (n = %lld)...\r", stage_.c_str(), static_cast<long long>(m_.rows()));
    start_ = last_draw_ = std::chrono::steady_clock::now();
    cholesky_.compute(shifted);
    factorise_s_ = seconds(start_);
    start_ = std::chrono::steady_clock::now();
    if (cholesky_.info() != Eigen::Success)
      throw sim::Error("eigensolver: the sparse Cholesky factorisation of M - sigma*I failed (sigma = " + std::to_string(sigma) + ")");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, m_.rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, m_.rows());
    y = cholesky_.solve((x.array() - x.mean()).matrix());
    y.array() -= y.mean();
    ++operations_;
    if (!stage_.empty() && std::chrono::steady_clock::now() - last_draw_ > std::chrono::milliseconds(250)) {
      last_draw_ = std::chrono::steady_clock::now();
      draw(false);
    }
  }
  int64_t operations() const { return operations_; }
  /// The final line: factorisation and solves.
  void finish() const {
    if (!stage_.empty()) draw(true);
  }

 private:
  static double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void draw(bool final_line) const {
    const double t = seconds(start_);
    std::fprintf(stderr, "%s: factorised in %.1f s, %lld solves %s %.1f s (%.2f/s)%s\033[K%s", stage_.c_str(), factorise_s_,
                 static_cast<long long>(operations_), final_line ? "in" : "so far,", t,
                 t > 0 ? static_cast<double>(operations_) / t : 0.0, final_line ? "" : ", until Spectra converges",
                 final_line ? "\n" : "\r");
  }

  const SparseMatrix& m_;
  std::string stage_;
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> cholesky_;
  mutable int64_t operations_ = 0;
  std::chrono::steady_clock::time_point start_;
  mutable std::chrono::steady_clock::time_point last_draw_;
  double factorise_s_ = 0;
};

double infinity_norm(const SparseMatrix& m) {
  Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(m.rows());
  for (Eigen::Index c = 0; c < m.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(m, c); it; ++it) row_sum(it.row()) += std::abs(it.value());
  return row_sum.maxCoeff();
}

void fix_signs(Eigen::MatrixXd& v) {
  for (Eigen::Index c = 0; c < v.cols(); ++c) {
    Eigen::Index at = 0;
    v.col(c).cwiseAbs().maxCoeff(&at);
    if (v(at, c) < 0) v.col(c) = -v.col(c);
  }
}

// |cos| of the angle between v and the constant vector.
double constant_alignment(const Eigen::VectorXd& v) {
  return std::abs(v.sum()) / (std::sqrt(static_cast<double>(v.size())) * v.norm());
}

// The Rayleigh quotient of the constant vector: ≈ 0 for an LLE matrix.
double constant_rayleigh(const SparseMatrix& m) {
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(m.rows());
  return one.dot(m * one) / static_cast<double>(m.rows());
}

// `values`/`vectors`: the d + 1 smallest non-trivial eigenpairs, ascending.
Spectrum from_sorted(const SparseMatrix& m, const Eigen::VectorXd& values, const Eigen::MatrixXd& vectors, int32_t dim) {
  Spectrum s;
  s.null_value = constant_rayleigh(m);
  s.values = values.head(dim);
  s.vectors = vectors.leftCols(dim);
  s.next_value = values(dim);
  fix_signs(s.vectors);
  return s;
}

}  // namespace

Spectrum smallest_eigenvectors(const SparseMatrix& m, const EigenSolverOptions& options,
                               const std::string& progress_stage) {
  const int32_t n = static_cast<int32_t>(m.rows());
  const int32_t nev = options.dim + 1;
  if (options.dim < 1 || nev + 1 >= n)
    throw sim::Error("eigensolver: dim = " + std::to_string(options.dim) + " needs n > dim + 2, n = " + std::to_string(n));
  if (options.shift > 0) throw sim::Error("eigensolver: the shift must be negative (M is positive semi-definite)");
  const double sigma = options.shift < 0 ? options.shift : -kAutoShiftFactor * infinity_norm(m);
  const int32_t ncv = std::min(n, options.ncv > 0 ? std::max(options.ncv, nev + 1) : std::max(2 * nev + 1, 24));
  CholeskyShiftSolve op(m, progress_stage);
  Spectra::SymEigsShiftSolver<CholeskyShiftSolve> eigs(op, nev, ncv, sigma);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestMagn, options.max_iterations, options.tolerance, Spectra::SortRule::SmallestAlge);
  op.finish();
  if (eigs.info() != Spectra::CompInfo::Successful)
    throw sim::Error("eigensolver: Spectra did not converge in " + std::to_string(options.max_iterations) +
                     " restarts (n = " + std::to_string(n) + ", shift " + std::to_string(sigma) + ")");
  Spectrum s = from_sorted(m, eigs.eigenvalues(), eigs.eigenvectors(), options.dim);
  for (Eigen::Index c = 0; c < s.vectors.cols(); ++c)
    if (constant_alignment(s.vectors.col(c)) > 1e-6)
      throw sim::Error("eigensolver: eigenvector " + std::to_string(c) + " is not orthogonal to the constant vector");
  s.shift = sigma;
  s.iterations = static_cast<int32_t>(eigs.num_iterations());
  s.operations = op.operations();
  return s;
}

Spectrum smallest_eigenvectors_dense(const SparseMatrix& m, int32_t dim) {
  const Eigen::MatrixXd dense(m);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(dense);
  if (solver.info() != Eigen::Success) throw sim::Error("dense eigensolver failed");
  // The dense reference does not deflate: it returns the full spectrum, so the constant pair
  // (the smallest) is dropped after checking that it is the constant vector.
  if (constant_alignment(solver.eigenvectors().col(0)) < 0.999)
    throw sim::Error("dense eigensolver: the smallest eigenvector is not the constant one (|cos| = " +
                     std::to_string(constant_alignment(solver.eigenvectors().col(0))) + ")");
  return from_sorted(m, solver.eigenvalues().segment(1, dim + 1), solver.eigenvectors().middleCols(1, dim + 1), dim);
}

}  // namespace mocap::offline
