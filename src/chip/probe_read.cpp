#include "magcald/chip/probe_read.hpp"

#include <fmt/format.h>

#include <cerrno>

namespace magcald::chip {

bool nothing_acknowledged(int error_number) { return error_number == ENXIO || error_number == EREMOTEIO; }

void read_probe_registers(i2c::Device& device, std::uint8_t first, std::span<std::uint8_t> out,
                          std::string_view address_hint) {
    try {
        device.read_registers(first, out);
    } catch (const i2c::BusError& error) {
        if (!nothing_acknowledged(error.error_number())) throw;
        throw i2c::BusError(fmt::format("{}; no device acknowledged: check wiring and power; note that {}",
                                        error.what(), address_hint),
                            error.error_number());
    }
}

}  // namespace magcald::chip
