// The HMC5883L behind the chip interface: continuous mode at the slowest output rate that
// keeps up with the sample rate, one 6-byte block read per sample.
#pragma once

#include "magcald/chip/hmc5883l/hmc5883l.hpp"
#include "magcald/chip/magnetometer.hpp"

namespace magcald::chip {

class Hmc5883lMagnetometer final : public Magnetometer {
public:
    Hmc5883lMagnetometer(Hmc5883l driver, std::uint8_t address) : driver_(std::move(driver)), address_(address) {}

    // The register settings for chip-independent ones; throws Error naming the allowed values.
    static Hmc5883l::Settings settings_for(const MeasurementSettings& settings);
    static constexpr double kMaxSampleRateHz = 75;

    ChipModel model() const override { return ChipModel::Hmc5883l; }
    std::uint8_t address() const override { return address_; }
    i2c::Device& device() const override { return driver_.device(); }
    void validate(const MeasurementSettings& settings) const override { settings_for(settings); }
    Schedule configure(const MeasurementSettings& settings) override;
    bool configured() const override { return driver_.configured(); }
    double gain_lsb_per_gauss() const override { return Hmc5883l::gain_lsb_per_gauss(driver_.settings().gain); }
    std::optional<Measurement> collect() override;
    std::optional<Temperature> read_temperature() override { return std::nullopt; }
    std::string check_configuration() override;
    std::optional<SelfTestReport> self_test() override;
    std::string describe_settings() const override;

    Hmc5883l& driver() { return driver_; }

private:
    Hmc5883l driver_;
    std::uint8_t address_;
};

}  // namespace magcald::chip
