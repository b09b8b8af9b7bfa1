#include "magcald/chip/probe.hpp"

#include "magcald/chip/hmc5883l/hmc5883l_magnetometer.hpp"
#include "magcald/chip/qmc5883l/qmc5883l_magnetometer.hpp"

#include <fmt/format.h>

namespace magcald::chip {

std::uint8_t default_address(ChipModel model) {
    return model == ChipModel::Qmc5883l ? Qmc5883l::kAddress : Hmc5883l::kAddress;
}

std::string describe_choice(const ChipChoice& choice) {
    std::string text = choice.model ? std::string(chip_name(*choice.model)) : std::string("auto");
    if (choice.address) text += fmt::format(" at {:#04x}", *choice.address);
    return text;
}

std::vector<std::pair<ChipModel, std::uint8_t>> probe_order(const ChipChoice& choice) {
    std::vector<std::pair<ChipModel, std::uint8_t>> order;
    for (ChipModel model : {ChipModel::Hmc5883l, ChipModel::Qmc5883l}) {
        if (choice.model && *choice.model != model) continue;
        order.emplace_back(model, choice.address.value_or(default_address(model)));
    }
    return order;
}

void validate_settings(ChipModel model, const MeasurementSettings& settings) {
    if (model == ChipModel::Qmc5883l)
        Qmc5883lMagnetometer::settings_for(settings);
    else
        Hmc5883lMagnetometer::settings_for(settings);
}

double max_sample_rate_hz(ChipModel model) {
    return model == ChipModel::Qmc5883l ? Qmc5883lMagnetometer::kMaxSampleRateHz : Hmc5883lMagnetometer::kMaxSampleRateHz;
}

std::unique_ptr<Magnetometer> probe_chip(ChipModel model, i2c::Device& device, std::uint8_t address,
                                         std::string* why_not) {
    switch (model) {
    case ChipModel::Hmc5883l:
        if (auto driver = Hmc5883l::probe(device)) return std::make_unique<Hmc5883lMagnetometer>(std::move(*driver), address);
        if (why_not) *why_not = Hmc5883l::probe_error(device);
        return nullptr;
    case ChipModel::Qmc5883l:
        if (auto driver = Qmc5883l::probe(device)) return std::make_unique<Qmc5883lMagnetometer>(std::move(*driver), address);
        if (why_not) *why_not = Qmc5883l::probe_error(device);
        return nullptr;
    }
    return nullptr;
}

}  // namespace magcald::chip
