// The MPU6050 family behind the accelerometer interface: awake on the gyro clock, the low-pass
// filter a compass wants, the smallest sample rate divider that keeps up, one 6-byte block
// read per sample. And behind the gyroscope interface (imu.hpp) the same chip's gyro, through
// its FIFO.
//
// One chip, one filter, one sample rate: once configure_gyroscope() has run, the gyroscope's
// rate is the chip's and the accelerometer's sample_rate_hz only a minimum it must meet; the
// filter is the gyroscope's filter_hz, else the accelerometer's, else the anti-alias default
// for the rate (Mpu6050::filter_for_rate). A later configure() of the accelerometer keeps the
// gyroscope on (and restarts its FIFO).
#pragma once

#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/imu.hpp"
#include "magcald/chip/mpu6050/mpu6050.hpp"

#include <optional>

namespace magcald::chip {

class Mpu6050Accelerometer final : public Accelerometer, public Imu {
public:
    Mpu6050Accelerometer(Mpu6050 driver, std::uint8_t address) : driver_(std::move(driver)), address_(address) {}

    // The register settings for chip-independent ones; throws Error naming the allowed values.
    static Mpu6050::Settings settings_for(const AccelSettings& settings);
    // The same with the gyroscope: its range and rate (50..200 Hz, at least the accelerometer's).
    static Mpu6050::Settings settings_for(const AccelSettings& accel, const std::optional<GyroSettings>& gyro);
    static constexpr double kMinGyroRateHz = chip::kMinGyroRateHz, kMaxGyroRateHz = chip::kMaxGyroRateHz;

    AccelModel model() const override { return driver_.model(); }
    std::uint8_t address() const override { return address_; }
    i2c::Device& device() const override { return driver_.device(); }
    void validate(const AccelSettings& settings) const override { settings_for(settings, gyro_); }
    Schedule configure(const AccelSettings& settings) override;
    bool configured() const override { return driver_.configured(); }
    std::optional<AccelMeasurement> collect() override;
    std::string check_configuration() override { return driver_.check_configuration(); }
    // The MPU6050's test (RM-MPU-6000A 4.1), or the MPU6500/9250's (see Mpu6050::self_test).
    std::optional<SelfTestReport> self_test() override;
    std::string describe_settings() const override;
    Imu* imu() override { return this; }

    // --- Imu ---
    void validate(const GyroSettings& settings) const override { settings_for(accel_, settings); }
    // Writes the whole configuration (the accelerometer's from the last configure(), or the
    // defaults) with the gyroscope, and starts the FIFO empty.
    Schedule configure_gyroscope(const GyroSettings& settings) override;
    bool gyroscope_configured() const override { return driver_.configured() && driver_.settings().gyro; }
    FifoBatch collect_fifo() override { return driver_.collect_fifo(); }
    double read_temperature_c() override { return driver_.read_temperature_c(); }
    std::string describe_gyroscope() const override;

    Mpu6050& driver() { return driver_; }

private:
    Schedule write(const Mpu6050::Settings& registers);

    Mpu6050 driver_;
    std::uint8_t address_;
    AccelSettings accel_{};              // the last configure()'s
    std::optional<GyroSettings> gyro_;   // the last configure_gyroscope()'s
};

}  // namespace magcald::chip
