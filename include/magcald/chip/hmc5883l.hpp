// Honeywell HMC5883L driver over the abstract I2C device (see shared hmc5883l.md).
#pragma once

#include "magcald/i2c/device.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace magcald::chip {

class Hmc5883l {
public:
    static constexpr std::uint8_t kAddress = 0x1E;

    enum class Register : std::uint8_t {
        ConfigA = 0x00,
        ConfigB = 0x01,
        Mode = 0x02,
        DataXMsb = 0x03,  // X MSB, X LSB, Z MSB, Z LSB, Y MSB, Y LSB
        Status = 0x09,
        IdA = 0x0A,       // 'H'
        IdB = 0x0B,       // '4'
        IdC = 0x0C,       // '3'
    };

    enum class Averaging : std::uint8_t { X1 = 0, X2 = 1, X4 = 2, X8 = 3 };
    enum class OutputRate : std::uint8_t {
        Hz0_75 = 0, Hz1_5 = 1, Hz3 = 2, Hz7_5 = 3, Hz15 = 4, Hz30 = 5, Hz75 = 6
    };
    enum class Mode : std::uint8_t { Continuous = 0, Single = 1, Idle = 2 };

    struct Settings {
        Averaging averaging = Averaging::X8;
        OutputRate rate = OutputRate::Hz75;
        std::uint8_t gain_code = 1;  // GN 0..7; 1 = 1090 LSB/G
        Mode mode = Mode::Continuous;
    };

    struct Reading {
        Eigen::Vector3d counts = Eigen::Vector3d::Zero();  // X Y Z; valid only when !saturated
        std::array<std::int16_t, 3> raw{};                  // X Y Z as read, including -4096
        bool saturated = false;                             // an axis read -4096
    };

    struct SelfTestAxis { double positive = 0; double negative = 0; };
    struct SelfTestResult {
        bool passed = false;
        std::uint8_t gain_code = 5;             // gain the verdict was reached at
        double low_limit = 0, high_limit = 0;   // counts at that gain
        std::array<SelfTestAxis, 3> axes{};     // X Y Z counts with positive / negative bias
        std::string summary;                    // one line in words
    };

    // Checks the identification registers; nullopt when the chip is not an HMC5883L
    // (ArduPilot style). probe_error() gives the words for the mismatch.
    static std::optional<Hmc5883l> probe(i2c::Device& device);
    // The words for why probe() said no: what was read, and a QMC5883L hint where likely.
    static std::string probe_error(i2c::Device& device);

    // Writes CRA, CRB and mode. A gain change makes the next reading be dropped.
    void configure(const Settings& settings);
    const Settings& settings() const { return settings_; }

    // One block read of the six data bytes (chip order X, Z, Y).
    Reading read();

    // Positive and negative bias self-test against the datasheet limits; restores settings.
    SelfTestResult self_test();

    static double gain_lsb_per_gauss(std::uint8_t gain_code);
    static double rate_hz(OutputRate rate);

private:
    explicit Hmc5883l(i2c::Device& device) : device_(&device) {}

    i2c::Device* device_;
    Settings settings_{};
    bool drop_next_reading_ = false;
};

}  // namespace magcald::chip
