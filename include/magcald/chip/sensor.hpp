// A sensor: the I2C device and the chip driver that talks to it, owned together. The driver
// keeps a pointer to the device; owning both in one move-only object makes "the device
// outlives the driver" a fact of the type, not a comment (the device sits on the heap, so
// moving the Sensor moves the pointer to it and the driver's pointer stays valid).
#pragma once

#include "magcald/chip/hmc5883l.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/i2c/device.hpp"

#include <memory>
#include <optional>
#include <string>

namespace magcald::chip {

class Sensor {
public:
    // Probes `device` for the chip and, when it is there, takes the device. nullopt when
    // another chip (or garbage) answers: then the device stays with the caller (to retry on)
    // and *why_not (if given) holds the words, the bytes read and a hint. A bus error
    // propagates as i2c::BusError.
    static std::optional<Sensor> probe(std::unique_ptr<i2c::Device>& device, std::string* why_not = nullptr,
                                       Hmc5883l::Sleeper sleeper = {});
    // probe(), throwing magcald::Error with the words when the chip is not there.
    static Sensor open(std::unique_ptr<i2c::Device> device, Hmc5883l::Sleeper sleeper = {});

    Sensor(Sensor&&) noexcept = default;
    Sensor& operator=(Sensor&&) noexcept = default;
    Sensor(const Sensor&) = delete;
    Sensor& operator=(const Sensor&) = delete;

    // Ends the sensor and gives its device back (to probe again on the same open node).
    static std::unique_ptr<i2c::Device> into_device(Sensor&& sensor) { return std::move(sensor.device_); }

    ChipModel model() const { return ChipModel::Hmc5883l; }
    Hmc5883l& driver() { return driver_; }
    const Hmc5883l& driver() const { return driver_; }
    i2c::Device& device() const { return *device_; }
    std::string description() const { return device_->description(); }

private:
    Sensor(std::unique_ptr<i2c::Device> device, Hmc5883l driver);

    std::unique_ptr<i2c::Device> device_;  // declared first: destroyed after the driver
    Hmc5883l driver_;
};

}  // namespace magcald::chip
