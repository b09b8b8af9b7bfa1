#include "magcald/core/fit_quality.hpp"

#include "magcald/core/sphere_coverage.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace magcald {
namespace {

}  // namespace

double expected_heading_error_deg(std::span<const Eigen::Vector3d> field_vectors, double sigma, double horizontal,
                                  double vertical) {
    // Scaled by the field so the 4x4 normal matrix is well conditioned whatever the unit.
    const double scale = std::hypot(horizontal, vertical);
    if (!(scale > 0.0) || !(horizontal > 0.0) || field_vectors.size() < 4) return std::numeric_limits<double>::infinity();
    Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
    for (const Eigen::Vector3d& b : field_vectors) {
        Eigen::Vector4d x;
        x << b / scale, 1.0;
        normal.noalias() += x * x.transpose();
    }
    const Eigen::LDLT<Eigen::Matrix4d> solver(normal);
    if (solver.info() != Eigen::Success || !(solver.vectorD().array() > 1e-12 * normal.trace()).all())
        return std::numeric_limits<double>::infinity();
    double sum_q = 0.0;
    int count = 0;
    for (int step = 0; step < 72; ++step) {
        const double psi = step * 5.0 / kRadToDeg;
        Eigen::Vector4d x;
        x << horizontal * std::cos(psi) / scale, horizontal * std::sin(psi) / scale, vertical / scale, 1.0;
        sum_q += x.dot(solver.solve(x));
        ++count;
    }
    return kRadToDeg * sigma / horizontal * std::sqrt(sum_q / count);
}

Eigen::Vector3d mount_rotation_deg(const Eigen::Matrix3d& calibration_matrix) {
    // A ~ M^-1 up to scale; A = U S V^T gives R = U V^T (det A > 0 for a right-handed sensor).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(calibration_matrix.inverse(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
    if (r.determinant() < 0.0) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    // The sim builds A = ... mount^T ..., so the package's turn is R^T.
    const Eigen::AngleAxisd turn(Eigen::Matrix3d(r.transpose()));
    return turn.axis() * turn.angle() * kRadToDeg;
}

double face_rows_heading_error_deg(const Calibration& cal, const Samples& samples, double noise_ut) {
    std::vector<Eigen::Vector3d> corrected;
    double vertical_sum = 0.0, strength_sum = 0.0, strength_sq = 0.0;
    for (const Sample& s : samples) {
        if (!s.face || !s.raw.allFinite()) continue;
        const Eigen::Vector3d c = apply_calibration(cal, counts_to_microtesla(s.raw, cal.gain_lsb_per_gauss));
        corrected.push_back(c);
        vertical_sum += face_sign(*s.face) * c[face_axis(*s.face)];
        strength_sum += c.norm();
        strength_sq += c.squaredNorm();
    }
    const double n = static_cast<double>(corrected.size());
    if (n < 4) return std::numeric_limits<double>::infinity();
    const double strength = strength_sum / n, vertical = vertical_sum / n;
    const double residual = std::sqrt(std::max(strength_sq / n - strength * strength, 0.0));
    const double horizontal = std::sqrt(std::max(strength * strength - vertical * vertical, 0.0));
    return expected_heading_error_deg(corrected, std::max(noise_ut, residual), horizontal, vertical);
}

double corrected_coverage_percent(const Calibration& cal, const Samples& samples) {
    std::vector<Eigen::Vector3d> directions;
    directions.reserve(samples.size());
    for (const Sample& s : samples) {
        if (!s.raw.allFinite() || any_saturated(s.raw, cal.gain_lsb_per_gauss)) continue;
        directions.push_back(apply_calibration(cal, counts_to_microtesla(s.raw, cal.gain_lsb_per_gauss)));
    }
    return 100.0 * sphere_coverage(directions);
}

}  // namespace magcald
