#include "magcald/core/robust_least_squares.hpp"

#include "magcald/core/dense_solvers.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace magcald {
namespace {

constexpr double kMadToSigma = 1.4826;  // median |r| of a normal distribution is 0.6745 sigma

// Per-residual weights: 0 for rejected readings, 1 inside the Huber threshold, k/|r| beyond.
Eigen::VectorXd huber_weights(const Eigen::VectorXd& r, const std::vector<int>& reading_of,
                              const std::vector<bool>& inlier, double k) {
    Eigen::VectorXd w(r.size());
    for (Eigen::Index j = 0; j < r.size(); ++j) {
        const double a = std::abs(r[j]);
        w[j] = !inlier[static_cast<std::size_t>(reading_of[static_cast<std::size_t>(j)])] ? 0.0 : a <= k ? 1.0 : k / a;
    }
    return w;
}

struct LmOutcome {
    Eigen::VectorXd parameters;
    bool converged = false;
};

// Levenberg-Marquardt on the Huber cost by iteratively reweighted least squares: each step
// solves (J^T W J + lambda diag(J^T W J)) delta = -J^T W r with the weights of the current
// residuals; a step that does not lower the cost is retried with more damping.
// Buffers kept across iterations and rounds: fresh large allocations each step cost more in
// page faults than the arithmetic.
struct Workspace {
    Eigen::VectorXd r, r_trial;
    Jacobian j, wj;
};

LmOutcome levenberg_marquardt(const LeastSquaresProblem& problem, Eigen::VectorXd p, const std::vector<bool>& inlier,
                              double k, int max_iterations, Workspace& work) {
    const auto& reading_of = problem.reading_of_residual;
    Eigen::VectorXd &r = work.r, &r_trial = work.r_trial;
    Jacobian &j = work.j, &wj = work.wj;
    problem.evaluate(p, r, &j);
    double cost = robust_detail::huber_cost(r, reading_of, inlier, k);
    double lambda = 1e-3;
    for (int iteration = 0; iteration < max_iterations; ++iteration) {
        const Eigen::VectorXd w = huber_weights(r, reading_of, inlier, k);
        // J^T W J as a symmetric rank update of sqrt(W) J: half the work of a general product.
        wj = j.array().colwise() * w.array().sqrt();
        Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(j.cols(), j.cols());
        normal.selfadjointView<Eigen::Lower>().rankUpdate(wj.transpose());
        normal = normal.selfadjointView<Eigen::Lower>();
        const Eigen::VectorXd gradient = j.transpose() * w.cwiseProduct(r);
        const Eigen::VectorXd diagonal = normal.diagonal().cwiseMax(1e-12 * std::max(normal.diagonal().maxCoeff(), 1e-300));
        bool stepped = false;
        while (lambda < 1e12) {
            Eigen::MatrixXd damped = normal;
            damped.diagonal() += lambda * diagonal;
            const Eigen::VectorXd delta = -dense::symmetric_solve(damped, gradient);
            // At the minimum no step can gain more than rounding: stop instead of damping on.
            const double predicted_gain = -gradient.dot(delta) - 0.5 * delta.dot(normal * delta);
            if (!(predicted_gain > 1e-10 * cost)) return {p, true};
            const Eigen::VectorXd trial = p + delta;
            problem.evaluate(trial, r_trial, nullptr);
            const double trial_cost = robust_detail::huber_cost(r_trial, reading_of, inlier, k);
            if (trial_cost <= cost) {
                const bool small_step = delta.norm() <= 1e-10 * (p.norm() + 1e-10);
                const bool small_gain = cost - trial_cost <= 1e-10 * cost;
                p = trial;
                cost = trial_cost;
                lambda = std::max(lambda / 3.0, 1e-12);
                if (small_step || small_gain) return {p, true};
                stepped = true;
                break;
            }
            lambda *= 4.0;
        }
        if (!stepped) return {p, true};  // no descent left at any damping: a minimum
        problem.evaluate(p, r, &j);
    }
    return {p, false};
}

double median_abs_of_inliers(const Eigen::VectorXd& r, const std::vector<int>& reading_of,
                             const std::vector<bool>& inlier) {
    std::vector<double> a;
    a.reserve(static_cast<std::size_t>(r.size()));
    for (Eigen::Index j = 0; j < r.size(); ++j)
        if (inlier[static_cast<std::size_t>(reading_of[static_cast<std::size_t>(j)])]) a.push_back(std::abs(r[j]));
    if (a.empty()) return 0.0;
    const auto middle = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
    std::nth_element(a.begin(), middle, a.end());
    return *middle;
}

std::vector<bool> select_inliers(const Eigen::VectorXd& r, const std::vector<int>& reading_of, int reading_count,
                                 double limit) {
    std::vector<bool> inlier(static_cast<std::size_t>(reading_count), true);
    for (Eigen::Index j = 0; j < r.size(); ++j)
        if (!(std::abs(r[j]) <= limit)) inlier[static_cast<std::size_t>(reading_of[static_cast<std::size_t>(j)])] = false;
    return inlier;
}

}  // namespace

