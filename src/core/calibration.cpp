#include "magcald/core/calibration.hpp"

#include <array>
#include <utility>

namespace magcald {
namespace {

// The one table of method names.
constexpr std::array<std::pair<CalibrationMethod, std::string_view>, 6> kMethodNames{{
    {CalibrationMethod::Identity, "identity"},
    {CalibrationMethod::Seed, "seed"},
    {CalibrationMethod::SixFace, "six-face"},
    {CalibrationMethod::Ellipsoid, "ellipsoid"},
    {CalibrationMethod::Hybrid, "hybrid"},
    {CalibrationMethod::Gravity, "gravity"},
}};

constexpr std::array<CalibrationMethod, 6> kAllMethods{CalibrationMethod::Identity, CalibrationMethod::Seed,
                                                       CalibrationMethod::SixFace, CalibrationMethod::Ellipsoid,
                                                       CalibrationMethod::Hybrid, CalibrationMethod::Gravity};

}  // namespace

std::string_view method_name(CalibrationMethod method) {
    for (const auto& [value, name] : kMethodNames)
        if (value == method) return name;
    return "unknown";
}

std::optional<CalibrationMethod> parse_method(std::string_view text) {
    for (const auto& [value, name] : kMethodNames)
        if (name == text) return value;
    return std::nullopt;
}

std::span<const CalibrationMethod> fit_methods() { return std::span(kAllMethods).subspan(1); }
std::span<const CalibrationMethod> all_methods() { return kAllMethods; }

std::string method_names(std::span<const CalibrationMethod> methods) {
    std::string names;
    for (CalibrationMethod method : methods) names += (names.empty() ? "" : ", ") + std::string(method_name(method));
    return names;
}

}  // namespace magcald
