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
//     boundary (with the FIFO being written, every boundary lands: below). Every data register (accel, temperature, gyro) is of that one instant, so a
//     burst 0x3B..0x48 is one sampling instant (S7 section 4.18). At 8 kHz the accelerometer is
//     sampled at every boundary too (the real one stays at 1 kHz and repeats; not modelled).
//   - ACCEL_XOUT_H..ACCEL_ZOUT_L 0x3B..0x40 big-endian: reading * 16384/8192/4096/2048 LSB/g by
//     AFS_SEL (S9), rounded, saturating at -32768 / +32767.
//   - the DLPF only as noise: the model's noise (per sample at 44 Hz) scaled by
//     sqrt(bandwidth / 44 Hz), the accelerometer bandwidths 260 184 94 44 21 10 5 Hz for DLPF_CFG
//     0..6 (7 reserved: 260). No delay or filtering of the motion.
//   - TEMP_OUT 0x41..0x42: the chip temperature at the sample's instant, raw = (T - 36.53) * 340
//     on the MPU6050 (S7 section 4.18), (T - 21) * 333.87 on the MPU6500 / MPU9250 (fusion.md
//     section 1); not updated with TEMP_DIS (PWR_MGMT_1 bit 3). The temperature is a function of
//     the chip's seconds: by default a warm-up from 25 C towards 35 C with a 10 minute time
//     constant (set_temperature: a fixed value or any function).
//   - GYRO_XOUT_H..GYRO_ZOUT_L 0x43..0x48: the body's angular rate (body frame, right hand) through
//     the accelerometer's misalignment (the gyro shares the die) and the gyro's errors
//     (GyroErrors: scale and cross-axis, a bias at 25 C drifting with the chip temperature, white
//     noise of its density over the gyro's DLPF bandwidth 256 188 98 42 20 10 5 Hz for DLPF_CFG
//     0..6, 7 reserved: 256; fusion.md section 1), 131/65.5/32.8/16.4 LSB per deg/s by FS_SEL,
//     rounded, saturating at -32768 / +32767 (the full scale). The default sensor has a perfect
//     gyro (GyroErrors{}). Gyro self-test is not modelled.
//   - the FIFO (fusion.md section 1, citing S7 sections 4.30-4.31): FIFO_EN 0x23 picks what each
//     sample appends, in register order: ACCEL (bit 3) the six accelerometer bytes, TEMP (bit 7)
//     the two temperature bytes, XG YG ZG (bits 6 5 4) two bytes each of gyro x, y, z (the SLV
//     bits 2..0 add nothing: no slave is modelled). It is written while USER_CTRL FIFO_EN (bit 6)
//     is set, the chip awake and FIFO_EN selects something; every sample boundary then lands,
//     each of its own instant and truth (the latest-boundary shortcut only applies with the FIFO
//     off), so a batch read is evenly timed. Capacity 1024 bytes (MPU6050) / 512 (MPU6500,
//     MPU9250): on overflow the oldest bytes are lost (the content stays the newest bytes of
//     the stream, so it may start inside a frame) and INT_STATUS FIFO_OFLOW_INT (bit 4) sets.
//     Work is bounded: when more samples are due than the FIFO holds, only the newest
//     ceil(capacity / frame) are computed (the older ones would be pushed out) and the overflow
//     flag sets. USER_CTRL FIFO_RESET (bit 2, self-clearing) empties it (the overflow flag stays
//     until INT_STATUS is read). FIFO_COUNT_H/L 0x72/0x73: the byte count, big-endian; reading
//     the high byte latches the count for the next read of the low byte. FIFO_R_W 0x74: a read
//     pops the oldest byte; an empty FIFO repeats the last byte read (0 before any); a write
//     appends a byte. The register pointer stays at 0x74 (it does not auto-increment from
//     there), so a burst read from 0x74 drains the FIFO, as on the chip. force_fifo_overflow()
//     is a fault for tests: the FIFO fills up (frames of the latest sample) until it overflows.
//   - accelerometer self-test (ACCEL_CONFIG XA_ST/YA_ST/ZA_ST, bits 7/6/5): a force in the chip's
//     frame equal to the factory trim FT of S7 section 4.1 for the axis's 5-bit code, FT counts at
//     the 8 g range (4096 LSB/g) = FT/4096 g, so STR = out(ST on) - out(ST off) = FT through the
//     scale error: within the +-14 % the test allows. The codes (kAccelTestCodes) sit in
//     SELF_TEST_X/Y/Z 0x0D..0x0F bits 7:5 (high three bits) and SELF_TEST_A 0x10 bits 5:4 3:2 1:0
//     (low two bits of X, Y, Z); the gyro codes (kGyroTestCodes) in bits 4:0 of 0x0D..0x0F.
//     They are factory values: writes to 0x0D..0x10 are ignored.
//   - INT_STATUS 0x3A: DATA_RDY_INT (bit 0) set when a sample lands, FIFO_OFLOW_INT (bit 4) when
//     the FIFO overflows; both cleared by reading INT_STATUS, or by any read when INT_PIN_CFG's
//     INT_RD_CLEAR (bit 4) is set.
//   - USER_CTRL 0x6A (I2C_MST_EN bit 5; the reset bits 2:0 self-clear), INT_PIN_CFG 0x37
//     (I2C_BYPASS_EN bit 1): bypass_open() when I2C_BYPASS_EN = 1 and I2C_MST_EN = 0, AND the chip
//     is awake and plugged. tilt.md section 1 marks bypass while asleep UNCONFIRMED; the sim takes
//     the strict reading (asleep: closed), so a driver that works here keeps the MPU awake and
//     works on either kind of real chip.
//   - other registers 0x00..0x75 keep what is written (read-only: the self-test codes, INT_STATUS,
//     the data and EXT_SENS_DATA, FIFO_COUNT, WHO_AM_I); 0x76..0x7F and beyond read 0. The register
//     pointer auto-increments over the whole map, except at FIFO_R_W.
#pragma once

