// Dense reference linear algebra for tests: Eigen's SVD, LU and eigen solvers on
// dynamic-size double matrices only. One instantiation per test file instead of one per
// fixed size: fixed-size JacobiSVD at -O3 cost minutes of compile time per TU.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

namespace stackpick::test {

/// Singular values of A, descending.
inline Eigen::VectorXd singular_values(const Eigen::MatrixXd& A) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues();
}

/// Full SVD of A (U and V square).
inline Eigen::JacobiSVD<Eigen::MatrixXd> full_svd(const Eigen::MatrixXd& A) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
}

/// The SVD-filtered damped least-squares solution Σ σᵢ/(σᵢ²+λ²) vᵢ uᵢᵀ b.
inline Eigen::VectorXd svd_filtered_dls(const Eigen::MatrixXd& J, const Eigen::VectorXd& b,
                                        double lambda_sq) {
  const auto svd = full_svd(J);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(J.cols());
  for (Eigen::Index i = 0; i < svd.singularValues().size(); ++i) {
    const double s = svd.singularValues()(i);
    q += s / (s * s + lambda_sq) * svd.matrixV().col(i) * svd.matrixU().col(i).dot(b);
  }
  return q;
}

/// Minimum-norm least-squares solution (the pseudo-inverse) through the SVD.
inline Eigen::VectorXd pinv_solve(const Eigen::MatrixXd& J, const Eigen::VectorXd& b) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
  return svd.solve(b);
}

/// x = A⁻¹ b with a full-pivot LU.
inline Eigen::VectorXd lu_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  return A.fullPivLu().solve(b);
}

/// Eigenvalues of a symmetric matrix, ascending.
inline Eigen::VectorXd symmetric_eigenvalues(const Eigen::MatrixXd& A) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A, Eigen::EigenvaluesOnly).eigenvalues();
}

}  // namespace stackpick::test
