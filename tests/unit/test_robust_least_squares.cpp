// The solver the ellipsoid, hybrid and gravity fits share (robust_least_squares.hpp), on a
// straight line whose answer is known exactly (Levenberg-Marquardt stops within about 1e-8 of it).
#include "magcald/core/robust_least_squares.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace magcald;

namespace {

struct Point {
    double x, y;
};

// y = 2 + x / 2, each point off by +-0.1 in the pattern + - - + over every four: that pattern
// is orthogonal to 1 and to x, so least squares gives the line exactly and every |r| is 0.1.
std::vector<Point> line_points(int count, double off = 0.1) {
    static constexpr double kPattern[4] = {1.0, -1.0, -1.0, 1.0};
    std::vector<Point> points;
    for (int i = 0; i < count; ++i) points.push_back({double(i), 2.0 + 0.5 * i + off * kPattern[i % 4]});
    return points;
}

// r = p0 + p1 x - y, one residual a reading.
LeastSquaresProblem line_problem(const std::vector<Point>& points) {
    LeastSquaresProblem problem;
    problem.reading_count = static_cast<int>(points.size());
    for (int i = 0; i < problem.reading_count; ++i) problem.reading_of_residual.push_back(i);
    problem.evaluate = [points](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
        const auto n = static_cast<Eigen::Index>(points.size());
        r.resize(n);
        if (j) j->resize(n, 2);
        for (Eigen::Index i = 0; i < n; ++i) {
            const Point& q = points[static_cast<std::size_t>(i)];
            r[i] = p[0] + p[1] * q.x - q.y;
            if (j) (*j)(i, 0) = 1.0, (*j)(i, 1) = q.x;
        }
    };
    return problem;
}

Eigen::VectorXd start_at(double a, double b) { return Eigen::Vector2d(a, b); }

// The line's normal equations: sum of (1, x)(1, x)^T, and sum of (1, x) y.
struct LineNormalEquations {
    Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
};
LineNormalEquations normal_equations_of(const std::vector<Point>& points) {
    LineNormalEquations e;
    for (const Point& q : points) {
        const Eigen::Vector2d row(1.0, q.x);
        e.normal += row * row.transpose();
        e.rhs += row * q.y;
    }
    return e;
}

TEST(RobustFit, FindsTheLineAndItsResidualScale) {
    const RobustFitResult fit = robust_fit(line_problem(line_points(20)), start_at(0.0, 0.0), {});
    ASSERT_TRUE(fit.converged);
    EXPECT_NEAR(fit.parameters[0], 2.0, 1e-6);
    EXPECT_NEAR(fit.parameters[1], 0.5, 1e-6);
    EXPECT_EQ(fit.rejected, 0);
    EXPECT_NEAR(fit.sigma, 1.4826 * 0.1, 1e-7);  // 1.4826 times the median |r|
    EXPECT_NEAR(fit.rms, 0.1, 1e-7);
    // J^T J of the rows (1, x) for x = 0..19.
    ASSERT_EQ(fit.normal.rows(), 2);
    EXPECT_DOUBLE_EQ(fit.normal(0, 0), 20.0);
    EXPECT_DOUBLE_EQ(fit.normal(0, 1), 190.0);
    EXPECT_DOUBLE_EQ(fit.normal(1, 0), 190.0);
    EXPECT_DOUBLE_EQ(fit.normal(1, 1), 2470.0);
}

// The fit does not depend on the data's unit: the same line in units a million times smaller
// (its parameters 2e-6 and 5e-7) is fitted to the same relative precision, step for step, as
// the stopping tests are relative to the parameters' size and the cost.
TEST(RobustFit, TinyParametersAreFittedAsPreciselyAsLargeOnes) {
    std::vector<Point> tiny = line_points(20);
    for (Point& q : tiny) q.y *= 1e-6;
    const RobustFitResult large = robust_fit(line_problem(line_points(20)), start_at(0.0, 0.0), {});
    const RobustFitResult small = robust_fit(line_problem(tiny), start_at(0.0, 0.0), {});
    ASSERT_TRUE(small.converged);
    for (int i = 0; i < 2; ++i)
        EXPECT_NEAR(small.parameters[i] / 1e-6, large.parameters[i], 1e-9 * std::abs(large.parameters[i])) << i;
    EXPECT_NEAR(small.sigma / 1e-6, large.sigma, 1e-9 * large.sigma);
}

// max_iterations counts the steps taken: one step on a line, damped a little, lands next to
// the answer, far from the start. It is Marquardt's step at the first damping, 1e-3 of the
// normal matrix's diagonal: -(N + 1e-3 diag N)^-1 J^T r (every weight 1 from so far off: the
// Huber threshold is 1.5 sigma of the start's residuals).
TEST(RobustFit, OneIterationIsOneStep) {
    RobustFitOptions one;
    one.max_iterations = 1;
    one.max_rounds = 1;
    one.finish_with_least_squares = false;
    const std::vector<Point> points = line_points(20);
    const RobustFitResult fit = robust_fit(line_problem(points), start_at(0.0, 0.0), one);
    EXPECT_NEAR(fit.parameters[0], 2.0, 0.05);  // a few percent short: the damping
    EXPECT_NEAR(fit.parameters[1], 0.5, 0.0125);
    const LineNormalEquations e = normal_equations_of(points);
    const Eigen::Vector2d gradient = -e.rhs;  // J^T r with the residual at the start, 0 + 0 x - y
    Eigen::Matrix2d damped = e.normal;
    damped.diagonal() += 1e-3 * e.normal.diagonal();
    const Eigen::Vector2d step = -damped.ldlt().solve(gradient);
    EXPECT_LT((fit.parameters - step).norm(), 1e-9 * step.norm()) << fit.parameters.transpose() << " / " << step.transpose();
}

TEST(RobustFit, AnOutlierIsRejectedAndLeavesTheLineAndTheNormalMatrix) {
    std::vector<Point> points = line_points(20);
    points.push_back({5.0, 2.0 + 0.5 * 5.0 + 10.0});  // reading 21: 10 off, 5 sigma is 0.74
    const RobustFitResult fit = robust_fit(line_problem(points), start_at(0.0, 0.0), {});
    EXPECT_EQ(fit.rejected, 1);
    ASSERT_EQ(fit.inlier.size(), 21u);
    EXPECT_FALSE(fit.inlier[20]);
    for (std::size_t i = 0; i < 20; ++i) EXPECT_TRUE(fit.inlier[i]) << "reading " << i + 1;
    EXPECT_NEAR(fit.parameters[0], 2.0, 1e-6);
    EXPECT_NEAR(fit.parameters[1], 0.5, 1e-6);
    EXPECT_NEAR(fit.rms, 0.1, 1e-7);
    EXPECT_DOUBLE_EQ(fit.normal(0, 0), 20.0);  // the rejected row left out
}

// A reading beyond the Huber threshold but within the rejection limit (0.4 off: over 1.5 sigma,
// under 5) is weighed down by the robust rounds; the finishing pass is plain least squares over
// the inliers, so the answer is the normal equations' own (and without it, it is not).
TEST(RobustFit, TheFinishingPassIsPlainLeastSquaresOverTheInliers) {
    std::vector<Point> points = line_points(20);
    points.push_back({5.0, 2.0 + 0.5 * 5.0 + 0.4});
    const LineNormalEquations e = normal_equations_of(points);
    const Eigen::Vector2d least_squares = e.normal.ldlt().solve(e.rhs);
    const RobustFitResult fit = robust_fit(line_problem(points), start_at(0.0, 0.0), {});
    EXPECT_EQ(fit.rejected, 0);
    EXPECT_LT((fit.parameters - least_squares).norm(), 1e-6) << fit.parameters.transpose();
    RobustFitOptions huber_only;
    huber_only.finish_with_least_squares = false;
    const RobustFitResult robust = robust_fit(line_problem(points), start_at(0.0, 0.0), huber_only);
    EXPECT_GT((robust.parameters - least_squares).norm(), 1e-3) << "the Huber answer weighs the 0.4 down";
}

// The Huber estimate of a location has a known answer: nine readings at 0 and one at 5, the
// threshold at 1.5 (the noise floor, 1, as sigma): the outlier pulls with k = 1.5 only, so
// 9 p = 1.5 and p = 1/6 (least squares gives 0.5; weights of k |r| instead of k / |r|, 1.76).
// Nothing rejected, one round, no finishing pass: the Huber answer itself.
TEST(RobustFit, TheHuberEstimateOfALocationIsItsKnownAnswer) {
    const std::vector<double> y{0, 0, 0, 0, 0, 0, 0, 0, 0, 5};
    LeastSquaresProblem problem;
    problem.reading_count = static_cast<int>(y.size());
    for (int i = 0; i < problem.reading_count; ++i) problem.reading_of_residual.push_back(i);
    problem.evaluate = [y](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
        const auto n = static_cast<Eigen::Index>(y.size());
        r = Eigen::VectorXd::Constant(n, p[0]) - Eigen::Map<const Eigen::VectorXd>(y.data(), n);
        if (j) *j = Jacobian::Ones(n, 1);
    };
    RobustFitOptions huber;
    huber.reject_sigmas = std::numeric_limits<double>::infinity();
    huber.sigma_floor = 1.0;
    huber.max_rounds = 1;
    huber.finish_with_least_squares = false;
    const RobustFitResult fit = robust_fit(problem, Eigen::VectorXd::Zero(1), huber);
    EXPECT_EQ(fit.rejected, 0);
    EXPECT_NEAR(fit.parameters[0], 1.0 / 6.0, 1e-4);  // the stopping test's precision on this flat a cost
}

// The RMS is over the rows kept, however few: one reading whose residual cannot reach zero,
// (p - 3)^2 + 2, ends at p = 3 with an RMS of exactly that residual, 2.
TEST(RobustFit, TheRmsOfASingleKeptResidualIsThatResidual) {
    LeastSquaresProblem problem;
    problem.reading_count = 1;
    problem.reading_of_residual = {0};
    problem.evaluate = [](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
        r = Eigen::VectorXd::Constant(1, (p[0] - 3.0) * (p[0] - 3.0) + 2.0);
        if (j) *j = Jacobian::Constant(1, 1, 2.0 * (p[0] - 3.0));
    };
    const RobustFitResult fit = robust_fit(problem, Eigen::VectorXd::Constant(1, 2.0), RobustFitOptions{});
    ASSERT_EQ(fit.rejected, 0);
    EXPECT_NEAR(fit.parameters[0], 3.0, 1e-3);
    EXPECT_NEAR(fit.rms, 2.0, 1e-6);
}

// The Huber cost itself: r^2 / 2 within the threshold, k |r| - k^2 / 2 beyond it, so it is
// continuous at k (the steps are judged by it: a jump there would accept or refuse a step for
// a residual crossing k); rejected readings add nothing.
TEST(HuberCost, IsHalfTheSquareWithinTheThresholdAndLinearAndContinuousBeyond) {
    const std::vector<int> reading_of{0, 1, 2};
    const std::vector<bool> all{true, true, true};
    const double k = 1.5;
    const auto cost_of = [&](double r) {
        return robust_detail::huber_cost(Eigen::Vector3d(r, 0.0, 0.0), reading_of, all, k);
    };
    EXPECT_EQ(cost_of(1.0), 0.5);
    EXPECT_EQ(cost_of(-4.0), 1.5 * 4.0 - 0.5 * 1.5 * 1.5);
    EXPECT_NEAR(cost_of(std::nextafter(k, 2.0)), cost_of(k), 1e-12) << "continuous at k";
    EXPECT_EQ(robust_detail::huber_cost(Eigen::Vector3d(1.0, 4.0, -2.0), reading_of, {true, false, true}, k),
              0.5 + (1.5 * 2.0 - 0.5 * 1.5 * 1.5))
        << "the rejected 4 adds nothing";
}

// The rounds stop once the selection repeats: with no reading to reject, round 1 selects what
// round 0 did and the loop ends there, so allowing more rounds changes nothing, bit for bit.
// (Another Huber round would move the answer: each round's threshold comes from the sigma of
// the round before, and the 0.4 reading lies beyond it.)
TEST(RobustFit, TheRoundsStopOnceTheSelectionRepeats) {
    std::vector<Point> points = line_points(20);
    points.push_back({5.0, 2.0 + 0.5 * 5.0 + 0.4});
    RobustFitOptions two_rounds;
    two_rounds.finish_with_least_squares = false;
    two_rounds.max_rounds = 2;
    RobustFitOptions many_rounds = two_rounds;
    many_rounds.max_rounds = 6;
    const RobustFitResult two = robust_fit(line_problem(points), start_at(0.0, 0.0), two_rounds);
    const RobustFitResult many = robust_fit(line_problem(points), start_at(0.0, 0.0), many_rounds);
    EXPECT_EQ(two.rejected, 0);
    EXPECT_EQ(two.parameters, many.parameters);
    EXPECT_EQ(two.sigma, many.sigma);
}

// The rejection limit holds at its value: a reading whose residual is exactly reject_sigmas
// sigma is kept, one a hair beyond is rejected. Twelve points on the line (residual 0, so sigma
// is the floor, 0.25, and the limit 5 x 0.25 = 1.25) and one reading whose residual no
// parameter moves (a constant row), at 1.25 or just beyond.
TEST(RobustFit, AResidualExactlyAtTheRejectionLimitIsKept) {
    const auto fit_with_constant_row = [](double constant) {
        const std::vector<Point> points = line_points(12, 0.0);
        LeastSquaresProblem problem = line_problem(points);
        problem.reading_count += 1;
        problem.reading_of_residual.push_back(12);
        const auto line = problem.evaluate;
        problem.evaluate = [line, constant](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
            line(p, r, j);
            r.conservativeResize(r.size() + 1);
            r[r.size() - 1] = constant;
            if (j) {
                j->conservativeResize(j->rows() + 1, Eigen::NoChange);
                j->row(j->rows() - 1).setZero();
            }
        };
        RobustFitOptions options;
        options.sigma_floor = 0.25;
        return robust_fit(problem, start_at(0.0, 0.0), options);
    };
    const RobustFitResult at_limit = fit_with_constant_row(1.25);
    EXPECT_EQ(at_limit.sigma, 0.25);
    EXPECT_EQ(at_limit.rejected, 0);
    EXPECT_TRUE(at_limit.inlier[12]);
    const RobustFitResult beyond = fit_with_constant_row(std::nextafter(1.25, 2.0));
    EXPECT_EQ(beyond.rejected, 1);
    EXPECT_FALSE(beyond.inlier[12]);
}

TEST(RobustFit, TheResidualScaleIsNeverBelowItsFloor) {
    RobustFitOptions options;
    options.sigma_floor = 0.25;
    const RobustFitResult exact = robust_fit(line_problem(line_points(12, 0.0)), start_at(1.0, 1.0), options);
    EXPECT_NEAR(exact.parameters[0], 2.0, 1e-6);
    EXPECT_EQ(exact.sigma, 0.25);
    // No reading at all: nothing to take a median of, the floor alone, the start kept.
    const RobustFitResult empty = robust_fit(line_problem({}), start_at(3.0, -1.0), options);
    EXPECT_EQ(empty.sigma, 0.25);
    EXPECT_EQ(empty.rms, 0.0);
    EXPECT_EQ(empty.rejected, 0);
    EXPECT_EQ(empty.parameters, start_at(3.0, -1.0));
}

// Rosenbrock's valley as residuals (10 (y - x^2), 1 - x) from (-1.2, 1), the classic test of a
// damping that must rise to get round the bend and fall again to run down the valley: one
// round of plain Levenberg-Marquardt reaches the minimum (1, 1) within its 100 steps.
TEST(RobustFit, LevenbergMarquardtRunsDownRosenbrocksValley) {
    LeastSquaresProblem problem;
    problem.reading_count = 2;
    problem.reading_of_residual = {0, 1};
    problem.evaluate = [](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
        r.resize(2);
        r << 10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0];
        if (j) {
            j->resize(2, 2);
            *j << -20.0 * p[0], 10.0, -1.0, 0.0;
        }
    };
    RobustFitOptions plain;
    plain.huber_sigmas = std::numeric_limits<double>::infinity();
    plain.reject_sigmas = std::numeric_limits<double>::infinity();
    plain.max_rounds = 1;
    plain.finish_with_least_squares = false;
    const RobustFitResult fit = robust_fit(problem, start_at(-1.2, 1.0), plain);
    EXPECT_TRUE(fit.converged);
    EXPECT_LT((fit.parameters - Eigen::Vector2d(1.0, 1.0)).norm(), 1e-6) << fit.parameters.transpose();
}

