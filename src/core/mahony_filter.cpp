#include "magcald/core/mahony_filter.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/units.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace magcald {

namespace {
namespace mahony_detail {

// Fusion's start-up ramp (FusionAhrs.c): the gain falls from 10 to the set gain over 3 s.
constexpr double kStartupGain = 10.0;
constexpr double kStartupPeriodS = 3.0;
// Fusion's over-range trip: 98 % of the full scale.
constexpr double kOverrangeFraction = 0.98;

void require_non_negative(double value, const char* name) {
    if (!(value >= 0.0) || !std::isfinite(value))
        throw Error(fmt::format("Mahony filter: {} is {}, expected a finite number >= 0", name, value));
}

// The sine of the threshold angle, the bound on |residual|; 0 degrees (or rejection off)
// is "never rejected", a bound no residual (|residual| <= 1) exceeds.
double rejection_bound(double threshold_deg, bool rejection_on) {
    if (!rejection_on || threshold_deg == 0.0) return 2.0;
    return std::sin(threshold_deg * kDegToRad);
}

// Fusion's Residual(): the cross product while the two directions are within 90 degrees, a
// unit vector beyond (the full correction rate for any large error).
Eigen::Vector3d mahony_residual(const Eigen::Vector3d& sensor, const Eigen::Vector3d& reference) {
    Eigen::Vector3d cross = sensor.cross(reference);
    if (sensor.dot(reference) > 0.0) return cross;
    const double norm = cross.norm();
    return norm == 0.0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(cross / norm);
}

// Fusion's acceptance and recovery bookkeeping for one sensor's residual this update.
// Returns whether the sensor is used.
bool accept_residual(MahonyFilter::Rejection& rejection, const Eigen::Vector3d& residual, bool starting_up) {
    rejection.ignored = true;
    if (starting_up || residual.norm() <= rejection.threshold) {
        rejection.ignored = false;
        rejection.trigger -= 9;
    } else {
        rejection.trigger += 1;
    }
    if (rejection.trigger > rejection.recovery_threshold) {
        rejection.recovery_threshold = 0;   // recovery: used every update until the counter is 0
        rejection.ignored = false;
    } else {
        rejection.recovery_threshold = rejection.timeout;
    }
    rejection.trigger = std::clamp(rejection.trigger, 0, rejection.timeout);
    return !rejection.ignored;
}

}  // namespace mahony_detail
}  // namespace

MahonyFilter::MahonyFilter(const MahonySettings& settings) : settings_(settings) {
    using namespace mahony_detail;
    if (!(settings_.sample_rate_hz > 0.0) || !std::isfinite(settings_.sample_rate_hz))
        throw Error(fmt::format("Mahony filter: sample rate is {} Hz, expected a finite number > 0",
                                settings_.sample_rate_hz));
    require_non_negative(settings_.proportional_gain, "proportional gain");
    require_non_negative(settings_.integral_gain, "integral gain");
    require_non_negative(settings_.gyro_range_dps, "gyroscope range");
    require_non_negative(settings_.acceleration_rejection_deg, "acceleration rejection");
    require_non_negative(settings_.magnetic_rejection_deg, "magnetic rejection");
    require_non_negative(settings_.rejection_timeout_s, "rejection timeout");
    // As Fusion: a zero gain or timeout turns both rejections off.
    const bool rejection_on = settings_.proportional_gain > 0.0 && settings_.rejection_timeout_s > 0.0;
    const int timeout = static_cast<int>(settings_.sample_rate_hz * settings_.rejection_timeout_s);
    accelerometer_.threshold = rejection_bound(settings_.acceleration_rejection_deg, rejection_on);
    magnetometer_.threshold = rejection_bound(settings_.magnetic_rejection_deg, rejection_on);
    accelerometer_.timeout = timeout;
    magnetometer_.timeout = timeout;
    restart();
}

void MahonyFilter::restart() {
    attitude_ = Eigen::Quaterniond::Identity();
    corrected_gyro_dps_.setZero();
    restart_ramp();
}

void MahonyFilter::restart_ramp() {
    starting_up_ = true;
    startup_gain_ = mahony_detail::kStartupGain;
    for (Rejection* rejection : {&accelerometer_, &magnetometer_}) {
        rejection->trigger = 0;
        rejection->recovery_threshold = rejection->timeout;
        rejection->ignored = false;
    }
}

double MahonyFilter::proportional_gain_now() {
    using namespace mahony_detail;
    if (!starting_up_) return settings_.proportional_gain;
    startup_gain_ -= (kStartupGain - settings_.proportional_gain) / (kStartupPeriodS * settings_.sample_rate_hz);
    if (startup_gain_ > settings_.proportional_gain) return startup_gain_;
    starting_up_ = false;
    return settings_.proportional_gain;
}

Eigen::Vector3d MahonyFilter::gravity_error(const Eigen::Vector3d& specific_force_g, const Eigen::Vector3d& up) {
    accelerometer_.ignored = true;
    const double norm = specific_force_g.norm();
    if (norm == 0.0) return Eigen::Vector3d::Zero();
    const Eigen::Vector3d residual = mahony_detail::mahony_residual(specific_force_g / norm, up);
    return mahony_detail::accept_residual(accelerometer_, residual, starting_up_) ? residual : Eigen::Vector3d::Zero();
}

Eigen::Vector3d MahonyFilter::field_error(const std::optional<Eigen::Vector3d>& field, const Eigen::Vector3d& up) {
    magnetometer_.ignored = true;
    if (!field) return Eigen::Vector3d::Zero();
    // West is up x field: only the horizontal part of the field enters (Fusion's heading-only
    // feedback), so a field error never tips roll or pitch.
    const Eigen::Vector3d west = up.cross(*field);
    const double norm = west.norm();
    if (norm == 0.0) return Eigen::Vector3d::Zero();
    const Eigen::Vector3d predicted_west = attitude_.conjugate() * Eigen::Vector3d::UnitY();
    const Eigen::Vector3d residual = mahony_detail::mahony_residual(west / norm, predicted_west);
    return mahony_detail::accept_residual(magnetometer_, residual, starting_up_) ? residual : Eigen::Vector3d::Zero();
}

void MahonyFilter::update(const Eigen::Vector3d& gyro_dps, const Eigen::Vector3d& specific_force_g,
                          const std::optional<Eigen::Vector3d>& field, double dt_s) {
    corrected_gyro_dps_ = gyro_dps - gyro_bias_dps_;
    // Fusion's over-range restart: a clipped rate no longer integrates to the true attitude.
    if (settings_.gyro_range_dps > 0.0 &&
        corrected_gyro_dps_.cwiseAbs().maxCoeff() > mahony_detail::kOverrangeFraction * settings_.gyro_range_dps)
        restart_ramp();
    const double kp = proportional_gain_now();
    const Eigen::Vector3d up = attitude_.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d error = gravity_error(specific_force_g, up) + field_error(field, up);
    // The integral learns the bias only once the ramp is over: its large start-up errors are
    // the unknown initial attitude, not the gyroscope.
    if (!starting_up_ && settings_.integral_gain > 0.0)
        gyro_bias_dps_ -= settings_.integral_gain * dt_s * error * kRadToDeg;
    const Eigen::Vector3d rate_rad = corrected_gyro_dps_ * kDegToRad + kp * error;
    const double angle = rate_rad.norm() * dt_s;
    if (angle > 0.0) attitude_ = attitude_ * Eigen::Quaterniond(Eigen::AngleAxisd(angle, rate_rad.normalized()));
    attitude_.normalize();
}

}  // namespace magcald
