#include "magcald/service/published_state.hpp"

#include <array>
#include <utility>

namespace magcald::service {

std::string_view state_name(SensorState state) {
    static constexpr std::array<std::pair<SensorState, std::string_view>, 6> kNames{{
        {SensorState::Starting, "starting"},
        {SensorState::Running, "running"},
        {SensorState::Disturbed, "disturbed"},
        {SensorState::NoDevice, "no-device"},
        {SensorState::DeviceError, "device-error"},
        {SensorState::Saturated, "saturated"},
    }};
    for (const auto& [value, name] : kNames)
        if (value == state) return name;
    return "unknown";
}

std::string_view declination_source_name(DeclinationSource source) {
    static constexpr std::array<std::pair<DeclinationSource, std::string_view>, 3> kNames{{
        {DeclinationSource::Config, "config"},
        {DeclinationSource::Model, "model"},
        {DeclinationSource::Fallback, "fallback"},
    }};
    for (const auto& [value, name] : kNames)
        if (value == source) return name;
    return "unknown";
}

}  // namespace magcald::service
