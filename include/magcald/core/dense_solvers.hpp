// Dynamic-size dense linear algebra behind plain functions, all compiled in one file
// (src/core/dense_solvers.cpp). Pure math.
//
// Why not call Eigen's solvers where they are used: each is a large template, instantiated
// and optimised again in every unit of the core that names it. The fits named the same few
// (a QR least-squares solve, a symmetric eigensolver, an LDLT and an LU), and they were most
// of the core's compile: under the sanitizers JacobiSVD<MatrixXd> alone took 10 s, the
// 10 x 10 eigensolver 10 s, each further QR, LDLT or eigensolver 8 s (docs/development.md,
// "Build and test time"). Fixed-size 3 x 3 work stays inline: it is cheap to compile.
#pragma once

#include <Eigen/Core>

namespace magcald::dense {

// The x minimising |a x - b| column by column (column-pivoting Householder QR: rank-revealing,
// and it keeps a's conditioning where the normal equations would square it).
Eigen::MatrixXd least_squares(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

// A symmetric matrix's eigenvalues, ascending, and the unit eigenvectors in the same order
// (columns). Only the lower triangle is read.
struct SymmetricEigen {
    Eigen::VectorXd values;
    Eigen::MatrixXd vectors;
};
SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& m);
Eigen::VectorXd symmetric_eigenvalues(const Eigen::MatrixXd& m);

// m^-1 v for a symmetric positive semidefinite m, by LDLT (a zero pivot gives 0 there).
Eigen::VectorXd symmetric_solve(const Eigen::MatrixXd& m, const Eigen::VectorXd& v);
// m^-1 for a symmetric positive semidefinite m, by LDLT.
Eigen::MatrixXd symmetric_inverse(const Eigen::MatrixXd& m);
// m^-1 for a square m, by LU with partial pivoting (a singular m gives infinities).
Eigen::MatrixXd inverse(const Eigen::MatrixXd& m);

}  // namespace magcald::dense
