#include "magcald/chip/sensor.hpp"

#include "magcald/chip/probe_read.hpp"
#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <cerrno>

namespace magcald::chip {

Sensor::Sensor(std::unique_ptr<i2c::Device> device, std::unique_ptr<Magnetometer> chip)
    : device_(std::move(device)), chip_(std::move(chip)) {}

Sensor::~Sensor() = default;

Sensor Sensor::find(const DeviceOpener& open, const ChipChoice& choice) {
    std::string tried;  // "at 0x1e (HMC5883L): ...; at 0x0d (QMC5883L): ..."
    bool something_answered = false;
    int last_errno = ENXIO;
    for (const auto& [model, address] : probe_order(choice)) {
        std::string why_not;
        try {
            std::unique_ptr<i2c::Device> device = open(address);
            if (auto chip = probe_chip(model, *device, address, &why_not)) return Sensor(std::move(device), std::move(chip));
            something_answered = true;
        } catch (const i2c::BusError& e) {
            // A missing node or adapter is the same at every address: say it once, as it is.
            if (!nothing_acknowledged(e.error_number())) throw;
            last_errno = e.error_number();
            why_not = e.what();
        }
        tried += fmt::format("{}{} at {:#04x}: {}", tried.empty() ? "" : "; ", chip_name(model), address, why_not);
    }
    const std::string message =
        fmt::format("no supported magnetometer found (Chip={}); tried {}", describe_choice(choice), tried);
    if (something_answered) throw Error(message);
    throw i2c::BusError(message, last_errno);
}

}  // namespace magcald::chip
