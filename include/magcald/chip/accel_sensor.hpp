// An accelerometer found on the bus: the I2C device and the driver that talks to it, owned
// together (as chip::Sensor owns the magnetometer's), and the MPU's bypass that GY-86/GY-87
// boards need before their magnetometer answers.
#pragma once

#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/probe.hpp"
#include "magcald/i2c/device.hpp"

#include <memory>
#include <optional>
#include <string>

namespace magcald::chip {

// What looking for an accelerometer found.
struct AccelSearch {
    std::string tried;        // "0x68: nothing answered; 0x53: DEVID reads 0x00 ..."
    bool all_silent = true;   // nothing acknowledged any address (no accelerometer on the bus)
};

class AccelSensor {
public:
    // Probes the addresses `choice` allows (accel_probe_order) and takes the first chip that
    // answers rightly; nullopt with what was tried in *search when none does. A missing bus
    // node (ENOENT) propagates as i2c::BusError.
    static std::optional<AccelSensor> find(const DeviceOpener& open, const AccelChoice& choice, AccelSearch* search);

    AccelSensor(AccelSensor&&) noexcept = default;
    AccelSensor& operator=(AccelSensor&&) noexcept = default;
    ~AccelSensor();

    AccelModel model() const { return chip_->model(); }
    std::uint8_t address() const { return chip_->address(); }
    Accelerometer& chip() { return *chip_; }
    // The chip's gyroscope (an MPU); nullptr for one without (an ADXL345).
    Imu* imu() { return chip_->imu(); }
    i2c::Device& device() const { return *device_; }
    std::string description() const { return device_->description(); }

private:
    AccelSensor(std::unique_ptr<i2c::Device> device, std::unique_ptr<Accelerometer> chip);
    static std::optional<AccelSensor> find_noting(const DeviceOpener& open, const AccelChoice& choice,
                                                  AccelSearch& found);

    std::unique_ptr<i2c::Device> device_;  // declared first: destroyed after the driver
    std::unique_ptr<Accelerometer> chip_;
};

// Opens the I2C bypass of an MPU that answers at 0x68 or 0x69 (or at `choice`'s address when
// it names an MPU), whatever accelerometer `choice` wants: the magnetometer behind it needs it
// (GY-86/GY-87). Returns what it did ("the I2C bypass of the MPU6050 at 0x68 is on
// ...") or why a bus error kept it shut ("cannot open the I2C bypass ..."); empty when no MPU
// answered. An error that is not the bus's (the device cannot be opened at all) propagates.
std::string open_mpu_bypass(const DeviceOpener& open, const AccelChoice& choice);

// "auto", "none", "MPU6050", "ADXL345 at 0x1d": an accelerometer choice in words.
std::string describe_accel_choice(const AccelChoice& choice);

}  // namespace magcald::chip
