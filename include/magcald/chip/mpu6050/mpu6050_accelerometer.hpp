// The MPU6050 family behind the accelerometer interface: awake on the gyro clock, the low-pass
// filter a compass wants, the smallest sample rate divider that keeps up, one 6-byte block
// read per sample.
#pragma once

#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/mpu6050/mpu6050.hpp"

namespace magcald::chip {

class Mpu6050Accelerometer final : public Accelerometer {
public:
    Mpu6050Accelerometer(Mpu6050 driver, std::uint8_t address) : driver_(std::move(driver)), address_(address) {}

    // The register settings for chip-independent ones; throws Error naming the allowed values.
    static Mpu6050::Settings settings_for(const AccelSettings& settings);

    AccelModel model() const override { return driver_.model(); }
    std::uint8_t address() const override { return address_; }
    i2c::Device& device() const override { return driver_.device(); }
    void validate(const AccelSettings& settings) const override { settings_for(settings); }
    Schedule configure(const AccelSettings& settings) override;
    bool configured() const override { return driver_.configured(); }
    std::optional<AccelMeasurement> collect() override;
    std::string check_configuration() override { return driver_.check_configuration(); }
    // The MPU6050's test (RM-MPU-6000A 4.1), or the MPU6500/9250's (see Mpu6050::self_test).
    std::optional<SelfTestReport> self_test() override;
    std::string describe_settings() const override;

    Mpu6050& driver() { return driver_; }

private:
    Mpu6050 driver_;
    std::uint8_t address_;
};

}  // namespace magcald::chip
