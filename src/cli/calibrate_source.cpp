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

chip::Hmc5883l open_and_configure(i2c::Device& device) {
    chip::Hmc5883l chip = chip::Hmc5883l::open(device);
    // The calibration runs at the daemon's default gain, as fast as the chip goes, with the
    // chip's own 8x averaging: the noise the stillness test expects.
    chip::Hmc5883l::Settings settings;
    settings.averaging = chip::Hmc5883l::Averaging::X8;
    settings.rate = chip::Hmc5883l::OutputRate::Hz75;
    settings.gain_code = 1;
    settings.mode = chip::Hmc5883l::Mode::Continuous;
    chip.configure(settings);
    return chip;
}

}  // namespace

DirectSource::DirectSource(std::unique_ptr<i2c::Device> device)
    : device_(std::move(device)), chip_(open_and_configure(*device_)) {}

RawReading DirectSource::next() {
    const auto reading = chip_.read();
    return raw_reading_from_counts(reading.raw);
}

double DirectSource::gain_lsb_per_gauss() const {
    return chip::Hmc5883l::gain_lsb_per_gauss(chip_.settings().gain_code);
}

std::string DirectSource::description() const { return device_->description(); }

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
