// What the control channel steers: one simulated chip, or a board that carries one of two
// chips (SimBoard). The simulated chips implement it with their own methods.
#pragma once

#include "magcald/core/chip_model.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cerrno>
#include <cstdint>
#include <functional>

namespace magcald::sim {

class SimTarget {
public:
    using Motion = std::function<Eigen::Quaterniond(double seconds)>;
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
};

}  // namespace magcald::sim
