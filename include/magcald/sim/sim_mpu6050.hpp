// A register-level simulated InvenSense MPU6050 (or MPU6500 / MPU9250: the same accelerometer
// registers, told apart by WHO_AM_I) behind the I2C device interface ("S7" = register map rev 4.2,
// "S9" = product specification rev 3.4, as tilt.md section 2 cites them).
//
// What it models:
//   - power-on / DEVICE_RESET (PWR_MGMT_1 bit 7, self-clearing): every register 0x00 except
//     PWR_MGMT_1 = 0x40 (SLEEP) and WHO_AM_I (S7 section 3): the data registers read 0, the I2C
//     master and the bypass are off. The factory self-test codes 0x0D..0x10 survive (trim).
//     The reset is immediate (the real chip wants ~100 ms before the next access; not modelled).
//   - asleep (SLEEP = 1): nothing is measured; the data registers hold their last values. CYCLE
//     is not modelled (SLEEP = 0 is awake, sampling at the sample rate).
//   - awake: the sample rate is the gyro output rate / (1 + SMPLRT_DIV), the gyro output rate
//     1 kHz when DLPF_CFG is 1..6 and 8 kHz for 0 and 7 (S7 section 4.2). Samples fall on the
//     boundaries k * period after waking (or after a SMPLRT_DIV or CONFIG write, which restarts
//     the schedule), the first one period after; a read returns the sample of the latest
//     boundary. Every data register (accel, temperature, gyro) is of that one instant, so a
//     burst 0x3B..0x48 is one sampling instant (S7 section 4.18). At 8 kHz the accelerometer is
//     sampled at every boundary too (the real one stays at 1 kHz and repeats; not modelled).
//   - ACCEL_XOUT_H..ACCEL_ZOUT_L 0x3B..0x40 big-endian: reading * 16384/8192/4096/2048 LSB/g by
//     AFS_SEL (S9), rounded, saturating at -32768 / +32767.
//   - the DLPF only as noise: the model's noise (per sample at 44 Hz) scaled by
//     sqrt(bandwidth / 44 Hz), the accelerometer bandwidths 260 184 94 44 21 10 5 Hz for DLPF_CFG
//     0..6 (7 reserved: 260). No delay or filtering of the motion.
//   - TEMP_OUT 0x41..0x42: 25 C, raw = (T - 36.53) * 340 (S7 section 4.18); not updated with
//     TEMP_DIS (PWR_MGMT_1 bit 3).
//   - GYRO_XOUT_H..GYRO_ZOUT_L 0x43..0x48: the body's angular rate (body frame, right hand, through
//     the accelerometer's misalignment: the gyro shares the die), 131/65.5/32.8/16.4 LSB per deg/s
//     by FS_SEL; no bias, no noise (zero when still). Gyro self-test is not modelled.
//   - accelerometer self-test (ACCEL_CONFIG XA_ST/YA_ST/ZA_ST, bits 7/6/5): a force in the chip's
//     frame equal to the factory trim FT of S7 section 4.1 for the axis's 5-bit code, FT counts at
//     the 8 g range (4096 LSB/g) = FT/4096 g, so STR = out(ST on) - out(ST off) = FT through the
//     scale error: within the +-14 % the test allows. The codes (kAccelTestCodes) sit in
//     SELF_TEST_X/Y/Z 0x0D..0x0F bits 7:5 (high three bits) and SELF_TEST_A 0x10 bits 5:4 3:2 1:0
//     (low two bits of X, Y, Z); the gyro codes (kGyroTestCodes) in bits 4:0 of 0x0D..0x0F.
//     They are factory values: writes to 0x0D..0x10 are ignored.
//   - INT_STATUS 0x3A: DATA_RDY_INT (bit 0) set when a sample lands; cleared by reading
//     INT_STATUS, or by any read when INT_PIN_CFG's INT_RD_CLEAR (bit 4) is set.
//   - USER_CTRL 0x6A (I2C_MST_EN bit 5; the reset bits 2:0 self-clear), INT_PIN_CFG 0x37
//     (I2C_BYPASS_EN bit 1): bypass_open() when I2C_BYPASS_EN = 1 and I2C_MST_EN = 0, AND the chip
//     is awake and plugged. tilt.md section 1 marks bypass while asleep UNCONFIRMED; the sim takes
//     the strict reading (asleep: closed), so a driver that works here keeps the MPU awake and
//     works on either kind of real chip.
//   - other registers 0x00..0x75 keep what is written (read-only: the self-test codes, INT_STATUS,
//     the data and EXT_SENS_DATA, FIFO_COUNT, WHO_AM_I); 0x76..0x7F and beyond read 0. The register
//     pointer auto-increments over the whole map.
#pragma once

#include "magcald/sim/sim_accelerometer.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>

namespace magcald::sim {

class SimMpu6050 final : public SimAccelerometer {
public:
    // The simulator's own copy of the chip's facts (it is the driver's test oracle).
    static constexpr std::uint8_t kAddress = 0x68;  // AD0 low (0x69 high)
    static constexpr std::uint8_t kWhoAmIMpu6050 = 0x68, kWhoAmIMpu6500 = 0x70, kWhoAmIMpu9250 = 0x71;
    // The factory self-test codes of this simulated part, X Y Z (5 bits each).
    static constexpr std::array<int, 3> kAccelTestCodes{14, 17, 20};
    static constexpr std::array<int, 3> kGyroTestCodes{19, 21, 18};
    static constexpr double kTemperatureC = 25.0;

    // `variant`: Mpu6050, Mpu6500 or Mpu9250 (its WHO_AM_I); an Adxl345 is refused (ParseError).
    explicit SimMpu6050(AccelSensorModel model, Clock clock = {}, std::string description = "simulated MPU6050",
               AccelModel variant = AccelModel::Mpu6050, std::optional<std::chrono::nanoseconds> epoch = std::nullopt);

    AccelModel chip() const override { return variant_; }
    std::uint8_t address() const override { return kAddress; }
    std::uint8_t peek(std::uint8_t reg) const override;
    // Another chip of the family on the board: WHO_AM_I changes, the chip powers up.
    void select_variant(AccelModel variant);

    bool asleep() const;
    // The auxiliary bus is joined to the host's: I2C_BYPASS_EN = 1, I2C_MST_EN = 0, awake, plugged.
    bool bypass_open() const;
    std::chrono::nanoseconds sample_period() const;

    static std::uint8_t who_am_i(AccelModel variant);
    static double lsb_per_g(int afs_sel);
    static double lsb_per_dps(int fs_sel);
    static double bandwidth_hz(int dlpf_cfg);
    // FT of S7 section 4.1 for a 5-bit code, counts at the 8 g range (0 for code 0).
    static double factory_trim_counts(int code);

private:
    void advance() override;
    void power_on_reset() override;
    std::uint8_t read_at(std::uint8_t reg) override;
    void write_at(std::uint8_t reg, std::uint8_t value) override;
    void land(std::chrono::nanoseconds at);
    void restart_sampling();

    AccelModel variant_;
    std::array<std::uint8_t, 0x80> registers_{};  // as written (configuration)
    std::array<std::int16_t, 7> data_{};          // accel X Y Z, temperature, gyro X Y Z
    bool data_ready_ = false;
    std::optional<std::chrono::nanoseconds> schedule_origin_;  // awake: the sample boundaries count from here
    std::optional<std::chrono::nanoseconds> last_sample_;
};

}  // namespace magcald::sim
