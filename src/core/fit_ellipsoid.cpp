#include "magcald/core/fit_ellipsoid.hpp"

#include "magcald/core/dense_solvers.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/robust_least_squares.hpp"
#include "magcald/core/sphere_coverage.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <cmath>

#include <fmt/format.h>

namespace magcald {
namespace {

using ellipsoid_detail::Quadric;

Eigen::Matrix3d symmetric_power(const Eigen::Matrix3d& s, double power) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(s);
    return eigen.eigenvectors() * eigen.eigenvalues().array().pow(power).matrix().asDiagonal() *
           eigen.eigenvectors().transpose();
}

// Points centred on their mean and scaled to unit RMS radius, so the quadric's normal
// equations are well conditioned whatever the unit.
struct Normalised {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double scale = 1.0;
    std::vector<Eigen::Vector3d> points;
};

Normalised normalise(const std::vector<Eigen::Vector3d>& points) {
    Normalised n;
    for (const auto& p : points) n.mean += p;
    n.mean /= static_cast<double>(points.size());
    double sum_sq = 0.0;
    for (const auto& p : points) sum_sq += (p - n.mean).squaredNorm();
    n.scale = std::sqrt(sum_sq / points.size());
    for (const auto& p : points) n.points.push_back((p - n.mean) / n.scale);
    return n;
}

// Kasa's sphere: |q|^2 = 2 c.q + t is linear in (c, t); radius^2 = t + |c|^2.
Quadric algebraic_sphere(const Normalised& n) {
    Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
    Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
    for (const auto& q : n.points) {
        Eigen::Vector4d x;
        x << 2.0 * q, 1.0;
        normal += x * x.transpose();
        rhs += x * q.squaredNorm();
    }
    const Eigen::Vector4d s = normal.ldlt().solve(rhs);
    const double radius_sq = std::max(s[3] + s.head<3>().squaredNorm(), 1e-12);
    return {s.head<3>(), Eigen::Matrix3d::Identity() / radius_sq};
}

// The general quadric v(q).p = 0 with v = (x^2, y^2, z^2, 2xy, 2xz, 2yz, 2x, 2y, 2z, 1) and
// |p| = 1, p the smallest eigenvector of sum v v^T; centre -Q^-1 g, shape Q / (c^T Q c - d).
// Falls back to a sphere when the quadric is not an ellipsoid (too little of it seen).
Quadric algebraic_start_normalised(const Normalised& n) {
    Eigen::Matrix<double, 10, 10> scatter = Eigen::Matrix<double, 10, 10>::Zero();
    for (const auto& q : n.points) {
        Eigen::Matrix<double, 10, 1> v;
        v << q.x() * q.x(), q.y() * q.y(), q.z() * q.z(), 2 * q.x() * q.y(), 2 * q.x() * q.z(), 2 * q.y() * q.z(),
            2 * q.x(), 2 * q.y(), 2 * q.z(), 1.0;
        scatter.noalias() += v * v.transpose();
    }
    const Eigen::Matrix<double, 10, 1> p = dense::symmetric_eigen(scatter).vectors.col(0);
    Eigen::Matrix3d q;
    q << p[0], p[3], p[4], p[3], p[1], p[5], p[4], p[5], p[2];
    const Eigen::Vector3d centre = -q.ldlt().solve(p.segment<3>(6));
    const double level = centre.dot(q * centre) - p[9];
    const Eigen::Matrix3d shape = q / level;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> shape_eigen(shape);
    if (!shape.allFinite() || !centre.allFinite() || !(shape_eigen.eigenvalues()[0] > 0.0)) return algebraic_sphere(n);
    return {centre, shape};
}

}  // namespace

Eigen::Matrix3d ellipsoid_detail::symmetric_from(const Eigen::VectorXd& p) {
    Eigen::Matrix3d m;
    m << p[3], p[6], p[7], p[6], p[4], p[8], p[7], p[8], p[5];
    return m;
}

