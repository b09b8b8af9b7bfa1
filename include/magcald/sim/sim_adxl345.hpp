// A register-level simulated Analog Devices ADXL345 (the GY-85's accelerometer) behind the I2C
// device interface (ADXL345 data sheet rev. E; tilt.md section 3).
//
// What it models:
//   - power-on: DEVID 0x00 = 0xE5; BW_RATE 0x2C = 0x0A (100 Hz); INT_SOURCE 0x30 = 0x02 (the
//     data sheet's reset value: WATERMARK, the FIFO is not modelled and the bit stays set); every
//     other register 0x00: POWER_CTL standby (nothing measured, the data registers keep their last
//     values: zeros after power-on), DATA_FORMAT 10-bit +-2 g right-justified.
//   - measuring (POWER_CTL Measure, D3): one sample every 1/ODR, ODR = 3200 / 2^(15 - rate code)
//     Hz (BW_RATE D3:D0; 0x0A = 100 Hz), the first one period after Measure is set or BW_RATE is
//     written; a read returns the latest. The sleep, link, auto-sleep and low-power bits are kept
//     but not modelled.
//   - DATAX0..DATAZ1 0x32..0x37, little-endian two's complement: FULL_RES (DATA_FORMAT D3) 256
//     LSB/g (3.9 mg/LSB) in every range, 10 + range bits (10..13); otherwise 10 bits at
//     256/128/64/32 LSB/g for +-2/4/8/16 g. A value beyond the bits' range clips at the rail
//     (-512..511 for 10 bits). JUSTIFY (D2) left-justifies: the value shifted to the top of 16 bits.
//   - OFSX/Y/Z 0x1E..0x20: two's complement offsets at 15.6 mg/LSB, added to the reading.
//   - INT_SOURCE DATA_READY (bit 7): set when a sample lands after the last data read, cleared
//     by reading any of 0x32..0x37 (so a burst from 0x30 shows it set, a second one clear).
//   - self-test (DATA_FORMAT D7): an electrostatic force in the chip's frame added to the
//     acceleration (through the scale error, like one): kSelfTestG, the middle of the data
//     sheet's Table 15 limits at VS = 2.5 V (X +50..+540, Y -540..-50, Z +75..+875 LSB at
//     256 LSB/g): X +295, Y -295, Z +475 LSB = +1.152, -1.152, +1.855 g. The Table 14 supply
//     scaling (x1.77 X/Y, x1.47 Z at 3.3 V) is not applied: the limits at 2.5 V are the ones
//     drivers check.
//   - noise: the model's noise (per sample at 44 Hz) scaled by sqrt(bandwidth / 44 Hz), the
//     bandwidth ODR / 2.
//   - other registers 0x1D..0x39 keep what is written (read-only: DEVID, ACT_TAP_STATUS 0x2B,
//     INT_SOURCE, the data, FIFO_STATUS 0x39); 0x01..0x1C and beyond 0x39 read 0 and ignore
//     writes. The register pointer auto-increments.
#pragma once

#include "magcald/sim/sim_accelerometer.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>

namespace magcald::sim {

class SimAdxl345 final : public SimAccelerometer {
public:
    // The simulator's own copy of the chip's facts (it is the driver's test oracle).
    static constexpr std::uint8_t kAddress = 0x53;  // ALT ADDRESS grounded (0x1d high)
    static constexpr std::uint8_t kDevId = 0xE5;
    static constexpr double kOffsetGPerLsb = 0.0156;
    static constexpr std::array<double, 3> kSelfTestG{295.0 / 256, -295.0 / 256, 475.0 / 256};

    explicit SimAdxl345(AccelSensorModel model, Clock clock = {}, std::string description = "simulated ADXL345",
               std::optional<std::chrono::nanoseconds> epoch = std::nullopt);

    AccelModel chip() const override { return AccelModel::Adxl345; }
    std::uint8_t address() const override { return kAddress; }
    std::uint8_t peek(std::uint8_t reg) const override;

    bool measuring() const;
    std::chrono::nanoseconds sample_period() const;
    static double rate_hz(int rate_code);
    // The scale and the width of a DATA_FORMAT value.
    static double lsb_per_g(std::uint8_t data_format);
    static int bits(std::uint8_t data_format);

private:
    void advance() override;
    void power_on_reset() override;
    std::uint8_t read_at(std::uint8_t reg) override;
    void write_at(std::uint8_t reg, std::uint8_t value) override;
    void land(std::chrono::nanoseconds at);
    void restart_sampling();

    std::array<std::uint8_t, 0x40> registers_{};  // as written (configuration)
    std::array<std::int16_t, 3> data_{};          // X Y Z, as the registers hold them
    bool data_ready_ = false;
    std::optional<std::chrono::nanoseconds> schedule_origin_;
    std::optional<std::chrono::nanoseconds> last_sample_;
};

}  // namespace magcald::sim
