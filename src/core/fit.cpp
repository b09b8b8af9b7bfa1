#include "magcald/core/fit.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_gravity.hpp"
#include "magcald/core/fit_hybrid.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/text.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <fmt/format.h>
#include <cmath>
#include <string>

namespace magcald {
namespace {

constexpr const char* kAxisPairNames[3] = {"+x/-x", "+y/-y", "+z/-z"};

Face plus_face(int axis) { return kAllFaces[static_cast<std::size_t>(2 * axis)]; }
Face minus_face(int axis) { return kAllFaces[static_cast<std::size_t>(2 * axis + 1)]; }

CentreOptions centre_options(const FitOptions& options) {
    return CentreOptions{options.gain_lsb_per_gauss, options.assumed_noise_counts, options.min_turn_coverage_deg};
}

// Column k: d_k = Pc(+k) - Pc(-k) = 2 V A e_k.
Eigen::Matrix3d axis_vectors(const FaceCentres& centres) {
    Eigen::Matrix3d d;
    for (int k = 0; k < 3; ++k) d.col(k) = centres[plus_face(k)].centre_ut - centres[minus_face(k)].centre_ut;
    return d;
}

// The vertical field V (signed, uT, raw-space scale) behind the axis vectors. |d_k| = 2|V||A e_k|;
// its sign comes from det[d_1 d_2 d_3] = 8 V^3 det A with det A > 0 (right-handed sensor and
// body), which holds whatever way round the sensor is mounted in the brick.
double vertical_field(const Eigen::Matrix3d& d) {
    const double mean_length = (d.col(0).norm() + d.col(1).norm() + d.col(2).norm()) / 3.0;
    return (d.determinant() < 0.0 ? -1.0 : 1.0) * mean_length / 2.0;
}

// Refuses axis vectors that drown in noise: near the magnetic equator V, and so d_k, vanish.
void check_vertical_field(const Eigen::Matrix3d& d, const FaceCentres& centres) {
    for (int k = 0; k < 3; ++k) {
        const double length = d.col(k).norm();
        const double sigma = std::hypot(centres.centre_sigma_ut(plus_face(k)), centres.centre_sigma_ut(minus_face(k)));
        const bool weak_vs_noise = length < kMinAxisToNoiseRatio * sigma;
        if (!weak_vs_noise && length / 2.0 >= kMinVerticalFieldUt) continue;
        throw FitError("the vertical field is too weak: the " + std::string(kAxisPairNames[k]) + " axis vector is " +
                       format_number(length) + " uT long (vertical field about " + format_number(length / 2.0) +
                       " uT), " + format_number(sigma > 0.0 ? length / sigma : 0.0) + " times its noise of " +
                       format_number(sigma) + " uT (need " + format_number(kMinAxisToNoiseRatio) + " times and " +
                       format_number(kMinVerticalFieldUt) +
                       " uT); the six-face methods need a steep field and fail near the magnetic equator");
    }
}

std::array<double, 3> axis_angles_deg(const Eigen::Matrix3d& c) {
    std::array<double, 3> angles{};
    for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d a = c.col(k).normalized(), b = c.col((k + 1) % 3).normalized();
        angles[static_cast<std::size_t>(k)] = std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * kRadToDeg;
    }
    return angles;
}

// Refuses a C whose axes are nearly dependent (mislabelled faces, a brick that was not
// turned over, a broken axis).
void check_conditioning(const Eigen::Matrix3d& c) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(c);
    const Eigen::Vector3d& s = svd.singularValues();
    const double condition = s[2] > 0.0 ? s[0] / s[2] : INFINITY;
    if (!(condition <= kMaxConditionNumber) || !c.allFinite()) {
        const auto angles = axis_angles_deg(c);
        throw FitError("the recovered axes are ill-conditioned (condition number " + format_number(condition) +
                       ", need at most " + format_number(kMaxConditionNumber) + "; angles x^y " +
                       format_number(angles[0]) + ", y^z " + format_number(angles[1]) + ", z^x " +
                       format_number(angles[2]) +
                       " degrees): check that each face was recorded with the right face up and labelled so");
    }
}

Eigen::Matrix3d invert_axes(const Eigen::Matrix3d& c) {
    check_conditioning(c);
    return c.inverse();
}

Eigen::Vector3d midpoint_offset(const FaceCentres& centres) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) sum += (centres[plus_face(k)].centre_ut + centres[minus_face(k)].centre_ut) / 2.0;
    return sum / 3.0;  // eq. 2.3
}

// Least squares of c_f = o + s_f a_k: o is the point nearest to the three lines through
// c(+k), c(-k), i.e. (sum P_k) o = sum P_k m_k with P_k the projector across line k.
Eigen::Vector3d axis_lines_offset(const FaceCentres& centres, const Eigen::Matrix3d& d) {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d a = d.col(k).normalized();
        const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - a * a.transpose();
        const Eigen::Vector3d m = (centres[plus_face(k)].centre_ut + centres[minus_face(k)].centre_ut) / 2.0;
        normal += across;
        rhs += across * m;
    }
    return normal.ldlt().solve(rhs);
}

