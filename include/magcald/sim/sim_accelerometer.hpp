// What the simulated accelerometers (SimMpu6050, SimAdxl345) share: the body they ride (a pose,
// fixed or moving, and a linear acceleration, both functions of the sim's seconds), the sensor
// model, the clock, the register pointer and the faults. Each chip adds its registers.
//
// Like the magnetometers, a chip measures lazily: at each transaction it lands the sample of the
// latest instant it would have sampled at, so tests on a hand-driven clock are deterministic.
// Faults as the magnetometers': fail the next N transactions with an errno; unplug (every
// transaction fails) / replug (a power cycle: the registers' power-on values).
#pragma once

#include "magcald/core/accel_model.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"  // Clock
#include "magcald/sim/sim_target.hpp"    // Motion

#include <Eigen/Geometry>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

namespace magcald::sim {

class SimAccelerometer : public i2c::Device {
public:
    using Clock = SimHmc5883l::Clock;
    using Motion = SimTarget::Motion;
    using Acceleration = SimTarget::Acceleration;

    // What the body really does now, for tests.
    struct Truth {
        double seconds = 0;                                            // on the sim's clock
        Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body to world
        Eigen::Vector3d linear_acceleration_g = Eigen::Vector3d::Zero();  // world frame
        Eigen::Vector3d specific_force_g = Eigen::Vector3d::UnitZ();      // body frame, before any sensor error
        Eigen::Vector3d angular_rate_dps = Eigen::Vector3d::Zero();       // body frame, right hand
        double pitch_deg = 0, roll_deg = 0;                               // of the true specific force
    };

    // `epoch`: the clock reading the chip's seconds count from (default: the clock's now), so
    // chips on one board share one time line and one motion.
    SimAccelerometer(AccelSensorModel model, Clock clock, std::string description,
                     std::optional<std::chrono::nanoseconds> epoch = std::nullopt);

    // i2c::Device: one transaction each (faults and the pre-transaction hook apply). The register
    // pointer auto-increments, so a block read returns consecutive registers.
    void write_register(std::uint8_t reg, std::uint8_t value) final;
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) final;
    std::string description() const override { return description_; }
    // The other SMBus shapes, one transaction each: moving the pointer only, reading one byte.
    void set_pointer(std::uint8_t reg);
    std::uint8_t read_byte();

    virtual AccelModel chip() const = 0;
    virtual std::uint8_t address() const = 0;
    // Inspection without side effects, for tests.
    virtual std::uint8_t peek(std::uint8_t reg) const = 0;
    long samples() const { return samples_; }

    // The body: a fixed orientation (clears any motion), a motion, a linear acceleration (world
    // frame, g; empty: none). Samples due before a change see the old body.
    void set_orientation(const Eigen::Quaterniond& body_to_world);
    void set_motion(Motion motion);
    void set_acceleration(Acceleration acceleration);
    double seconds() const;
    Truth truth() const;  // now
    Truth truth_at(double seconds) const;
    AccelSensorModel& sensor() { return model_; }
    // 1 = the model's noise, 0 = noiseless (exact register values for tests): the
    // accelerometer's and the gyroscope's alike.
    void set_noise_scale(double scale) { noise_scale_ = scale; }

    // Faults.
    void fail_next(int transactions, int error_number);
    void unplug(int error_number = ENXIO) { faults_.unplug(error_number); }
    void replug();  // a power cycle
    bool plugged() const { return faults_.plugged(); }
    void set_before_transaction(std::function<void()> hook) { before_transaction_ = std::move(hook); }

protected:
    std::chrono::nanoseconds now() const { return clock_() - epoch_; }
    static double seconds_of(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }
    // One noisy reading (g, the chip's frame) at `seconds`, with the chip's own added force and
    // the noise of its low-pass bandwidth.
    Eigen::Vector3d sample_g(double seconds, const Eigen::Vector3d& chip_force_g, double bandwidth_hz);
    // One noisy gyro reading (deg/s, the chip's frame: M applied, the gyro shares the die) at
    // `seconds` and a chip temperature, with the noise of its low-pass bandwidth.
    Eigen::Vector3d sample_dps(double seconds, double temperature_c, double bandwidth_hz);
    // Where the register pointer goes after an access to `reg` (auto-increment; a chip may hold
    // it, as the MPU6050 does on its FIFO port).
    virtual std::uint8_t next_register(std::uint8_t reg) const { return static_cast<std::uint8_t>(reg + 1); }

    // The chip's part: land the samples due by now, the power-on register values, a register's
    // read (with its side effects) and write.
    virtual void advance() = 0;
    virtual void power_on_reset() = 0;
    virtual std::uint8_t read_at(std::uint8_t reg) = 0;
    virtual void write_at(std::uint8_t reg, std::uint8_t value) = 0;

    long samples_ = 0;
    std::uint8_t pointer_ = 0;

private:
    void begin_transaction(const std::function<std::string()>& what);
    Eigen::Quaterniond orientation_at(double seconds) const;
    Eigen::Vector3d acceleration_at(double seconds) const;

    AccelSensorModel model_;
    Clock clock_;
    std::chrono::nanoseconds epoch_;
    std::string description_;
    Motion motion_;
    Acceleration acceleration_;
    Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
    double noise_scale_ = 1.0;

    BusFaults faults_;
    std::function<void()> before_transaction_;
};

}  // namespace magcald::sim
