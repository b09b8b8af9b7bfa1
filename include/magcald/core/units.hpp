#pragma once
// Constants the pure core shares, written once.
#include <numbers>

namespace magcald {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;
inline constexpr double kDegToRad = std::numbers::pi / 180.0;

// Rounding to whole counts alone leaves 1/sqrt(12) count of noise per axis: no noise
// estimate may assume less.
inline constexpr double kQuantisationNoiseCounts = 0.28867513459481287;

}  // namespace magcald
