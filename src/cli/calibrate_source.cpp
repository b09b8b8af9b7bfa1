#include "magcald/cli/calibrate_source.hpp"

#include "magcald/chip/imu.hpp"
#include "magcald/cli/calibrate_dbus.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/samples.hpp"

#include <fmt/core.h>

namespace magcald::cli {

RawReading raw_reading_from_counts(const std::array<std::int16_t, 3>& raw, ChipModel chip) {
    RawReading reading;
    for (int i = 0; i < 3; ++i) {
        reading.counts[i] = raw[static_cast<std::size_t>(i)];
        const std::int16_t count = raw[static_cast<std::size_t>(i)];
        // -4096 is the HMC5883L's overflow mark but an ordinary QMC5883L count; its rails are
        // -32768 and +32767.
        const bool saturated = chip == ChipModel::Qmc5883l ? count == -32768 || count == 32767 : count == kSaturatedCount;
        if (saturated) reading.saturated = true;
    }
    return reading;
}

namespace {

// The chip's default gain, as fast as it goes up to 75 Hz, and the HMC5883L's own 8x
// averaging: the noise the stillness test expects.
void configure_for_calibration(chip::Sensor& sensor) {
    chip::MeasurementSettings settings;
    settings.sample_rate_hz = 75;
    if (sensor.model() == ChipModel::Hmc5883l) settings.averaging = 8;
    sensor.chip().configure(settings);
}

chip::Sensor configured(chip::Sensor sensor) {
    configure_for_calibration(sensor);
    return sensor;
}

// As fast as the magnetometer is read, at the range and filter a still brick wants.
void configure_accel(std::optional<chip::AccelSensor>& accel) {
    if (accel) accel->chip().configure(chip::AccelSettings{.range_g = 2, .filter_hz = {}, .sample_rate_hz = 75});
}

std::optional<chip::AccelSensor> configured(std::optional<chip::AccelSensor> accel) {
    configure_accel(accel);
    return accel;
}

}  // namespace

DirectSource::DirectSource(chip::Sensor sensor, chip::Magnetometer::Sleeper sleeper,
                           std::optional<chip::AccelSensor> accel)
    : sensor_(configured(std::move(sensor))), sleeper_(std::move(sleeper)), accel_(configured(std::move(accel))) {
    if (!accel_ || accel_->imu() == nullptr) return;
    // The daemon's defaults (+-500 deg/s, 100 Hz): the bias measured is the one it will see. The
    // accelerometer shares the rate, and keeps its range.
    try {
        accel_->imu()->configure_gyroscope(chip::GyroSettings{});
        gyro_ = accel_->imu();
    } catch (const Error& e) {
        gyro_problem_ = e.what();
    }
}

std::optional<AccelModel> DirectSource::gyroscope_model() const {
    if (gyro_ == nullptr) return std::nullopt;
    return accel_->model();
}

RawReading DirectSource::next() {
    const chip::Measurement reading = sensor_.chip().read(sleeper_);
    RawReading raw = raw_reading_from_counts(reading.raw, sensor_.model());
    raw.saturated = reading.saturated;  // the driver's word (an OVL without a rail counts too)
    if (accel_) {
        if (const std::optional<chip::AccelMeasurement> a = accel_->chip().collect()) {
            // A saturated accelerometer axis is NaN: the reading then carries none.
            last_accel_ = a->saturated ? std::nullopt : std::optional<Eigen::Vector3d>(a->g);
        }
        raw.accel_g = last_accel_;
    }
    if (gyro_ != nullptr) {
        // Every frame since the reading before (a FIFO that overflowed is emptied and starts
        // again: a gap, no wrong frame).
        const chip::FifoBatch batch = gyro_->collect_fifo();
        raw.gyro_period_s = batch.sample_period_s;
        raw.gyro.reserve(batch.count);
        for (const chip::ImuFrame& frame : batch.view()) raw.gyro.push_back({frame.gyro_dps, frame.temperature_c});
    }
    return raw;
}

std::optional<AccelModel> DirectSource::accel_model() const {
    if (!accel_) return std::nullopt;
    return accel_->model();
}

void DirectSource::recover() {
    configure_for_calibration(sensor_);
    configure_accel(accel_);
}

double DirectSource::gain_lsb_per_gauss() const { return sensor_.chip().gain_lsb_per_gauss(); }

std::string DirectSource::description() const { return sensor_.description(); }

DbusSource::DbusSource(DaemonClient& daemon, double gain_lsb_per_gauss, ChipModel chip)
    : daemon_(&daemon), gain_(gain_lsb_per_gauss), chip_(chip) {}

RawReading DbusSource::next() {
    if (queue_.empty()) {
        // One sample a call keeps the keys responsive at the daemon's rate (15 Hz by default).
        for (const auto& raw : daemon_->read_raw(1)) queue_.push_back(raw_reading_from_counts(raw, chip_));
        if (queue_.empty()) throw Error("the magcald daemon answered ReadRaw(1) with no samples");
    }
    RawReading reading = queue_.front();
    queue_.pop_front();
    return reading;
}

std::string DbusSource::description() const {
    return fmt::format("the magcald daemon ({}, ReadRaw)", daemon_->bus_description());
}

}  // namespace magcald::cli
