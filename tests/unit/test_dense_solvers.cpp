// The dynamic-size solvers the fits share (dense_solvers.hpp), on systems whose answer is
// known exactly.
#include "magcald/core/dense_solvers.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>

using namespace magcald;

namespace {

// A symmetric positive definite 3 x 3 with eigenvalues 1, 4 and 9 along known axes.
Eigen::MatrixXd known_spd(Eigen::MatrixXd& axes) {
    axes.resize(3, 3);
    const double r = 1.0 / std::sqrt(2.0);
    axes << r, -r, 0.0,  //
        r, r, 0.0,       //
        0.0, 0.0, 1.0;
    return axes * Eigen::Vector3d(4.0, 1.0, 9.0).asDiagonal() * axes.transpose();
}

TEST(DenseSolvers, TheLeastSquaresLineThroughFourPointsIsTheOneTheNormalEquationsGive) {
    // y = 2 + 3 x with residuals +1, -1, -1, +1 that no line can absorb (orthogonal to 1 and x).
    Eigen::MatrixXd a(4, 2);
    a << 1, -3, 1, -1, 1, 1, 1, 3;
    Eigen::MatrixXd b(4, 1);
    for (int i = 0; i < 4; ++i) b(i, 0) = 2.0 + 3.0 * a(i, 1) + (i == 0 || i == 3 ? 1.0 : -1.0);
    const Eigen::MatrixXd x = dense::least_squares(a, b);
    ASSERT_EQ(x.rows(), 2);
    ASSERT_EQ(x.cols(), 1);
    EXPECT_NEAR(x(0, 0), 2.0, 1e-12);
    EXPECT_NEAR(x(1, 0), 3.0, 1e-12);
}

TEST(DenseSolvers, EachColumnOfTheRightHandSideIsSolvedOnItsOwn) {
    Eigen::MatrixXd a(3, 2);
    a << 1, 0, 0, 1, 1, 1;
    Eigen::MatrixXd b(3, 2);
    b.col(0) = a * Eigen::Vector2d(5.0, -1.0);
    b.col(1) = a * Eigen::Vector2d(0.5, 7.0);
    const Eigen::MatrixXd x = dense::least_squares(a, b);
    EXPECT_NEAR((x.col(0) - Eigen::Vector2d(5.0, -1.0)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((x.col(1) - Eigen::Vector2d(0.5, 7.0)).norm(), 0.0, 1e-12);
}

TEST(DenseSolvers, TheEigenvaluesComeAscendingWithTheirOwnAxes) {
    Eigen::MatrixXd axes;
    const Eigen::MatrixXd m = known_spd(axes);
    const dense::SymmetricEigen eigen = dense::symmetric_eigen(m);
    ASSERT_EQ(eigen.values.size(), 3);
    EXPECT_NEAR(eigen.values[0], 1.0, 1e-12);
    EXPECT_NEAR(eigen.values[1], 4.0, 1e-12);
    EXPECT_NEAR(eigen.values[2], 9.0, 1e-12);
    // Axis 1 of `axes` has eigenvalue 1, axis 0 has 4, axis 2 has 9; a sign may flip.
    EXPECT_NEAR(std::abs(eigen.vectors.col(0).dot(axes.col(1))), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(eigen.vectors.col(1).dot(axes.col(0))), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(eigen.vectors.col(2).dot(axes.col(2))), 1.0, 1e-12);
    const Eigen::VectorXd values_only = dense::symmetric_eigenvalues(m);
    EXPECT_NEAR((values_only - eigen.values).norm(), 0.0, 1e-12);
}

TEST(DenseSolvers, TheThreeInversesUndoTheMatrix) {
    Eigen::MatrixXd axes;
    const Eigen::MatrixXd m = known_spd(axes);
    const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(3, 3);
    EXPECT_NEAR((m * dense::symmetric_inverse(m) - identity).norm(), 0.0, 1e-12);
    EXPECT_NEAR((m * dense::inverse(m) - identity).norm(), 0.0, 1e-12);
    const Eigen::Vector3d v(1.0, -2.0, 0.5);
    EXPECT_NEAR((m * dense::symmetric_solve(m, v) - v).norm(), 0.0, 1e-12);
}

TEST(DenseSolvers, ASingularMatrixGivesInfinitiesFromLuAndAFiniteAnswerFromLdlt) {
    // The two behave apart where a fit's normal matrix is singular: the LU inverse is not
    // finite, the LDLT solve leaves the null direction at 0 (a damped step that stays put).
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(2, 2);
    m(0, 0) = 2.0;
    EXPECT_FALSE(dense::inverse(m).allFinite());
    const Eigen::VectorXd x = dense::symmetric_solve(m, Eigen::Vector2d(4.0, 0.0));
    ASSERT_TRUE(x.allFinite());
    EXPECT_NEAR(x[0], 2.0, 1e-12);
    EXPECT_EQ(x[1], 0.0);
}

}  // namespace
