#include "magcald/cli/calibrate_source.hpp"

#include "magcald/cli/calibrate_dbus.hpp"
#include "magcald/core/samples.hpp"

#include <fmt/core.h>

namespace magcald::cli {

RawReading raw_reading_from_counts(const std::array<std::int16_t, 3>& raw) {
    RawReading reading;
    for (int i = 0; i < 3; ++i) {
        reading.counts[i] = raw[static_cast<std::size_t>(i)];
        if (raw[static_cast<std::size_t>(i)] == kSaturatedCount) reading.saturated = true;
    }
    return reading;
}

namespace {

// The calibration runs at the daemon's default gain, as fast as the chip goes, with the
// chip's own 8x averaging: the noise the stillness test expects.
void configure_for_calibration(chip::Sensor& sensor) {
    sensor.driver().configure(chip::Hmc5883l::continuous_settings(chip::Hmc5883l::kDefaultGain,
                                                                  chip::Hmc5883l::Averaging::X8, 75.0));
}

chip::Sensor open_and_configure(std::unique_ptr<i2c::Device> device) {
    chip::Sensor sensor = chip::Sensor::open(std::move(device));
    configure_for_calibration(sensor);
    return sensor;
}

}  // namespace

DirectSource::DirectSource(std::unique_ptr<i2c::Device> device) : sensor_(open_and_configure(std::move(device))) {}

RawReading DirectSource::next() {
    const auto reading = sensor_.driver().read();
    return raw_reading_from_counts(reading.raw);
}

void DirectSource::recover() { configure_for_calibration(sensor_); }

double DirectSource::gain_lsb_per_gauss() const {
    return chip::Hmc5883l::gain_lsb_per_gauss(sensor_.driver().settings().gain);
}

std::string DirectSource::description() const { return sensor_.description(); }

DbusSource::DbusSource(DaemonClient& daemon, double gain_lsb_per_gauss)
    : daemon_(&daemon), gain_(gain_lsb_per_gauss) {}

RawReading DbusSource::next() {
    if (queue_.empty()) {
        // One sample a call keeps the keys responsive at the daemon's rate (15 Hz by default).
        for (const auto& raw : daemon_->read_raw(1)) queue_.push_back(raw_reading_from_counts(raw));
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
