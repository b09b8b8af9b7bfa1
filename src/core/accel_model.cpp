#include "magcald/core/accel_model.hpp"

#include "magcald/core/text.hpp"

#include <array>
#include <utility>

namespace magcald {
namespace {

constexpr std::array<std::pair<AccelModel, std::string_view>, 4> kAccelNames{{
    {AccelModel::Mpu6050, "MPU6050"},
    {AccelModel::Mpu6500, "MPU6500"},
    {AccelModel::Mpu9250, "MPU9250"},
    {AccelModel::Adxl345, "ADXL345"},
}};

bool is_mpu(AccelModel model) { return model != AccelModel::Adxl345; }

}  // namespace

std::string_view accel_name(AccelModel model) {
    for (const auto& [candidate, name] : kAccelNames)
        if (candidate == model) return name;
    return "unknown";
}

std::optional<AccelModel> parse_accel_name(std::string_view text) {
    for (const auto& [model, name] : kAccelNames)
        if (to_lower(name) == to_lower(text)) return model;
    return std::nullopt;
}

std::string known_accel_names() {
    std::string names;
    for (const auto& entry : kAccelNames) names += (names.empty() ? "" : ", ") + std::string(entry.second);
    return names;
}

bool same_accel_family(AccelModel a, AccelModel b) { return a == b || (is_mpu(a) && is_mpu(b)); }

}  // namespace magcald
