// A register-level simulated QST QMC5883L behind the I2C device interface, driven by the same
// SensorModel, clock and motion as SimHmc5883l (shared qmc5883l.md; "p." = datasheet v1.0 page).
//
// What it models:
//   - registers 0x00..0x0D (p.16 Table 13): X Y Z little-endian; status DRDY/OVL/DOR; TOUT;
//     control 1 (OSR RNG ODR MODE, all eight bits kept); control 2 (SOFT_RST, ROL_PNT, INT_ENB;
//     the blank bits 5:1 read 0); SET/RESET period (stored, no effect); 0x0C reads 0x01 (reserved
//     in the datasheet; the value ArduPilot checks on real chips); chip ID 0xFF. Other addresses
//     read 0; writes to them and to read-only registers are ignored.
//   - power-on / soft reset: every register to 0 (standby); for kPowerOnTime (POR <= 350 us,
//     p.9) every transaction is NACKed (EREMOTEIO): the sheet does not say what the chip does
//     on the bus before it is ready. Construction counts as long powered (ready at once).
//   - continuous mode: one data set every 1/ODR (10/50/100/200 Hz), the first one period after
//     any control 1 write that leaves MODE = continuous (the sheet gives no start-up latency).
//     Reserved MODE codes measure nothing; reserved RNG codes use bit 4 alone.
//   - gain 12000 LSB/G at 2 G, 3000 LSB/G at 8 G (p.3); values outside int16 saturate at
//     -32768 / +32767 and set OVL (p.16, p.17); OVL clears with the next in-range data set.
//   - DRDY: set when a data set lands; cleared by reading any of 0x00..0x05 (p.17) - so in a
//     block read 0x00..0x06 the trailing status byte already shows DRDY = 0.
//   - data lock (p.12): reading any of 0x00..0x04 freezes the data registers until 0x05 is read;
//     a data set that lands meanwhile is lost.
//   - DOR: set when a data set is lost - overwritten while DRDY was still set, or dropped by
//     the lock. Cleared when the status register is read. The datasheet says both "reading a
//     data register" (p.17) and "accessing 06H in the next read" (p.12); the p.12 reading is
//     modelled, so DOR survives a block read from 0x00 and shows in its status byte.
//   - pointer: auto-increments (p.15); with ROL_PNT, reading 0x06 wraps it back to 0x00
//     (p.18), so a read from 0x06 yields status, then X Y Z in one transaction.
//   - noise: white, 2 mG standard deviation (p.3 Table 2, "field resolution", at the 2 G range;
//     the OSR is not stated - taken as 512), the same in gauss at 8 G, scaled by sqrt(512/OSR)
//     (an assumption: the sheet only says a larger OSR gives less noise, p.17). It replaces the
//     model's noise_counts (counts at an HMC gain); the model's other errors apply unchanged.
//   - temperature: TOUT = round(100 LSB/degC x die temperature) + an offset (default 0),
//     updated with each data set; the real chip's offset is uncalibrated (p.3, p.17).
//
// Time comes from an injectable clock; measurements are made lazily at the instants they would
// have happened, so tests are deterministic. Fault injection as SimHmc5883l: failing the next N
// transactions with an errno, unplugging / replugging (a power cycle), forced overflow, and a
// hook run before every transaction.
#pragma once

#include "magcald/i2c/device.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"  // Clock, Motion, Truth, heading_of: shared with the HMC sim

#include <Eigen/Geometry>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

namespace magcald::sim {

class SimQmc5883l : public i2c::Device, public SimTarget {
public:
    using Clock = SimHmc5883l::Clock;
    using Motion = SimHmc5883l::Motion;
    using Truth = SimHmc5883l::Truth;

    static constexpr std::uint8_t kAddress = 0x0D;
    static constexpr std::uint8_t kChipId = 0xFF;
    static constexpr std::uint8_t kReserved0C = 0x01;
    static constexpr std::chrono::microseconds kPowerOnTime{350};
    static constexpr double kNoiseGaussAtOsr512 = 0.002;

    explicit SimQmc5883l(SensorModel model, Clock clock = {}, std::string description = "simulated QMC5883L");

