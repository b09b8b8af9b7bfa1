#include "magcald/sim/accel_sensor_model.hpp"

#include "magcald/core/units.hpp"

#include <cmath>

namespace magcald::sim {

Eigen::Vector3d specific_force_g(const Eigen::Quaterniond& body_to_world,
                                 const Eigen::Vector3d& linear_acceleration_world_g) {
    // At rest the support pushes the body up with 1 g; accelerating adds the force that does it.
    return body_to_world.conjugate() * (Eigen::Vector3d::UnitZ() + linear_acceleration_world_g);
}

double pitch_of_specific_force_deg(const Eigen::Vector3d& f) {
    return std::atan2(f.x(), std::hypot(f.y(), f.z())) / kDegToRad;
}

double roll_of_specific_force_deg(const Eigen::Vector3d& f) { return std::atan2(f.y(), f.z()) / kDegToRad; }

Eigen::Matrix3d sensing_frame(const Eigen::Matrix3d& sensing) {
    const Eigen::Vector3d e1 = sensing.row(0).transpose().normalized();
    const Eigen::Vector3d r1 = sensing.row(1).transpose();
    const Eigen::Vector3d e2 = (r1 - r1.dot(e1) * e1).normalized();
    Eigen::Matrix3d frame;
    frame << e1.transpose(), e2.transpose(), e1.cross(e2).transpose();
    return frame;
}

AccelErrors random_accel_errors(const RandomAccelSpec& spec, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    AccelErrors errors;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            errors.scale(r, c) = r == c ? 1.0 + unit(rng) * spec.scale : unit(rng) * spec.cross_axis;
    Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
    const double angle_deg = spec.misalignment_min_deg +
                             (unit(rng) + 1.0) / 2.0 * (spec.misalignment_max_deg - spec.misalignment_min_deg);
    if (axis.norm() > 0)
        errors.misalignment = Eigen::AngleAxisd(angle_deg * kDegToRad, axis.normalized()).toRotationMatrix();
    errors.offset_g = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).cwiseProduct(spec.offset_g);
    errors.noise_g = spec.noise_g;
    return errors;
}

AccelSensorModel::AccelSensorModel(AccelErrors errors, std::uint64_t seed) : errors_(std::move(errors)), rng_(seed) {}

Eigen::Vector3d AccelSensorModel::ideal_g(const Eigen::Vector3d& specific_force_body_g,
                                          const Eigen::Vector3d& chip_force_g) const {
    return errors_.scale * (errors_.misalignment * specific_force_body_g + chip_force_g) + errors_.offset_g;
}

Eigen::Vector3d AccelSensorModel::sample_g(const Eigen::Vector3d& specific_force_body_g,
                                           const Eigen::Vector3d& chip_force_g, double noise_rms_g) {
    Eigen::Vector3d g = ideal_g(specific_force_body_g, chip_force_g);
    if (noise_rms_g > 0)
        for (int i = 0; i < 3; ++i) g[i] += noise_rms_g * noise_(rng_);
    return g;
}

}  // namespace magcald::sim
