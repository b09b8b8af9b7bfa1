#include "magcald/core/dense_solvers.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

namespace magcald::dense {

Eigen::MatrixXd least_squares(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return a.colPivHouseholderQr().solve(b);
}

SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& m) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(m);
    return {eigen.eigenvalues(), eigen.eigenvectors()};
}

Eigen::VectorXd symmetric_eigenvalues(const Eigen::MatrixXd& m) {
    return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m, Eigen::EigenvaluesOnly).eigenvalues();
}

Eigen::VectorXd symmetric_solve(const Eigen::MatrixXd& m, const Eigen::VectorXd& v) { return m.ldlt().solve(v); }

Eigen::MatrixXd symmetric_inverse(const Eigen::MatrixXd& m) {
    return m.ldlt().solve(Eigen::MatrixXd::Identity(m.rows(), m.cols()));
}

Eigen::MatrixXd inverse(const Eigen::MatrixXd& m) { return m.inverse(); }

}  // namespace magcald::dense
