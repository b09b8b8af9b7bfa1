// What the control channel steers: one simulated chip, or a board that carries one of two
// magnetometers and perhaps an accelerometer (SimBoard). The simulated chips implement it with
// their own methods; a lone magnetometer carries no accelerometer, so the accelerometer's
// commands throw there (the defaults below).
#pragma once

#include "magcald/core/accel_model.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/core/error.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cerrno>
#include <cstdint>
#include <functional>
#include <optional>

namespace magcald::sim {

class SimTarget {
public:
    using Motion = std::function<Eigen::Quaterniond(double seconds)>;
    // The body's linear acceleration in the world frame (g) as a function of the sim's seconds.
    using Acceleration = std::function<Eigen::Vector3d(double seconds)>;
    // A stray field added to the world field (world frame, uT) as a function of the sim's seconds.
    using FieldDisturbance = std::function<Eigen::Vector3d(double seconds)>;
    // The chip temperature (C) as a function of the sim's seconds.
    using Temperature = std::function<double(double seconds)>;
    virtual ~SimTarget() = default;

    virtual void set_orientation(const Eigen::Quaterniond& body_to_world) = 0;
    virtual void set_motion(Motion motion) = 0;
    virtual double seconds() const = 0;
    virtual SensorModel& model() = 0;
    virtual void fail_next(int transactions, int error_number) = 0;
    virtual void unplug(int error_number = ENXIO) = 0;
    virtual void replug() = 0;
    virtual void set_forced_overflow(bool on) = 0;
    // The chip stops delivering data sets (data ready stays low) until released.
    virtual void hold_data(bool on) = 0;
    // `chip hmc5883l|qmc5883l`: a board swaps the chip it carries; a lone simulated HMC5883L
    // only changes what its ID registers read (another chip answering at 0x1e).
    virtual void select_chip(ChipModel chip) = 0;
    // `field UT INCL`: a new world field, the sensor's errors kept.
    virtual void set_field(const WorldField& field) {
        SensorModel& m = model();
        m = SensorModel(field, m.errors(), m.gain(), 0x5eed);
    }
    // `id XX YY ZZ`: the HMC5883L's identification registers.
    virtual void set_id(const std::array<std::uint8_t, 3>& id) = 0;
    // `scenario`: a world-frame stray field on top of the world field, for every magnetometer
    // (empty: none). Measurements due before the change see the old one.
    virtual void set_field_disturbance(FieldDisturbance disturbance) = 0;

    // `accel mpu6050|mpu6500|mpu9250|adxl345|none`: the board carries that accelerometer now.
    virtual void select_accel(std::optional<AccelModel>) { no_accelerometer(); }
    // `board gy271|gy87|gy85`: a board swap; every chip powers up. The accelerometer it carries,
    // and whether the magnetometer answers only through the MPU's bypass (GY-87).
    virtual void select_board(std::optional<AccelModel>, bool /*magnetometer_behind_bypass*/) { no_accelerometer(); }
    // `accelerate` / `shake`: the body's linear acceleration (empty: none).
    virtual void set_acceleration(const Acceleration&) { no_accelerometer(); }
    // `accel-mount ROLL PITCH YAW`: the accelerometer sits turned by `rotation` on the board
    // (its x along the rotation's first column, in the body frame), on top of its small seeded
    // misalignment: what a calibration on the faces must find and name.
    virtual void set_accel_mount(const Eigen::Matrix3d& /*rotation*/) { no_accelerometer(); }
    // `temperature C|warmup`: the MPU's chip temperature (empty: its default warm-up).
    virtual void set_temperature(const Temperature&) { no_accelerometer(); }
    // `fifo-overflow`: the MPU's FIFO fills up and overflows now (if it is being written).
    virtual void force_fifo_overflow() { no_accelerometer(); }

protected:
    [[noreturn]] static void no_accelerometer() {
        throw ParseError("the simulated HMC5883L alone carries no accelerometer (use --device sim:gy87)");
    }
};

}  // namespace magcald::sim
