#include "magcald/sim/sensor_model.hpp"
#include "magcald/core/units.hpp"

#include <cmath>

namespace magcald::sim {
namespace {

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle_deg) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * kDegToRad, axis.normalized()));
}

// The orientation that puts body axis `axis` (sign `sign`) on world up, before any turn.
Eigen::Quaterniond face_up_base(int axis, int sign) {
    if (axis == 2) return sign > 0 ? Eigen::Quaterniond::Identity() : about(Eigen::Vector3d::UnitX(), 180.0);
    if (axis == 0) return about(Eigen::Vector3d::UnitY(), sign > 0 ? -90.0 : 90.0);
    return about(Eigen::Vector3d::UnitX(), sign > 0 ? 90.0 : -90.0);
}

Eigen::Matrix3d rotation_from_vector_deg(const Eigen::Vector3d& rotation_deg) {
    const double angle = rotation_deg.norm();
    if (angle == 0.0) return Eigen::Matrix3d::Identity();
    return about(rotation_deg, angle).toRotationMatrix();
}

Eigen::Vector3d random_direction(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
    return v.normalized();
}

}  // namespace

Eigen::Vector3d WorldField::vector_ut() const {
    return {horizontal_ut(), 0.0, vertical_ut()};
}

double WorldField::horizontal_ut() const { return total_ut * std::cos(inclination_deg * kDegToRad); }

double WorldField::vertical_ut() const { return -total_ut * std::sin(inclination_deg * kDegToRad); }

Eigen::Quaterniond level_orientation(double heading_deg) {
    // Heading grows clockwise seen from above, i.e. a negative turn about world up.
    return about(Eigen::Vector3d::UnitZ(), -heading_deg);
}

Eigen::Quaterniond face_orientation(int axis, int sign, double turn_deg,
                                    const Eigen::Vector3d& tilt_rotation_vector) {
    const Eigen::Quaterniond tilt(rotation_from_vector_deg(tilt_rotation_vector));
    return tilt * level_orientation(turn_deg) * face_up_base(axis, sign);
}

Eigen::Quaterniond euler_orientation(double roll_deg, double pitch_deg, double yaw_deg) {
    // With y to the left, nose up is a negative turn about body y and right side down a
    // positive one about body x; the turns are about the body's axes, yaw first.
    return level_orientation(yaw_deg) * about(Eigen::Vector3d::UnitY(), -pitch_deg) *
           about(Eigen::Vector3d::UnitX(), roll_deg);
}

Eigen::Matrix3d make_distortion(const ErrorBudget& budget) {
    // Rows of `axes` are the directions the three sensing elements measure along, in the
    // sensor package frame: X is the reference, Y leans toward X, Z leans toward X and Y.
    const Eigen::Vector3d n = budget.nonorthogonality_deg * kDegToRad;
    Eigen::Matrix3d axes;
    axes.row(0) = Eigen::Vector3d(1.0, 0.0, 0.0).transpose();
    axes.row(1) = Eigen::Vector3d(std::sin(n[0]), std::cos(n[0]), 0.0).transpose();
    const double zz = std::sqrt(1.0 - std::sin(n[1]) * std::sin(n[1]) - std::sin(n[2]) * std::sin(n[2]));
    axes.row(2) = Eigen::Vector3d(std::sin(n[1]), std::sin(n[2]), zz).transpose();

    const Eigen::Matrix3d gains = (Eigen::Vector3d::Ones() + budget.gain_error).asDiagonal();
    const Eigen::Matrix3d mount = rotation_from_vector_deg(budget.mount_rotation_deg);
    const Eigen::Matrix3d soft = Eigen::Matrix3d::Identity() + budget.soft_iron;
    // Soft iron bends the field in the body frame; the package is mounted rotated in the
    // body; the elements then measure along their (skewed) axes with their own gains.
    return gains * axes * mount.transpose() * soft;
}

SensorErrors random_sensor(const RandomSensorSpec& spec, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    ErrorBudget budget;
    budget.gain_error = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * (spec.gain_mismatch / 2.0);
    budget.nonorthogonality_deg = random_direction(rng) * spec.nonorthogonality_deg;
    budget.mount_rotation_deg = random_direction(rng) * spec.mount_error_deg;
    Eigen::Matrix3d soft;
    for (int r = 0; r < 3; ++r)
        for (int c = r; c < 3; ++c) soft(r, c) = soft(c, r) = unit(rng) * spec.soft_iron;
    budget.soft_iron = soft;

    SensorErrors errors;
    errors.distortion = make_distortion(budget);
    errors.offset_ut = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * spec.offset_counts * (100.0 / 1090.0);
    errors.noise_counts = spec.noise_counts;
    return errors;
}

SensorModel::SensorModel(WorldField field, SensorErrors errors, double gain_lsb_per_gauss, std::uint64_t seed)
    : field_(field), errors_(std::move(errors)), gain_(gain_lsb_per_gauss), rng_(seed) {}

Eigen::Vector3d SensorModel::body_field_ut() const {
    return orientation_.conjugate() * (field_.vector_ut() + disturbance_ut_);
}

Eigen::Vector3d SensorModel::ideal_counts() const {
    const Eigen::Vector3d sensed_ut = errors_.distortion * body_field_ut() + errors_.offset_ut;
    return sensed_ut * (gain_ / 100.0);
}

Eigen::Vector3d SensorModel::sample_counts() {
    Eigen::Vector3d counts = ideal_counts();
    for (int i = 0; i < 3; ++i) counts[i] = std::round(counts[i] + errors_.noise_counts * noise_(rng_));
    return counts;
}

StrayFieldSensor with_stray_field(const SensorModel& sensor, const Eigen::Vector3d& stray_ut, std::uint64_t seed) {
    const Eigen::Vector3d world = sensor.field().vector_ut() + stray_ut;
    const WorldField field{world.norm(), std::atan2(-world.z(), std::hypot(world.x(), world.y())) / kDegToRad};
    return {SensorModel(field, sensor.errors(), sensor.gain(), seed),
            Eigen::Quaterniond(Eigen::AngleAxisd(-std::atan2(world.y(), world.x()), Eigen::Vector3d::UnitZ()))};
}

}  // namespace magcald::sim
