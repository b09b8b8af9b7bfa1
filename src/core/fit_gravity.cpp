#include "magcald/core/fit_gravity.hpp"

#include "magcald/core/dense_solvers.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/robust_least_squares.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace magcald {
namespace {
// Named apart from the other core files' helpers (the core is built as unity units).
namespace gravity_internal {

// A pose whose corrected magnitude is this far from 1 g was not still while it was read (the
// chip's own limits leave under 5 mg: nonlinearity 0.5 %, a mean's noise well under 1 mg).
constexpr double kMaxPoseResidualG = 0.03;
// A pose whose leverage is above this is not judged by the others (they barely predict it).
constexpr double kMaxJudgedLeverage = 0.95;
// The noise of a pose's mean assumed when the poses are too few to show it (100 readings of an
// MPU6050 at 3.3 mg each).
constexpr double kAssumedPoseNoiseG = 0.0003;
// Of the accelerometer fit's scaled normal matrix: beyond this the poses leave it free.
constexpr double kMaxAccelCondition = 1e8;
// Coverage: a pose within these of a side or a corner direction has shown it.
constexpr double kSideWithinDeg = 35.0;
constexpr double kCornerWithinDeg = 30.0;
constexpr int kCornersForComplete = 2;

// The parameters: offset (3), then S's lower triangle row by row (s00, s10, s11, s20, s21, s22),
// or only its diagonal (s00, s11, s22).
struct AccelLayout {
    bool cross_axis = true;
    int size() const { return cross_axis ? 9 : 6; }
    // (row, column) of S for parameter 3 + k.
    std::vector<std::pair<int, int>> entries() const {
        if (cross_axis) return {{0, 0}, {1, 0}, {1, 1}, {2, 0}, {2, 1}, {2, 2}};
        return {{0, 0}, {1, 1}, {2, 2}};
    }
};

Eigen::Matrix3d matrix_of(const Eigen::VectorXd& p, const AccelLayout& layout) {
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    const auto entries = layout.entries();
    for (std::size_t k = 0; k < entries.size(); ++k) s(entries[k].first, entries[k].second) = p[3 + static_cast<Eigen::Index>(k)];
    return s;
}

LeastSquaresProblem magnitude_problem(const std::vector<Eigen::Vector3d>& a, const AccelLayout& layout) {
    LeastSquaresProblem problem;
    problem.reading_count = static_cast<int>(a.size());
    for (int i = 0; i < problem.reading_count; ++i) problem.reading_of_residual.push_back(i);
    const auto entries = layout.entries();
    problem.evaluate = [a, layout, entries](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
        const Eigen::Matrix3d s = matrix_of(p, layout);
        const Eigen::Vector3d o = p.head<3>();
        r.resize(static_cast<Eigen::Index>(a.size()));
        if (j != nullptr) j->resize(static_cast<Eigen::Index>(a.size()), layout.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            const auto row = static_cast<Eigen::Index>(i);
            const Eigen::Vector3d d = a[i] - o;
            const Eigen::Vector3d c = s * d;
            const double length = c.norm();
            r[row] = length - 1.0;
            if (j == nullptr) continue;
            const Eigen::Vector3d u = length > 0.0 ? Eigen::Vector3d(c / length) : Eigen::Vector3d::Zero();
            j->row(row).head<3>() = -(u.transpose() * s);
            for (std::size_t k = 0; k < entries.size(); ++k)
                (*j)(row, 3 + static_cast<Eigen::Index>(k)) = u[entries[k].first] * d[entries[k].second];
        }
    };
    return problem;
}

// The RMS tilt error (degrees) the fit's uncertainty leaves over 26 directions (the cube's
// faces, edges and corners): for a reading at direction u, how far the corrected reading moves
// across u under the parameters' covariance sigma^2 (J^T J)^-1.
double expected_tilt_error_deg(const Eigen::VectorXd& p, const AccelLayout& layout, const Eigen::MatrixXd& normal,
                               double sigma) {
    const Eigen::MatrixXd covariance = sigma * sigma * dense::inverse(normal);
    const Eigen::Matrix3d s = matrix_of(p, layout);
    const Eigen::Matrix3d s_inverse = s.inverse();
    const auto entries = layout.entries();
    double sum = 0.0;
    int count = 0;
    for (int x = -1; x <= 1; ++x)
        for (int y = -1; y <= 1; ++y)
            for (int z = -1; z <= 1; ++z) {
                if (x == 0 && y == 0 && z == 0) continue;
                const Eigen::Vector3d u = Eigen::Vector3d(x, y, z).normalized();
                const Eigen::Vector3d d = s_inverse * u;  // a - o
                Eigen::MatrixXd jc = Eigen::MatrixXd::Zero(3, layout.size());
                jc.leftCols<3>() = -s;
                for (std::size_t k = 0; k < entries.size(); ++k)
                    jc(entries[k].first, 3 + static_cast<Eigen::Index>(k)) = d[entries[k].second];
                const Eigen::Matrix3d moved = jc * covariance * jc.transpose();
                sum += moved.trace() - u.dot(moved * u);
                ++count;
            }
    return std::atan(std::sqrt(std::max(sum / count, 0.0))) * kRadToDeg;
}

std::string side_list(const std::vector<std::string>& names) {
    std::string text;
    for (std::size_t i = 0; i < names.size(); ++i)
        text += fmt::format("{}{}", i == 0 ? "" : (i + 1 == names.size() ? " and " : ", "), names[i]);
    return text;
}

void check_pose_magnitudes(std::span<const Eigen::Vector3d> mean_raw_g) {
    for (std::size_t i = 0; i < mean_raw_g.size(); ++i) {
        const double g = mean_raw_g[i].norm();
        if (!mean_raw_g[i].allFinite() || g < kMinStillAccelG || g > kMaxStillAccelG)
            throw FitError(fmt::format(
                "accelerometer pose {}: the mean reading is {}, not about 1 g ({:.1f}..{:.1f}): the body moved, or "
                "this is not an accelerometer in g",
                i + 1, mean_raw_g[i].allFinite() ? fmt::format("{:.3f} g", g) : std::string("not a number"),
                kMinStillAccelG, kMaxStillAccelG));
    }
}

}  // namespace gravity_internal
}  // namespace

