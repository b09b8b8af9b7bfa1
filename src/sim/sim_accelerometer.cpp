#include "magcald/sim/sim_accelerometer.hpp"

#include "magcald/core/units.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace magcald::sim {
namespace {

// Half the step of the central difference that turns a motion into an angular rate: short
// against any motion the control channel makes (5 Hz at most), long against rounding.
constexpr double kRateStepSeconds = 1e-4;

std::string hex(unsigned value) {
    char text[16];  // "0xffffffff" at most: it cannot fail or truncate
    (void)std::snprintf(text, sizeof text, "0x%02x", value);
    return text;
}

}  // namespace

SimAccelerometer::SimAccelerometer(AccelSensorModel model, Clock clock, std::string description,
                                   std::optional<std::chrono::nanoseconds> epoch)
    : model_(std::move(model)), clock_(clock ? std::move(clock) : SimHmc5883l::steady_clock()),
      epoch_(epoch ? *epoch : clock_()), description_(std::move(description)) {}

// --- the body ------------------------------------------------------------------------------

void SimAccelerometer::set_orientation(const Eigen::Quaterniond& body_to_world) {
    advance();  // samples due so far saw the old pose
    motion_ = nullptr;
    orientation_ = body_to_world.normalized();
}

void SimAccelerometer::set_motion(Motion motion) {
    advance();
    motion_ = std::move(motion);
}

void SimAccelerometer::set_acceleration(Acceleration acceleration) {
    advance();
    acceleration_ = std::move(acceleration);
}

double SimAccelerometer::seconds() const { return seconds_of(now()); }

Eigen::Quaterniond SimAccelerometer::orientation_at(double seconds) const {
    return motion_ ? motion_(seconds).normalized() : orientation_;
}

Eigen::Vector3d SimAccelerometer::acceleration_at(double seconds) const {
    return acceleration_ ? acceleration_(seconds) : Eigen::Vector3d::Zero();
}

SimAccelerometer::Truth SimAccelerometer::truth_at(double seconds) const {
    Truth truth;
    truth.seconds = seconds;
    truth.orientation = orientation_at(seconds);
    truth.linear_acceleration_g = acceleration_at(seconds);
    truth.specific_force_g = specific_force_g(truth.orientation, truth.linear_acceleration_g);
    truth.pitch_deg = pitch_of_specific_force_deg(truth.specific_force_g);
    truth.roll_deg = roll_of_specific_force_deg(truth.specific_force_g);
    if (motion_) {
        // The body-frame turn over a short interval: q(t-h)^-1 q(t+h) = exp(omega_body * 2h / 2).
        Eigen::Quaterniond turn = orientation_at(seconds - kRateStepSeconds).conjugate() *
                                  orientation_at(seconds + kRateStepSeconds);
        if (turn.w() < 0) turn.coeffs() = -turn.coeffs();  // the short way round
        const Eigen::AngleAxisd angle_axis(turn);
        truth.angular_rate_dps = angle_axis.axis() * angle_axis.angle() / (2 * kRateStepSeconds) / kDegToRad;
    }
    return truth;
}

SimAccelerometer::Truth SimAccelerometer::truth() const { return truth_at(seconds()); }

Eigen::Vector3d SimAccelerometer::sample_g(double seconds, const Eigen::Vector3d& chip_force_g, double bandwidth_hz) {
    ++samples_;
    const double noise = model_.errors().noise_g * std::sqrt(bandwidth_hz / kAccelNoiseReferenceBandwidthHz);
    return model_.sample_g(truth_at(seconds).specific_force_g, chip_force_g, noise * noise_scale_);
}

Eigen::Vector3d SimAccelerometer::sample_dps(double seconds, double temperature_c, double bandwidth_hz) {
    const double noise = gyro_noise_rms_dps(model_.gyro_errors().noise_density_dps_per_rt_hz, bandwidth_hz);
    return model_.sample_dps(truth_at(seconds).angular_rate_dps, temperature_c, noise * noise_scale_);
}

// --- faults and transactions ---------------------------------------------------------------

void SimAccelerometer::fail_next(int transactions, int error_number) { faults_.fail_next(transactions, error_number); }

void SimAccelerometer::replug() {
    faults_.replug();
    power_on_reset();
}

void SimAccelerometer::begin_transaction(const std::function<std::string()>& what) {
    if (before_transaction_) before_transaction_();
    faults_.check(description_, what);
    advance();
}

void SimAccelerometer::write_register(std::uint8_t reg, std::uint8_t value) {
    begin_transaction([&] { return "writing " + hex(value) + " to register " + hex(reg); });
    pointer_ = next_register(reg);
    write_at(reg, value);
}

void SimAccelerometer::read_registers(std::uint8_t first, std::span<std::uint8_t> out) {
    begin_transaction([&] { return "reading " + std::to_string(out.size()) + " registers from " + hex(first); });
    pointer_ = first;
    for (auto& byte : out) {
        const std::uint8_t reg = pointer_;
        pointer_ = next_register(reg);
        byte = read_at(reg);
    }
}

void SimAccelerometer::set_pointer(std::uint8_t reg) {
    begin_transaction([&] { return "pointing at register " + hex(reg); });
    pointer_ = reg;
}

std::uint8_t SimAccelerometer::read_byte() {
    begin_transaction([] { return std::string("reading one byte"); });
    const std::uint8_t reg = pointer_;
    pointer_ = next_register(reg);
    return read_at(reg);
}

}  // namespace magcald::sim