Eigen::VectorXd ellipsoid_detail::parameters_from(const Eigen::Vector3d& offset, const Eigen::Matrix3d& m) {
    Eigen::VectorXd p(9);
    p << offset, m(0, 0), m(1, 1), m(2, 2), m(0, 1), m(0, 2), m(1, 2);
    return p;
}

// e_i = |M d_i| - R with d_i = r_i - o; with u = M d / |M d|: de/do = -M u (M symmetric),
// de/dm_jj = u_j d_j, de/dm_jk = u_j d_k + u_k d_j.
LeastSquaresProblem ellipsoid_detail::field_strength_problem(const std::vector<Eigen::Vector3d>& points,
                                                             double radius) {
    LeastSquaresProblem problem;
    problem.reading_count = static_cast<int>(points.size());
    problem.reading_of_residual.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) problem.reading_of_residual[i] = static_cast<int>(i);
    problem.evaluate = [&points, radius](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
        const Eigen::Vector3d o = p.head<3>();
        const Eigen::Matrix3d m = ellipsoid_detail::symmetric_from(p);
        const auto n = static_cast<Eigen::Index>(points.size());
        r.resize(n);
        if (j) j->resize(n, 9);
        for (Eigen::Index i = 0; i < n; ++i) {
            const Eigen::Vector3d d = points[static_cast<std::size_t>(i)] - o;
            const Eigen::Vector3d c = m * d;
            const double length = c.norm();
            r[i] = length - radius;
            if (!j) continue;
            const Eigen::Vector3d u = length > 0.0 ? Eigen::Vector3d(c / length) : Eigen::Vector3d::Zero();
            j->row(i).head<3>() = -(m * u).transpose();
            j->row(i).tail<6>() << u[0] * d[0], u[1] * d[1], u[2] * d[2], u[0] * d[1] + u[1] * d[0],
                u[0] * d[2] + u[2] * d[0], u[1] * d[2] + u[2] * d[1];
        }
    };
    return problem;
}

namespace {

using ellipsoid_detail::parameters_from;
using ellipsoid_detail::symmetric_from;

// Thickness: the raw readings' thinnest spread against their widest. Readings from a turn
// about one axis lie in a plane (a circle through A), whatever the sensor's errors.
void check_not_planar(const std::vector<Eigen::Vector3d>& points) {
    const Normalised n = normalise(points);
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const auto& q : n.points) scatter += q * q.transpose();
    const Eigen::Vector3d values = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();
    const double thickness = 100.0 * std::sqrt(std::max(values[0], 0.0) / values[2]);
    if (thickness < kMinThicknessPercent)
        throw FitError(fmt::format("the readings lie in one plane (thickness {:.3g} % of their width, need at least {:.3g} %): "
                                   "the sensor was turned about one axis only; turn it through all directions, "
                                   "or use the face methods",
                                   thickness, kMinThicknessPercent));
}

double spread_percent_of(const EllipsoidShape& s, const std::vector<Eigen::Vector3d>& points) {
    double sum = 0.0, sum_sq = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!s.inlier[i]) continue;
        const double f = (s.matrix * (points[i] - s.offset_ut)).norm();
        sum += f;
        sum_sq += f * f;
        ++n;
    }
    const double mean = sum / n;
    return 100.0 * std::sqrt(std::max(sum_sq / n - mean * mean, 0.0)) / mean;
}

// The limits that say whether the readings pin the ellipsoid's shape (its conditioning, and
// how well the readings lie on it), whatever part of the sphere they cover.
void check_shape_pinned(const EllipsoidShape& s, double spread_percent) {
    const Eigen::Vector3d axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(s.matrix).eigenvalues();
    const double shape_condition = axes[2] / axes[0];
    if (!(shape_condition <= kMaxShapeCondition) || !(s.condition <= kMaxEllipsoidCondition))
        throw FitError(fmt::format("the ellipsoid is ill-conditioned (soft-iron axes {:.3g} : 1, need at most {:.3g}; "
                                   "normal-matrix condition {:.3g}, need at most {:.3g}): the readings do not pin "
                                   "its shape; turn the sensor through all directions",
                                   shape_condition, kMaxShapeCondition, s.condition, kMaxEllipsoidCondition));
    if (!(spread_percent <= kMaxEllipsoidSpreadPercent))
        throw FitError(fmt::format("the readings do not lie on an ellipsoid (field-strength spread {:.3g} % after the "
                                   "fit, need at most {:.3g} %): the field changed while recording (iron moved "
                                   "nearby, a magnet, a motor) or the sensor is faulty",
                                   spread_percent, kMaxEllipsoidSpreadPercent));
}

