// Opens the I2C device a command names: a real bus, or the built-in simulated board.
#pragma once

#include "magcald/i2c/device.hpp"
#include "magcald/io/demo_sim.hpp"
#include "magcald/sim/sim_board.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace magcald::io {

// "sim" / "sim:hmc5883l" / "sim:qmc5883l" / "sim:gy271" / "sim:gy87" / "sim:gy85" give a view at
// `address` of the demo board (see io/demo_sim.hpp: MAGCALD_SIM_SEED, MAGCALD_SIM_CONTROL;
// sim::simulated_board) carrying those chips: it answers only at the chips' addresses (0x1e or
// 0x0d; an MPU at 0x68, an ADXL345 at 0x53; a GY-87's 0x1e only with the MPU's bypass open),
// other addresses fail with EREMOTEIO like an unacknowledged address. Anything else is a Linux
// i2c-dev path such as /dev/i2c-1.
// Throws i2c::BusError (real bus) or ParseError (a bad MAGCALD_SIM_SEED, an unknown sim: chip).
std::unique_ptr<i2c::Device> open_i2c_device(const std::string& path, std::uint8_t address);

// The process's demo board for a simulated device name (nullptr for a real path). The first
// call for a name makes the board; `spin_deg_per_s` then replaces the demo's slow turn
// (calibrate holds it still: 0, and the hands move it).
std::shared_ptr<sim::SimBoard> demo_board(const std::string& name, std::optional<double> spin_deg_per_s = std::nullopt);

// The wait a driver's read() should use for the device `name`: on a simulated one whose time
// runs faster (MAGCALD_SIM_SPEED) the wait cut by that factor, else empty (a real sleep).
Sleeper demo_sleeper(const std::string& name);

}  // namespace magcald::io
