// A least-squares problem's analytic Jacobian checked against central differences: the fits
// converge even on a wrong Jacobian (it only steers the steps), but their normal matrices, and
// the conditioning and expected errors taken from them, are wrong with it.
#pragma once

#include "magcald/core/robust_least_squares.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace magcald::test {

// The largest difference between the analytic Jacobian at `parameters` and central
// differences, relative to the Jacobian's largest entry.
inline double jacobian_error_against_differences(const LeastSquaresProblem& problem, const Eigen::VectorXd& parameters) {
    Eigen::VectorXd residuals, plus, minus;
    Jacobian analytic;
    problem.evaluate(parameters, residuals, &analytic);
    double worst = 0.0;
    for (Eigen::Index k = 0; k < parameters.size(); ++k) {
        const double step = 1e-6 * std::max(1.0, std::abs(parameters[k]));
        Eigen::VectorXd p = parameters;
        p[k] += step;
        problem.evaluate(p, plus, nullptr);
        p[k] -= 2.0 * step;
        problem.evaluate(p, minus, nullptr);
        const Eigen::VectorXd numeric = (plus - minus) / (2.0 * step);
        worst = std::max(worst, (analytic.col(k) - numeric).cwiseAbs().maxCoeff());
    }
    return worst / analytic.cwiseAbs().maxCoeff();
}

}  // namespace magcald::test