    // i2c::Device: one transaction each (faults and the pre-transaction hook apply).
    void write_register(std::uint8_t reg, std::uint8_t value) override;
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override;
    std::string description() const override { return description_; }

    // The other SMBus shapes, one transaction each: moving the pointer only, reading one byte.
    void set_pointer(std::uint8_t reg);
    std::uint8_t read_byte();

    // Motion: a fixed orientation (clears any motion), or a function of the sim's seconds.
    void set_orientation(const Eigen::Quaterniond& body_to_world) override;
    void set_motion(Motion motion) override;
    // A world-frame stray field on top of the model's world field (empty: none).
    void set_field_disturbance(FieldDisturbance disturbance) override;
    double seconds() const override;
    Truth truth() const;  // now
    SensorModel& model() override { return model_; }

    // Environment and noise.
    // From now on: data sets due before see the old values (as for the orientation).
    void set_temperature_c(double celsius);
    void set_temperature_offset_counts(int counts);
    // 1 = the datasheet's noise, 0 = noiseless (exact register values for tests).
    void set_noise_scale(double scale) { noise_scale_ = scale; }
    // The noise standard deviation in gauss at an OSR code (0..3: 512, 256, 128, 64).
    static double noise_gauss(int oversampling_code);
    static double lsb_per_gauss(int range_code);  // bit 0 of the RNG code
    static double rate_hz(int rate_code);

    // Faults.
    void fail_next(int transactions, int error_number) override;
    void unplug(int error_number = ENXIO) override;
    void replug() override;  // a power cycle: registers to their power-on defaults, the POR window
    bool plugged() const { return faults_.plugged(); }
    // A strong magnet nearby: every axis saturates (toward its field's sign) and OVL is set.
    void set_forced_overflow(bool on) override;
    void hold_data(bool on) override { data_held_ = on; }
    // A lone QMC5883L cannot become another chip, nor has it HMC identification registers.
    void select_chip(ChipModel chip) override;
    void set_id(const std::array<std::uint8_t, 3>& id) override;
    void set_before_transaction(std::function<void()> hook) { before_transaction_ = std::move(hook); }

    // Inspection without side effects, for tests.
    std::uint8_t peek(std::uint8_t reg) const;
    long measurements() const { return measurements_; }

private:
    std::chrono::nanoseconds now() const { return clock_() - epoch_; }
    void begin_transaction(const std::string& what);
    void power_on_reset();
    void advance();
    void land(std::chrono::nanoseconds at);
    Eigen::Vector3d sample_counts();
    void restart_measuring();
    bool continuous() const { return (control1_ & 0x03) == 0x01; }
    int range_code() const { return (control1_ >> 4) & 0x03; }
    std::chrono::nanoseconds period() const;
    std::uint8_t read_at_pointer();
    void write_at(std::uint8_t reg, std::uint8_t value);
    Eigen::Quaterniond orientation_at(double seconds) const;
    Eigen::Vector3d disturbance_at(double seconds) const;

    SensorModel model_;
    Clock clock_;
    std::chrono::nanoseconds epoch_;
    std::string description_;
    Motion motion_;
    Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
    FieldDisturbance disturbance_;

    // Registers and chip state.
    std::uint8_t control1_ = 0, control2_ = 0, set_reset_period_ = 0;
    std::array<std::int16_t, 3> data_{};  // X Y Z
    std::int16_t temperature_raw_ = 0;
    bool ready_ = false, overflow_ = false, skipped_ = false, lock_ = false;
    std::uint8_t pointer_ = 0;
    std::optional<std::chrono::nanoseconds> next_measurement_;
    std::chrono::nanoseconds ready_for_bus_at_{0};  // end of the POR window
    long measurements_ = 0;

    // Environment.
    double temperature_c_ = 25.0;
    int temperature_offset_counts_ = 0;
    double noise_scale_ = 1.0;

    // Faults.
    BusFaults faults_;
    bool forced_overflow_ = false;
    bool data_held_ = false;
    std::function<void()> before_transaction_;
};

}  // namespace magcald::sim
