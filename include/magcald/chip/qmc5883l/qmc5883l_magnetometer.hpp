// The QMC5883L behind the chip interface: continuous mode at the slowest output rate that
// keeps up with the sample rate, pointer roll-over on, one 7-byte block read per sample that
// starts at the status register (so DRDY says whether the data behind it is new).
#pragma once

#include "magcald/chip/magnetometer.hpp"
#include "magcald/chip/qmc5883l/qmc5883l.hpp"

namespace magcald::chip {

class Qmc5883lMagnetometer final : public Magnetometer {
public:
    Qmc5883lMagnetometer(Qmc5883l driver, std::uint8_t address) : driver_(std::move(driver)), address_(address) {}

    // The register settings for chip-independent ones; throws Error naming the allowed values.
    static Qmc5883l::Settings settings_for(const MeasurementSettings& settings);
    static constexpr double kMaxSampleRateHz = 200;

    ChipModel model() const override { return ChipModel::Qmc5883l; }
    std::uint8_t address() const override { return address_; }
    i2c::Device& device() const override { return driver_.device(); }
    void validate(const MeasurementSettings& settings) const override { settings_for(settings); }
    Schedule configure(const MeasurementSettings& settings) override;
    bool configured() const override { return driver_.configured(); }
    double gain_lsb_per_gauss() const override { return Qmc5883l::lsb_per_gauss(driver_.settings().range); }
    std::optional<Measurement> collect() override;
    std::optional<Temperature> read_temperature() override;
    std::string check_configuration() override;
    std::optional<SelfTestReport> self_test() override { return std::nullopt; }  // the chip has none
    std::string describe_settings() const override;

    Qmc5883l& driver() { return driver_; }

private:
    Qmc5883l driver_;
    std::uint8_t address_;
};

}  // namespace magcald::chip
