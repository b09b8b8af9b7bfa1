// Levenberg-Marquardt under a Huber loss, inside an outer loop that rejects outliers: the
// solver the ellipsoid and hybrid fits share. Pure math.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

namespace magcald {

// Row-major: a problem fills its Jacobian one residual (row) at a time.
using Jacobian = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A least-squares problem whose residuals belong to readings (a reading may give several:
// the hybrid's face rows give a field-strength and a vertical-component residual). A reading
// is rejected or kept as a whole. The parameters are as many as the start given to robust_fit.
struct LeastSquaresProblem {
    int reading_count = 0;
    std::vector<int> reading_of_residual;
    // Fills the residuals (size reading_of_residual.size()) at `parameters`, and the Jacobian
    // (residuals x parameters) when `jacobian` is not null.
    std::function<void(const Eigen::VectorXd& parameters, Eigen::VectorXd& residuals, Jacobian* jacobian)>
        evaluate;
};

struct RobustFitOptions {
    double huber_sigmas = 1.5;   // residuals beyond this many sigma count linearly, not squared
    double reject_sigmas = 5.0;  // a reading with a residual beyond this many sigma is rejected
    double sigma_floor = 0.0;    // the noise is never taken as smaller (rounding to counts)
    int max_iterations = 100;    // Levenberg-Marquardt steps per round
    int max_rounds = 6;          // rounds of fit, re-estimate sigma, re-select inliers
    // Then plain least squares over the inliers: with the outliers gone the Gaussian
    // maximum-likelihood fit (for the field-strength residual: the smallest spread).
    bool finish_with_least_squares = true;
};

struct RobustFitResult {
    Eigen::VectorXd parameters;
    std::vector<bool> inlier;    // per reading
    int rejected = 0;
    double sigma = 0.0;          // robust residual scale over the inliers: 1.4826 * median |r|
    double rms = 0.0;            // RMS residual over the inliers
    Eigen::MatrixXd normal;      // J^T J over the inliers at the solution (unweighted)
    bool converged = false;
};

// Starts from `start`; sigma is first taken from the residuals there. Each round runs
// Levenberg-Marquardt with the Huber threshold at huber_sigmas * sigma, then re-estimates
// sigma from the inliers and selects again from all readings (a reading rejected early comes
// back if the better fit explains it), until the selection no longer changes; then, if asked,
// one plain least-squares run over the inliers.
RobustFitResult robust_fit(const LeastSquaresProblem& problem, const Eigen::VectorXd& start,
                           const RobustFitOptions& options);

// Of a normal matrix: the ratio of its largest to smallest eigenvalue after scaling it to unit
// diagonal (so parameters in different units compare); infinity when singular.
double scaled_condition_number(const Eigen::MatrixXd& normal);

namespace robust_detail {

// The Huber cost the Levenberg-Marquardt steps are judged by, over the inliers' residuals:
// r^2 / 2 within k, k |r| - k^2 / 2 beyond (continuous at k, so a residual crossing the
// threshold changes the cost smoothly). A non-finite total is +infinity.
double huber_cost(const Eigen::VectorXd& r, const std::vector<int>& reading_of, const std::vector<bool>& inlier,
                  double k);

}  // namespace robust_detail
}  // namespace magcald
