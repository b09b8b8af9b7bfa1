// A probe's first read: the chip's identification registers in one block read. When nothing
// acknowledges the address the error says so and adds the driver's hint about which chip
// answers where (`i2cdetect`), so a wrong address is told apart from a wrong chip. Every
// driver's probe shares it.
#pragma once

#include "magcald/i2c/device.hpp"

#include <cstdint>
#include <span>
#include <string_view>

namespace magcald::chip {

// ENXIO or EREMOTEIO: nothing acknowledged the address.
bool nothing_acknowledged(int error_number);

// out.size() registers from `first` in ONE read; a NACK is rethrown as i2c::BusError (same
// errno) with "no device acknowledged: check wiring and power; note that <address_hint>".
void read_probe_registers(i2c::Device& device, std::uint8_t first, std::span<std::uint8_t> out,
                          std::string_view address_hint);

}  // namespace magcald::chip