std::vector<StillPose> still_poses_of(const Samples& samples, double gain_lsb_per_gauss) {
    std::vector<StillPose> poses;
    std::map<int, std::size_t> index_of;
    const double to_ut = 100.0 / gain_lsb_per_gauss;
    for (const Sample& s : samples) {
        if (!s.pose || s.face || !s.accel_g || !s.accel_g->allFinite()) continue;
        if (!s.raw.allFinite() || any_saturated(s.raw, gain_lsb_per_gauss)) continue;
        auto [it, added] = index_of.emplace(*s.pose, poses.size());
        if (added) poses.push_back({*s.pose, 0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
        StillPose& pose = poses[it->second];
        pose.mean_raw_ut += s.raw * to_ut;
        pose.mean_raw_g += *s.accel_g;
        ++pose.readings;
    }
    for (StillPose& pose : poses) {
        pose.mean_raw_ut /= pose.readings;
        pose.mean_raw_g /= pose.readings;
    }
    return poses;
}

bool GravityCoverage::complete() const {
    return std::all_of(sides.begin(), sides.end(), [](bool seen) { return seen; }) &&
           corners >= gravity_internal::kCornersForComplete;
}

std::string GravityCoverage::missing_words() const {
    std::vector<std::string> missing;
    for (std::size_t f = 0; f < sides.size(); ++f)
        if (!sides[f]) missing.push_back(fmt::format("{} up", face_name(kAllFaces[f])));
    if (corners < gravity_internal::kCornersForComplete) {
        const int more = gravity_internal::kCornersForComplete - corners;
        missing.push_back(fmt::format("{} corner{} (three sides equally up)", more, more == 1 ? "" : "s"));
    }
    return gravity_internal::side_list(missing);
}

GravityCoverage gravity_coverage(std::span<const Eigen::Vector3d> raw_g) {
    GravityCoverage coverage;
    const double side_cos = std::cos(gravity_internal::kSideWithinDeg * kDegToRad);
    const double corner_cos = std::cos(gravity_internal::kCornerWithinDeg * kDegToRad);
    std::array<bool, 8> corner_seen{};
    for (const Eigen::Vector3d& a : raw_g) {
        if (!a.allFinite() || a.norm() == 0.0) continue;
        const Eigen::Vector3d v = a.normalized();
        for (std::size_t f = 0; f < 6; ++f)
            if (face_sign(kAllFaces[f]) * v[face_axis(kAllFaces[f])] > side_cos) coverage.sides[f] = true;
        for (std::size_t c = 0; c < 8; ++c) {
            const Eigen::Vector3d corner(c & 1 ? -1.0 : 1.0, c & 2 ? -1.0 : 1.0, c & 4 ? -1.0 : 1.0);
            if (v.dot(corner.normalized()) > corner_cos) corner_seen[c] = true;
        }
    }
    coverage.corners = static_cast<int>(std::count(corner_seen.begin(), corner_seen.end(), true));
    return coverage;
}

LeastSquaresProblem gravity_detail::pose_magnitude_problem(std::span<const Eigen::Vector3d> mean_raw_g,
                                                           bool cross_axis) {
    return gravity_internal::magnitude_problem({mean_raw_g.begin(), mean_raw_g.end()},
                                               gravity_internal::AccelLayout{cross_axis});
}

double gravity_detail::expected_tilt_error_deg(const Eigen::VectorXd& p, bool cross_axis, const Eigen::MatrixXd& normal,
                                               double sigma) {
    return gravity_internal::expected_tilt_error_deg(p, gravity_internal::AccelLayout{cross_axis}, normal, sigma);
}

AccelFit fit_accel_poses(std::span<const Eigen::Vector3d> mean_raw_g) {
    using namespace gravity_internal;
    const int n = static_cast<int>(mean_raw_g.size());
    if (n < kMinGravityPoses)
        throw FitError(fmt::format("{} still poses are too few for the accelerometer: at least {} ({} better), each "
                                   "with another side up",
                                   n, kMinGravityPoses, kRecommendedGravityPoses));
    check_pose_magnitudes(mean_raw_g);
    const std::vector<Eigen::Vector3d> a(mean_raw_g.begin(), mean_raw_g.end());
    const AccelLayout layout{n >= kMinPosesForCrossAxis};
    Eigen::VectorXd start = Eigen::VectorXd::Zero(layout.size());
    double mean_g = 0.0;
    for (const auto& v : a) mean_g += v.norm() / n;
    for (std::size_t k = 0; k < layout.entries().size(); ++k)
        if (layout.entries()[k].first == layout.entries()[k].second) start[3 + static_cast<Eigen::Index>(k)] = 1.0 / mean_g;
    RobustFitOptions plain;  // a bad pose is named below, not quietly dropped: no Huber weight, no rejection
    plain.huber_sigmas = std::numeric_limits<double>::infinity();
    plain.reject_sigmas = std::numeric_limits<double>::infinity();
    plain.max_rounds = 1;
    plain.sigma_floor = kAssumedPoseNoiseG;
    const RobustFitResult fit = robust_fit(magnitude_problem(a, layout), start, plain);
    const double condition = scaled_condition_number(fit.normal);
    const GravityCoverage coverage = gravity_coverage(mean_raw_g);
    if (!(condition <= kMaxAccelCondition) || !fit.parameters.allFinite()) {
        const std::string missing = coverage.missing_words();
        throw FitError(fmt::format("the still poses leave the accelerometer's calibration free (their directions do "
                                   "not pin it; normal-matrix condition {:.3g}): {}",
                                   condition,
                                   missing.empty() ? std::string("add poses in other directions")
                                                   : fmt::format("add poses with {}", missing)));
    }
    const Eigen::Matrix3d s = matrix_of(fit.parameters, layout);
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(s);
    const double largest_scale = 1.0 / svd.singularValues().minCoeff();
    const double smallest_scale = 1.0 / svd.singularValues().maxCoeff();
    if (!(s.determinant() > 0.0) || smallest_scale < kMinAccelAxisScale || largest_scale > kMaxAccelAxisScale)
        throw FitError(fmt::format("the accelerometer's fitted axis scales are {:.3f}..{:.3f} g per g, not about 1: "
                                   "the poses were not still, or this is not an accelerometer in g",
                                   smallest_scale, largest_scale));

    AccelFit result;
    result.calibration.matrix = s;
    result.calibration.offset_g = fit.parameters.head<3>();
    const LeastSquaresProblem problem = magnitude_problem(a, layout);
    Eigen::VectorXd residuals;
    Jacobian jacobian;
    problem.evaluate(fit.parameters, residuals, &jacobian);
    result.rms_residual_g = std::sqrt(residuals.squaredNorm() / n);
    // Each pose judged by the fit of the others (its leave-one-out residual r / (1 - h), h its
    // leverage): a pose read while the body moved pulls the fit towards itself, and its own
    // residual alone hides it. A pose the others cannot predict (h near 1) cannot be judged.
    const Eigen::MatrixXd covariance = dense::inverse(fit.normal);
    double worst = -1.0;
    int worst_pose = 0;
    for (int i = 0; i < n; ++i) {
        const double leverage = jacobian.row(i).dot(covariance * jacobian.row(i).transpose());
        if (!(leverage < kMaxJudgedLeverage)) continue;
        const double off = std::abs(residuals[i]) / (1.0 - leverage);
        if (off > worst) {
            worst = off;
            worst_pose = i;
        }
    }
    if (worst > kMaxPoseResidualG)
        throw FitError(fmt::format("accelerometer pose {} reads {:.3f} g off what the other poses' calibration expects "
                                   "(at most {:.3f}): the body moved while it was read; take it again",
                                   worst_pose + 1, worst, kMaxPoseResidualG));
    const double sum_sq = residuals.squaredNorm();
    // The noise from what the parameters leave over; with no pose over, the assumed noise.
    const int spare = n - layout.size();
    const double sigma = spare > 0 ? std::max(std::sqrt(sum_sq / spare), kAssumedPoseNoiseG) : kAssumedPoseNoiseG;
    result.calibration.expected_tilt_error_deg = expected_tilt_error_deg(fit.parameters, layout, fit.normal, sigma);
    return result;
}

Calibration fit_gravity(const Samples& samples, const FitOptions& options) {
    check_fit_samples(samples, options.gain_lsb_per_gauss);
    const double to_ut = 100.0 / options.gain_lsb_per_gauss;
    const std::vector<StillPose> poses = still_poses_of(samples, options.gain_lsb_per_gauss);
    std::vector<Eigen::Vector3d> pose_g(poses.size());
    std::transform(poses.begin(), poses.end(), pose_g.begin(), [](const StillPose& pose) { return pose.mean_raw_g; });
    AccelFit accel;
    try {
        accel = fit_accel_poses(pose_g);
    } catch (const FitError& e) {
        throw FitError(std::string("gravity, accelerometer stage: ") + e.what());
    }

    const FreeRows free = free_rows_of(samples, options.gain_lsb_per_gauss);
    EllipsoidShape shape;
    try {
        shape = fit_ellipsoid_shape(free.points_ut, kQuantisationNoiseCounts * to_ut, options);
    } catch (const FitError& e) {
        throw FitError(std::string("gravity, ellipsoid stage: ") + e.what());
    }

    std::vector<Eigen::Vector3d> fields, forces;
    fields.reserve(poses.size());  // exactly: a read past the last pose is past the allocation (ASan's)
    forces.reserve(poses.size());
    for (const StillPose& pose : poses) {
        fields.push_back(shape.matrix * (pose.mean_raw_ut - shape.offset_ut));
        forces.push_back(apply_accel_calibration(accel.calibration, pose.mean_raw_g));
    }
    AlignmentFit alignment;
    try {
        alignment = fit_alignment(fields, forces);
    } catch (const FitError& e) {
        throw FitError(std::string("gravity, alignment stage: ") + e.what());
    }

    Calibration cal;
    cal.method = CalibrationMethod::Gravity;
    cal.matrix = alignment.accel_to_mag.transpose() * shape.matrix;
    cal.offset_ut = shape.offset_ut;
    cal.gain_lsb_per_gauss = options.gain_lsb_per_gauss;
    cal.accel = accel.calibration;
    const ShapeInliers inliers = set_shape_quality(cal, shape, free);
    double vertical = 0.0;
    for (std::size_t i = 0; i < poses.size(); ++i)
        vertical += (alignment.accel_to_mag.transpose() * fields[i]).dot(forces[i].normalized()) /
                    static_cast<double>(poses.size());
    cal.quality.vertical_field_ut = vertical;
    const Eigen::Vector3d mount = mount_rotation_deg(cal.matrix);
    cal.quality.mount_rotation_deg = {mount.x(), mount.y(), mount.z()};
    // The estimate: the ellipsoid's own (its shape over the free rows), and, as independent
    // errors, the tilt the accelerometer's fit leaves (tan I degrees of heading a degree) and the
    // alignment's uncertainty (the dips' scatter over the square root of the poses, for each of
    // the turn about the vertical, one to one, and the two tilts, tan I each).
    const double horizontal = std::sqrt(std::max(shape.field_ut * shape.field_ut - vertical * vertical, 0.0));
    const double tan_inclination = horizontal > 0.0 ? std::abs(vertical) / horizontal : 0.0;
    const double shape_part = expected_heading_error_deg(inliers.corrected_ut, shape.sigma_ut, horizontal, vertical);
    const double tilt_part = tan_inclination * accel.calibration.expected_tilt_error_deg;
    const double alignment_part = alignment.inclination_scatter_deg / std::sqrt(static_cast<double>(poses.size())) *
                                  std::sqrt(1.0 + tan_inclination * tan_inclination);
    cal.quality.expected_heading_error_deg =
        std::sqrt(shape_part * shape_part + tilt_part * tilt_part + alignment_part * alignment_part);
    finish_heading_error_estimate(cal, inliers.rows, options.expected_inclination_deg);
    return cal;
}

}  // namespace magcald
