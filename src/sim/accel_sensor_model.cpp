#include "magcald/sim/accel_sensor_model.hpp"

#include "magcald/core/units.hpp"

#include <cmath>

namespace magcald::sim {
namespace {

// The gyro's noise stream: the accelerometer's seed turned by a fixed odd constant (splitmix64's
// increment), so the two streams differ for every seed.
constexpr std::uint64_t kGyroNoiseStream = 0x9E3779B97F4A7C15ull;
// tilt.md section 2: the equivalent noise bandwidth of the low-pass, x its -3 dB bandwidth.
constexpr double kNoiseBandwidthFactor = 1.57;

}  // namespace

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

double gyro_noise_rms_dps(double density_dps_per_rt_hz, double bandwidth_hz) {
    return density_dps_per_rt_hz * std::sqrt(kNoiseBandwidthFactor * bandwidth_hz);
}

GyroErrors random_gyro_errors(const RandomGyroSpec& spec, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    GyroErrors errors;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            errors.scale(r, c) = r == c ? 1.0 + unit(rng) * spec.scale : unit(rng) * spec.cross_axis;
    errors.bias_dps = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).cwiseProduct(spec.bias_dps);
    errors.bias_tempco_dps_per_c = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * spec.bias_tempco_dps_per_c;
    errors.noise_density_dps_per_rt_hz = spec.noise_density_dps_per_rt_hz;
    return errors;
}

AccelSensorModel::AccelSensorModel(AccelErrors errors, std::uint64_t seed, GyroErrors gyro)
    : errors_(std::move(errors)), gyro_(std::move(gyro)), rng_(seed), gyro_rng_(seed ^ kGyroNoiseStream) {}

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

Eigen::Vector3d AccelSensorModel::ideal_dps(const Eigen::Vector3d& angular_rate_body_dps, double temperature_c) const {
    const Eigen::Vector3d bias =
        gyro_.bias_dps + gyro_.bias_tempco_dps_per_c * (temperature_c - kGyroBiasReferenceC);
    return gyro_.scale * (errors_.misalignment * angular_rate_body_dps) + bias;
}

Eigen::Vector3d AccelSensorModel::sample_dps(const Eigen::Vector3d& angular_rate_body_dps, double temperature_c,
                                             double noise_rms_dps) {
    Eigen::Vector3d rate = ideal_dps(angular_rate_body_dps, temperature_c);
    if (noise_rms_dps > 0)
        for (int i = 0; i < 3; ++i) rate[i] += noise_rms_dps * gyro_noise_(gyro_rng_);
    return rate;
}

}  // namespace magcald::sim