#include "magcald/sim/sim_accelerometer.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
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
    // The default chip temperature: a warm-up from power-on, T = end - (end - start) exp(-t / tau).
    static constexpr double kWarmUpStartC = 25.0, kWarmUpEndC = 35.0, kWarmUpSeconds = 600.0;
    static constexpr std::size_t kFifoBytesMpu6050 = 1024, kFifoBytesMpu6500 = 512;

    // The chip temperature (C) as a function of its seconds.
    using Temperature = std::function<double(double seconds)>;
    static double warm_up_temperature_c(double seconds);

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

    // The chip temperature: a function of the chip's seconds (empty: the default warm-up), or a
    // fixed value. Samples due before the change see the old one.
    void set_temperature(Temperature temperature);
    void set_temperature_c(double celsius);
    double temperature_c_at(double seconds) const;

    // The FIFO: its capacity for this variant, its content now (no side effects), whether
    // samples are being written to it, and the fault: it fills up and overflows now (nothing
    // when it is not being written).
    std::size_t fifo_capacity() const;
    std::size_t fifo_size() const { return fifo_.size(); }
    bool fifo_writing() const;
    void force_fifo_overflow();

    static std::uint8_t who_am_i(AccelModel variant);
    static double lsb_per_g(int afs_sel);
    static double lsb_per_dps(int fs_sel);
    static double bandwidth_hz(int dlpf_cfg);       // the accelerometer's
    static double gyro_bandwidth_hz(int dlpf_cfg);
    // TEMP_OUT for a temperature, and back, for a variant (rounded, saturated).
    static std::int16_t temperature_raw(AccelModel variant, double celsius);
    static double temperature_of_raw(AccelModel variant, std::int16_t raw);
    // FT of S7 section 4.1 for a 5-bit code, counts at the 8 g range (0 for code 0).
    static double factory_trim_counts(int code);

private:
    void advance() override;
    void power_on_reset() override;
    std::uint8_t read_at(std::uint8_t reg) override;
    void write_at(std::uint8_t reg, std::uint8_t value) override;
    std::uint8_t next_register(std::uint8_t reg) const override;
    void land(std::chrono::nanoseconds at);
    void restart_sampling();
    std::size_t fifo_frame_bytes() const;
    void push_fifo_frame();
    void push_fifo(std::uint8_t byte);
    std::uint8_t pop_fifo();
    std::uint8_t read_fifo_count(bool high);

    AccelModel variant_;
    std::array<std::uint8_t, 0x80> registers_{};  // as written (configuration)
    std::array<std::int16_t, 7> data_{};          // accel X Y Z, temperature, gyro X Y Z
    bool data_ready_ = false;
    std::optional<std::chrono::nanoseconds> schedule_origin_;  // awake: the sample boundaries count from here
    std::optional<std::chrono::nanoseconds> last_sample_;
    Temperature temperature_;  // empty: warm_up_temperature_c

    std::deque<std::uint8_t> fifo_;
    bool fifo_overflow_ = false;
    std::uint8_t fifo_last_read_ = 0;
    std::optional<std::uint16_t> fifo_count_latch_;  // by a read of FIFO_COUNT_H, for FIFO_COUNT_L
};

}  // namespace magcald::sim
