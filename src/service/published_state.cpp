#include "magcald/service/published_state.hpp"

#include <array>
#include <utility>

namespace magcald::service {

std::string_view state_name(SensorState state) {
    static constexpr std::array<std::pair<SensorState, std::string_view>, 5> kNames{{
        {SensorState::Starting, "starting"},
        {SensorState::Running, "running"},
        {SensorState::NoDevice, "no-device"},
        {SensorState::DeviceError, "device-error"},
        {SensorState::Saturated, "saturated"},
    }};
    for (const auto& [value, name] : kNames)
        if (value == state) return name;
    return "unknown";
}

}  // namespace magcald::service
