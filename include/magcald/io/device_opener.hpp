// Opens the I2C device a command names: a real bus, or the built-in simulator.
#pragma once

#include "magcald/i2c/device.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace magcald::io {

// "sim" gives the demo simulated HMC5883L (see io/demo_sim.hpp: MAGCALD_SIM_SEED,
// MAGCALD_SIM_CONTROL; it answers only at address 0x1e, other addresses fail with EREMOTEIO
// like an unacknowledged address); anything else is a Linux i2c-dev path such as /dev/i2c-1.
// Throws i2c::BusError (real bus) or ParseError (a bad MAGCALD_SIM_SEED).
std::unique_ptr<i2c::Device> open_i2c_device(const std::string& path, std::uint8_t address);

}  // namespace magcald::io