void check_coverage(const EllipsoidShape& s) {
    if (s.coverage_percent < kMinCoveragePercent)
        throw FitError(fmt::format("the readings cover only {:.0f} % of the direction sphere (need at least {:.0f} %): "
                                   "part of the sphere holds no readings, so the ellipsoid is not pinned there; turn "
                                   "the sensor through all directions, upside down too",
                                   s.coverage_percent, kMinCoveragePercent));
}


double counts_to_ut(const FitOptions& options) {
    if (!(options.gain_lsb_per_gauss > 0.0) || !std::isfinite(options.gain_lsb_per_gauss))
        throw FitError(fmt::format("gain {} LSB/gauss is not a positive number", options.gain_lsb_per_gauss));
    return 100.0 / options.gain_lsb_per_gauss;
}

// The scale: |corrected| averages the expected field, or the readings' own mean |r - o|.
double target_field(const EllipsoidShape& s, const std::vector<Eigen::Vector3d>& points, const FitOptions& options) {
    if (options.expected_field_ut) {
        if (!(*options.expected_field_ut > 0.0) || !std::isfinite(*options.expected_field_ut))
            throw FitError(fmt::format("expected field {} uT is not a positive number", *options.expected_field_ut));
        return *options.expected_field_ut;
    }
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!s.inlier[i]) continue;
        sum += (points[i] - s.offset_ut).norm();
        ++n;
    }
    return sum / n;
}

}  // namespace

ellipsoid_detail::Quadric ellipsoid_detail::algebraic_start(const std::vector<Eigen::Vector3d>& points) {
    const Normalised n = normalise(points);
    const Quadric start = algebraic_start_normalised(n);
    return {n.mean + n.scale * start.centre, start.shape / (n.scale * n.scale)};  // back to the readings' units
}

EllipsoidShape estimate_ellipsoid_shape(const std::vector<Eigen::Vector3d>& points, double noise_floor_ut,
                                        const FitOptions& options) {
    if (static_cast<int>(points.size()) < kMinEllipsoidReadings)
        throw FitError(fmt::format("{} free-rotation readings are too few for an ellipsoid fit (need at least {}, "
                                   "better several hundred over all directions)",
                                   points.size(), kMinEllipsoidReadings));
    check_not_planar(points);
    const Quadric start = ellipsoid_detail::algebraic_start(points);
    // det M = 1 keeps |M d| near the readings' own radius R.
    const double radius = std::pow(start.shape.determinant(), -1.0 / 6.0);
    const Eigen::Matrix3d m0 = symmetric_power(start.shape, 0.5) * radius;
    const LeastSquaresProblem problem = ellipsoid_detail::field_strength_problem(points, radius);
    RobustFitOptions robust;
    robust.sigma_floor = std::max(noise_floor_ut, 1e-9 * radius);
    const RobustFitResult fit = robust_fit(problem, parameters_from(start.centre, m0), robust);

    EllipsoidShape s;
    s.offset_ut = fit.parameters.head<3>();
    s.matrix = symmetric_from(fit.parameters);
    s.inlier = fit.inlier;
    s.rejected = fit.rejected;
    s.condition = scaled_condition_number(fit.normal);
    if (!s.matrix.allFinite() || !s.offset_ut.allFinite() || !(s.matrix.determinant() > 0.0))
        throw FitError("the ellipsoid fit did not converge (the readings do not outline an ellipsoid); turn the "
                       "sensor slowly through all directions, away from iron");
    s.field_ut = target_field(s, points, options);
    double mean_length = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i)
        if (s.inlier[i]) mean_length += (s.matrix * (points[i] - s.offset_ut)).norm();
    const double scale = s.field_ut / (mean_length / static_cast<double>(points.size() - s.rejected));
    s.matrix *= scale;
    s.sigma_ut = fit.sigma * scale;
    std::vector<Eigen::Vector3d> directions;
    for (std::size_t i = 0; i < points.size(); ++i)
        if (s.inlier[i]) directions.push_back(s.matrix * (points[i] - s.offset_ut));
    s.coverage_percent = 100.0 * sphere_coverage(directions);
    s.spread_percent = spread_percent_of(s, points);
    return s;
}

