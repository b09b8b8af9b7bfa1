#include "magcald/core/chip_model.hpp"

#include "magcald/core/text.hpp"

#include <array>
#include <utility>

namespace magcald {
namespace {

constexpr std::array<std::pair<ChipModel, std::string_view>, 2> kChipNames{{
    {ChipModel::Hmc5883l, "HMC5883L"},
    {ChipModel::Qmc5883l, "QMC5883L"},
}};

}  // namespace

std::string_view chip_name(ChipModel chip) {
    for (const auto& [model, name] : kChipNames)
        if (model == chip) return name;
    return "unknown";
}

std::optional<ChipModel> parse_chip_name(std::string_view text) {
    for (const auto& [model, name] : kChipNames)
        if (to_lower(name) == to_lower(text)) return model;
    return std::nullopt;
}

std::string known_chip_names() {
    std::string names;
    for (const auto& entry : kChipNames) names += (names.empty() ? "" : ", ") + std::string(entry.second);
    return names;
}

}  // namespace magcald