TEST(ScaledConditionNumber, IsTheEigenvalueRatioOnceTheDiagonalIsOne) {
    Eigen::MatrixXd diagonal = Eigen::Vector2d(400.0, 1.0).asDiagonal();
    EXPECT_NEAR(scaled_condition_number(diagonal), 1.0, 1e-12);  // units alone are no conditioning
    Eigen::MatrixXd coupled(2, 2);
    coupled << 4.0, 1.0, 1.0, 1.0;  // scaled: [1 0.5; 0.5 1], eigenvalues 1.5 and 0.5
    EXPECT_NEAR(scaled_condition_number(coupled), 3.0, 1e-12);
    Eigen::MatrixXd singular(2, 2);
    singular << 1.0, 1.0, 1.0, 1.0;
    EXPECT_EQ(scaled_condition_number(singular), std::numeric_limits<double>::infinity());
    // A singular matrix whose smallest eigenvalue rounds to -0 or a hair either side of it (five
    // parameters alike): a huge condition number, never a negative one that passes any limit.
    EXPECT_GE(scaled_condition_number(Eigen::MatrixXd::Ones(5, 5)), 1e15);
    Eigen::MatrixXd no_diagonal = Eigen::MatrixXd::Zero(2, 2);
    EXPECT_EQ(scaled_condition_number(no_diagonal), std::numeric_limits<double>::infinity());
}

}  // namespace
