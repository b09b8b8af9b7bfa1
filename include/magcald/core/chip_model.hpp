// Which magnetometer chip made a set of readings. A value the pure core can carry (in a
// calibration, in a sample) without knowing anything of the chip's registers: the drivers
// in src/chip/ own those facts.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace magcald {

enum class ChipModel { Hmc5883l, Qmc5883l };

// "HMC5883L": the spelling of config files, calibration files and the D-Bus Chip property.
std::string_view chip_name(ChipModel chip);
// Case-insensitive; nullopt for an unknown chip.
std::optional<ChipModel> parse_chip_name(std::string_view text);
// "HMC5883L, QMC5883L" (every known chip, for messages).
std::string known_chip_names();

}  // namespace magcald