// The axis vectors' directions are exact even on tilted surfaces (a face's circle centre stays
// on its axis line), but their lengths are scaled by the vertical field each face saw, which a
// tilt changes by about H * tilt. The field's strength is the same in every sample, so the
// column scales can be read from the data: corrected c = M (r - o), find lambda with
// sum_k lambda_k^2 c_k^2 = const (linear in lambda^2), normalised to mean 1. Returns ones
// when the data cannot tell (too few samples, a non-positive solution).
Eigen::Vector3d refined_column_scales(const Eigen::Matrix3d& c, const Eigen::Vector3d& offset, const Samples& samples,
                                      const FitOptions& options) {
    const Eigen::Matrix3d m = c.inverse();
    const double counts_to_ut = 100.0 / options.gain_lsb_per_gauss;
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    int n = 0;
    for (const Sample& s : samples) {
        if (!s.face) continue;
        const Eigen::Vector3d squares = (m * (s.raw * counts_to_ut - offset)).array().square();
        normal += squares * squares.transpose();
        rhs += squares;
        ++n;
    }
    if (n < 12) return Eigen::Vector3d::Ones();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(normal, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (svd.singularValues()[2] < 1e-9 * svd.singularValues()[0]) return Eigen::Vector3d::Ones();
    const Eigen::Vector3d lambda_sq = svd.solve(rhs);
    if ((lambda_sq.array() <= 0.0).any()) return Eigen::Vector3d::Ones();
    const Eigen::Vector3d lambda = lambda_sq.cwiseSqrt();
    return lambda / lambda.mean();
}

Calibration finish(CalibrationMethod method, const Eigen::Matrix3d& c, const Eigen::Vector3d& offset,
                   const FaceCentres& centres, const Eigen::Matrix3d& d, const Samples& samples,
                   const FitOptions& options) {
    Calibration cal;
    cal.method = method;
    cal.matrix = invert_axes(c);
    cal.offset_ut = offset;
    cal.gain_lsb_per_gauss = options.gain_lsb_per_gauss;
    cal.quality = evaluate_quality(cal, samples);
    cal.quality.vertical_field_ut = vertical_field(d);
    cal.quality.noise_ut = centres.noise_ut;
    cal.quality.sample_count = centres.samples_used;
    cal.quality.expected_heading_error_deg = face_rows_heading_error_deg(cal, samples, centres.centre_noise_ut);
    const Eigen::Vector3d mount = mount_rotation_deg(cal.matrix);
    cal.quality.mount_rotation_deg = {mount.x(), mount.y(), mount.z()};
    finish_heading_error_estimate(cal, samples, options.expected_inclination_deg);
    return scale_to_expected_field(std::move(cal), options);
}

}  // namespace

Calibration fit_seed(const Samples& samples, const FitOptions& options) {
    const FaceCentres centres = seed_face_centres(samples, centre_options(options));
    const Eigen::Matrix3d d = axis_vectors(centres);
    check_vertical_field(d, centres);
    // "Divide each vector by its most significant member", sign kept: C = A D^-1.
    Eigen::Matrix3d c;
    for (int k = 0; k < 3; ++k) {
        Eigen::Index row = 0;
        d.col(k).cwiseAbs().maxCoeff(&row);
        c.col(k) = d.col(k) / d(row, k);
    }
    check_conditioning(c);
    if (c.determinant() < 0.0)
        throw FitError("the seed method gives a mirror-image matrix: an axis vector's largest member has the "
                       "opposite sign to the others (sensor mounted turned by 90 or 180 degrees in the brick, or a "
                       "face pair swapped); use the six-face method, or check the face labels");
    return finish(CalibrationMethod::Seed, c, midpoint_offset(centres), centres, d, samples, options);
}

Calibration fit_six_face(const Samples& samples, const FitOptions& options) {
    const FaceCentres centres = six_face_centres(samples, centre_options(options));
    const Eigen::Matrix3d d = axis_vectors(centres);
    check_vertical_field(d, centres);
    // One common signed scale keeps the columns' relative lengths (the gains): C = k A, with
    // the sign of V so the corrected field is not turned by 180 degrees.
    const double scale = 2.0 * vertical_field(d);
    const Eigen::Vector3d offset = options.six_face_offset == SixFaceOffset::AxisLines ? axis_lines_offset(centres, d)
                                                                                      : midpoint_offset(centres);
    Eigen::Matrix3d c = d / scale;
    if (options.refine_axis_scales) c = c * refined_column_scales(c, offset, samples, options).cwiseInverse().asDiagonal();
    return finish(CalibrationMethod::SixFace, c, offset, centres, d, samples, options);
}

Calibration fit(CalibrationMethod method, const Samples& samples, const FitOptions& options) {
    switch (method) {
        case CalibrationMethod::Seed: return fit_seed(samples, options);
        case CalibrationMethod::SixFace: return fit_six_face(samples, options);
        case CalibrationMethod::Ellipsoid: return fit_ellipsoid(samples, options);
        case CalibrationMethod::Hybrid: return fit_hybrid(samples, options);
        case CalibrationMethod::Gravity: return fit_gravity(samples, options);
        case CalibrationMethod::Identity: break;
    }
    throw FitError(fmt::format("{} is not a fit method (one of {})", method_name(method), method_names(fit_methods())));
}

Quality evaluate_quality(const Calibration& cal, const Samples& samples) {
    Quality q;
    q.axis_angles_deg = axis_angles_deg(cal.matrix.inverse());
    const double counts_to_ut = 100.0 / cal.gain_lsb_per_gauss;
    double sum = 0.0, sum_sq = 0.0;
    int n = 0;
    for (const Sample& s : samples) {
        if (!s.raw.allFinite() || any_saturated(s.raw, cal.gain_lsb_per_gauss)) continue;
        const double strength = apply_calibration(cal, s.raw * counts_to_ut).norm();
        sum += strength;
        sum_sq += strength * strength;
        ++n;
    }
    q.sample_count = n;
    if (n == 0) return q;
    q.mean_field_ut = sum / n;
    const double variance = std::max(sum_sq / n - q.mean_field_ut * q.mean_field_ut, 0.0);
    q.field_spread_percent = q.mean_field_ut > 0.0 ? 100.0 * std::sqrt(variance) / q.mean_field_ut : 0.0;
    q.coverage_percent = corrected_coverage_percent(cal, samples);
    return q;
}

}  // namespace magcald
