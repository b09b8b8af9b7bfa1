// A register-level simulated HMC5883L behind the I2C device interface, driven by SensorModel.
//
// What it models (shared hmc5883l.md): the 13 registers; a register pointer that auto-increments
// (after 0x08 back to 0x03, so bursts re-read the data; after 0x0C to 0x00; invalid addresses
// read 0 and writes to them are ignored); ID 'H','4','3'; modes (continuous: first data set
// 2/f_DO after a mode/config write, then one every 1/f_DO; single: one measurement 6 ms after the
// mode write, then idle, the mode register reading 0x03; idle); the gain table, with the first
// measurement after a gain change still taken at the old gain; -4096 on an axis outside
// -2048..2047; self-test bias (about 1.16 G on X/Y and 1.08 G on Z, the register holding the bias
// only, -4096 when ambient + bias over-ranges); RDY (set when a new data set lands, cleared once
// all six data bytes were read or a mode/config write restarts measuring) and LOCK (set by a
// partial data read or a read of the mode register; freezes the data registers; cleared by
// reading all six, or by a mode or CRA write).
//
// Time comes from an injectable clock, so tests are deterministic; measurements are made
// lazily at the instants they would have happened. Fault injection: failing the next N
// transactions with an errno, unplugging (every transaction fails with ENXIO), a different ID.
#pragma once

#include "magcald/i2c/device.hpp"
#include "magcald/sim/bus_faults.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_target.hpp"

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

class SimHmc5883l : public i2c::Device, public SimTarget {
public:
    // Monotonic time; only differences matter.
    using Clock = std::function<std::chrono::nanoseconds()>;
    static Clock steady_clock();
    using Motion = SimTarget::Motion;

    // What the simulated body really does, for tests.
    struct Truth {
        double seconds = 0;                  // on the sim's clock, since construction
        Eigen::Quaterniond orientation;      // body to world
        Eigen::Vector3d body_field_ut;       // true field in the body frame (any disturbance included), before any sensor error
        double heading_deg = 0;              // where body x points, clockwise from north, [0, 360)
    };

    // The chip's fixed 7-bit address (datasheet p.12). The simulator keeps its own copy of this
    // and of every other chip fact rather than using the driver's: it is the driver's test oracle.
    static constexpr std::uint8_t kAddress = 0x1E;
    static constexpr std::array<std::uint8_t, 3> kHmcId{'H', '4', '3'};
    // What a QMC5883L holds at 0x0A..0x0C after its usual init (control 2, SET/RESET period,
    // the reserved 0x0C that ArduPilot checks): a register-incompatible chip.
    static constexpr std::array<std::uint8_t, 3> kQmcId{0x00, 0x01, 0x01};

    explicit SimHmc5883l(SensorModel model, Clock clock = {}, std::string description = "simulated HMC5883L");

    // i2c::Device: one transaction each (faults and the pre-transaction hook apply).
    void write_register(std::uint8_t reg, std::uint8_t value) override;
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override;
    std::string description() const override { return description_; }

    // The other SMBus shapes, one transaction each: moving the pointer only (a write of the
    // register number), and reading one byte at the pointer.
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

    // Faults.
    void fail_next(int transactions, int error_number) override;
    void unplug(int error_number = ENXIO) override;
    void replug() override;
    bool plugged() const { return faults_.plugged(); }
    void set_id(const std::array<std::uint8_t, 3>& id) override { id_ = id; }
    void select_chip(ChipModel chip) override { id_ = chip == ChipModel::Qmc5883l ? kQmcId : kHmcId; }
    void hold_data(bool on) override { data_held_ = on; }
    const std::array<std::uint8_t, 3>& id() const { return id_; }
    // A strong magnet nearby: every measured axis over-ranges (-4096).
    void set_forced_overflow(bool on) override { forced_overflow_ = on; }

    // Runs before every transaction (the control channel hooks in here).
    void set_before_transaction(std::function<void()> hook) { before_transaction_ = std::move(hook); }

    // Inspection without side effects, for tests.
    std::uint8_t peek(std::uint8_t reg) const;
    long measurements() const { return measurements_; }

private:
    std::chrono::nanoseconds now() const { return clock_() - epoch_; }
    // `what` describes the transaction for an injected fault's message; it is only called
    // then, so a healthy transaction formats nothing.
    void begin_transaction(const std::function<std::string()>& what);
    void advance();
    void measure(std::chrono::nanoseconds at, int gain_code);
    void restart_measuring();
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
    std::uint8_t config_a_ = 0x10, config_b_ = 0x20, mode_ = 0x01;
    std::array<std::int16_t, 3> data_{};  // chip order X, Z, Y
    bool ready_ = false, lock_ = false;
    std::uint8_t data_bytes_read_ = 0;    // bit i: data register 0x03 + i read since the last update
    std::uint8_t pointer_ = 0;
    int measuring_gain_code_ = 1;         // the gain the next measurement uses
    std::optional<std::chrono::nanoseconds> next_measurement_;
    long measurements_ = 0;

    // Faults.
    BusFaults faults_;
    std::array<std::uint8_t, 3> id_ = kHmcId;
    bool forced_overflow_ = false;
    bool data_held_ = false;
    std::function<void()> before_transaction_;
};

// The gain table (LSB/gauss) by GN code, and the typical continuous output rate by DO code.
double sim_gain_lsb_per_gauss(int gain_code);
double sim_rate_hz(int rate_code);
// Where body x points, clockwise from north, [0, 360), for a body-to-world orientation.
double heading_of(const Eigen::Quaterniond& body_to_world);

}  // namespace magcald::sim