void check_ellipsoid_shape(const EllipsoidShape& shape) {
    check_ellipsoid_coverage(shape);
    check_ellipsoid_shape_pinned(shape);
}

void check_ellipsoid_shape_pinned(const EllipsoidShape& shape) { check_shape_pinned(shape, shape.spread_percent); }

void check_ellipsoid_coverage(const EllipsoidShape& shape) { check_coverage(shape); }

EllipsoidShape fit_ellipsoid_shape(const std::vector<Eigen::Vector3d>& points, double noise_floor_ut,
                                   const FitOptions& options) {
    EllipsoidShape shape = estimate_ellipsoid_shape(points, noise_floor_ut, options);
    check_ellipsoid_shape(shape);
    return shape;
}

FreeRows free_rows_of(const Samples& samples, double gain_lsb_per_gauss) {
    FreeRows free;
    for (const Sample& s : samples) {
        if (s.face) continue;
        free.rows.push_back(s);
        free.points_ut.push_back(counts_to_microtesla(s.raw, gain_lsb_per_gauss));
    }
    return free;
}

ShapeInliers set_shape_quality(Calibration& cal, const EllipsoidShape& shape, const FreeRows& free) {
    ShapeInliers inliers;
    for (std::size_t i = 0; i < free.rows.size(); ++i) {
        if (!shape.inlier[i]) continue;
        inliers.rows.push_back(free.rows[i]);
        inliers.corrected_ut.push_back(cal.matrix * (free.points_ut[i] - cal.offset_ut));
    }
    // Its coverage is the shape's: the same inlier rows corrected by the same matrix and offset.
    cal.quality = evaluate_quality(cal, inliers.rows);
    cal.quality.noise_ut = shape.sigma_ut;
    cal.quality.rejected_count = shape.rejected;
    return inliers;
}

double ellipsoid_noise_floor_ut(const FitOptions& options) { return kQuantisationNoiseCounts * counts_to_ut(options); }

Calibration fit_ellipsoid(const Samples& samples, const FitOptions& options) {
    check_fit_samples(samples, options.gain_lsb_per_gauss);
    const FreeRows free = free_rows_of(samples, options.gain_lsb_per_gauss);
    return ellipsoid_calibration(fit_ellipsoid_shape(free.points_ut, ellipsoid_noise_floor_ut(options), options), free,
                                 options);
}

Calibration ellipsoid_calibration(const EllipsoidShape& shape, const FreeRows& free, const FitOptions& options) {
    Calibration cal;
    cal.method = CalibrationMethod::Ellipsoid;
    cal.matrix = shape.matrix;
    cal.offset_ut = shape.offset_ut;
    cal.gain_lsb_per_gauss = options.gain_lsb_per_gauss;
    const ShapeInliers inliers = set_shape_quality(cal, shape, free);
    const double inclination = options.expected_inclination_deg.value_or(kAssumedInclinationDeg) * kDegToRad;
    cal.quality.expected_heading_error_deg =
        expected_heading_error_deg(inliers.corrected_ut, shape.sigma_ut, shape.field_ut * std::cos(inclination),
                                   -shape.field_ut * std::sin(inclination));
    finish_heading_error_estimate(cal, inliers.rows, options.expected_inclination_deg);
    return cal;
}

}  // namespace magcald