double robust_detail::huber_cost(const Eigen::VectorXd& r, const std::vector<int>& reading_of,
                                 const std::vector<bool>& inlier, double k) {
    double cost = 0.0;
    for (Eigen::Index j = 0; j < r.size(); ++j) {
        if (!inlier[static_cast<std::size_t>(reading_of[static_cast<std::size_t>(j)])]) continue;
        const double a = std::abs(r[j]);
        cost += a <= k ? 0.5 * a * a : k * a - 0.5 * k * k;
    }
    return std::isfinite(cost) ? cost : std::numeric_limits<double>::infinity();
}

RobustFitResult robust_fit(const LeastSquaresProblem& problem, const Eigen::VectorXd& start,
                           const RobustFitOptions& options) {
    const auto& reading_of = problem.reading_of_residual;
    RobustFitResult result;
    result.parameters = start;
    result.inlier.assign(static_cast<std::size_t>(problem.reading_count), true);
    Workspace work;
    Eigen::VectorXd r;
    problem.evaluate(start, r, nullptr);
    double sigma = std::max(options.sigma_floor, kMadToSigma * median_abs_of_inliers(r, reading_of, result.inlier));
    for (int round = 0; round < options.max_rounds; ++round) {
        const LmOutcome lm = levenberg_marquardt(problem, result.parameters, result.inlier,
                                                 options.huber_sigmas * sigma, options.max_iterations, work);
        result.parameters = lm.parameters;
        result.converged = lm.converged;
        problem.evaluate(result.parameters, r, nullptr);
        sigma = std::max(options.sigma_floor, kMadToSigma * median_abs_of_inliers(r, reading_of, result.inlier));
        std::vector<bool> next = select_inliers(r, reading_of, problem.reading_count, options.reject_sigmas * sigma);
        if (next == result.inlier && round > 0) break;
        result.inlier = std::move(next);
    }
    if (options.finish_with_least_squares) {
        const LmOutcome lm = levenberg_marquardt(problem, result.parameters, result.inlier,
                                                 std::numeric_limits<double>::infinity(), options.max_iterations, work);
        result.parameters = lm.parameters;
        result.converged = lm.converged;
    }
    Jacobian& j = work.j;
    problem.evaluate(result.parameters, r, &j);
    result.sigma = std::max(options.sigma_floor, kMadToSigma * median_abs_of_inliers(r, reading_of, result.inlier));
    Eigen::VectorXd keep = Eigen::VectorXd::Zero(r.size());  // a row left unset counts as rejected, not as garbage
    for (Eigen::Index i = 0; i < r.size(); ++i)
        keep[i] = result.inlier[static_cast<std::size_t>(reading_of[static_cast<std::size_t>(i)])] ? 1.0 : 0.0;
    work.wj = j.array().colwise() * keep.array();
    result.normal = Eigen::MatrixXd::Zero(j.cols(), j.cols());
    result.normal.selfadjointView<Eigen::Lower>().rankUpdate(work.wj.transpose());
    result.normal = result.normal.selfadjointView<Eigen::Lower>();
    const double used = keep.sum();
    result.rms = used > 0.0 ? std::sqrt(r.cwiseProduct(keep).squaredNorm() / used) : 0.0;
    result.rejected = static_cast<int>(std::count(result.inlier.begin(), result.inlier.end(), false));
    return result;
}

double scaled_condition_number(const Eigen::MatrixXd& normal) {
    const Eigen::VectorXd d = normal.diagonal();
    if (!((d.array() > 0.0).all()) || !normal.allFinite()) return std::numeric_limits<double>::infinity();
    const Eigen::VectorXd s = d.cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd scaled = s.asDiagonal() * normal * s.asDiagonal();
    const Eigen::VectorXd values = dense::symmetric_eigenvalues(scaled);
    const double smallest = values[0], largest = values[values.size() - 1];
    return smallest > 0.0 ? largest / smallest : std::numeric_limits<double>::infinity();
}

}  // namespace magcald
