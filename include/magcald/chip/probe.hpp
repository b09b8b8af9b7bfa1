// Finding the chip: which driver talks to what answers on the bus. Chip=auto probes the
// HMC5883L's address (0x1e, identification "H43") first, then the QMC5883L's (0x0d, chip ID
// 0xff); a fixed chip or address narrows the search. Nothing found names every address tried
// and what answered there.
#pragma once

#include "magcald/chip/magnetometer.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/i2c/device.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace magcald::chip {

struct ChipChoice {
    std::optional<ChipModel> model;      // nullopt: auto
    std::optional<std::uint8_t> address; // nullopt: the chip's own address
    bool operator==(const ChipChoice&) const = default;
};

// "auto", "HMC5883L", "QMC5883L at 0x0e".
std::string describe_choice(const ChipChoice& choice);

// The chip's fixed address (0x1e / 0x0d).
std::uint8_t default_address(ChipModel model);

// (chip, address) pairs probed for a choice, in order.
std::vector<std::pair<ChipModel, std::uint8_t>> probe_order(const ChipChoice& choice);

// The driver's rules for `model`: throws magcald::Error naming the values that chip allows.
void validate_settings(ChipModel model, const MeasurementSettings& settings);
// The largest sample rate the chip keeps up with (Hz).
double max_sample_rate_hz(ChipModel model);

// Opens the bus at one address; throws i2c::BusError when it cannot.
using DeviceOpener = std::function<std::unique_ptr<i2c::Device>(std::uint8_t address)>;

// The driver for `model` when `device` holds that chip; nullopt (with the words in *why_not)
// when something else answers. A NACK propagates as i2c::BusError.
std::unique_ptr<Magnetometer> probe_chip(ChipModel model, i2c::Device& device, std::uint8_t address,
                                         std::string* why_not);

}  // namespace magcald::chip
