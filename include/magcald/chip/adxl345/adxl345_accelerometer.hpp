// The ADXL345 behind the accelerometer interface: full resolution, the slowest output rate
// that keeps up with the sample rate (or the one whose bandwidth the filter asks for), one
// 8-byte block read per sample that starts at INT_SOURCE (so DATA_READY says whether the data
// behind it is new).
#pragma once

#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/adxl345/adxl345.hpp"

namespace magcald::chip {

class Adxl345Accelerometer final : public Accelerometer {
public:
    Adxl345Accelerometer(Adxl345 driver, std::uint8_t address) : driver_(std::move(driver)), address_(address) {}

    // The register settings for chip-independent ones; throws Error naming the allowed values.
    static Adxl345::Settings settings_for(const AccelSettings& settings);

    AccelModel model() const override { return AccelModel::Adxl345; }
    std::uint8_t address() const override { return address_; }
    i2c::Device& device() const override { return driver_.device(); }
    void validate(const AccelSettings& settings) const override { settings_for(settings); }
    Schedule configure(const AccelSettings& settings) override;
    bool configured() const override { return driver_.configured(); }
    std::optional<AccelMeasurement> collect() override;
    std::string check_configuration() override { return driver_.check_configuration(); }
    std::optional<SelfTestReport> self_test() override;
    std::string describe_settings() const override;

    Adxl345& driver() { return driver_; }

private:
    Adxl345 driver_;
    std::uint8_t address_;
};

}  // namespace magcald::chip
