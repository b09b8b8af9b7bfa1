// A sensor: the I2C device and the chip driver that talks to it, owned together. The driver
// keeps a reference to the device; owning both in one move-only object makes "the device
// outlives the driver" a fact of the type (both sit on the heap, so moving the Sensor moves
// pointers only).
#pragma once

#include "magcald/chip/magnetometer.hpp"
#include "magcald/chip/probe.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/i2c/device.hpp"

#include <memory>
#include <string>

namespace magcald::chip {

class Sensor {
public:
    // Probes the addresses `choice` allows (probe_order) and takes the first chip that answers
    // rightly. Nothing found: throws i2c::BusError (with ENXIO when nothing acknowledged at
    // any address, or the open's own errno such as ENOENT for a missing node) or
    // magcald::Error (something answered, but not a supported chip), naming every address
    // tried and what answered there.
    static Sensor find(const DeviceOpener& open, const ChipChoice& choice);

    Sensor(Sensor&&) noexcept = default;
    Sensor& operator=(Sensor&&) noexcept = default;
    Sensor(const Sensor&) = delete;
    Sensor& operator=(const Sensor&) = delete;
    ~Sensor();

    ChipModel model() const { return chip_->model(); }
    std::uint8_t address() const { return chip_->address(); }
    Magnetometer& chip() { return *chip_; }
    const Magnetometer& chip() const { return *chip_; }
    i2c::Device& device() const { return *device_; }
    std::string description() const { return device_->description(); }

private:
    Sensor(std::unique_ptr<i2c::Device> device, std::unique_ptr<Magnetometer> chip);

    std::unique_ptr<i2c::Device> device_;  // declared first: destroyed after the driver
    std::unique_ptr<Magnetometer> chip_;
};

}  // namespace magcald::chip
