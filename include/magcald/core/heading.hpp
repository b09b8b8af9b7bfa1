// The paper's heading formula (1.2), AN-203: heading from the level-plane field components.
#pragma once

#include <optional>

namespace magcald {

// Degrees clockwise from magnetic north in [0, 360), body frame x forward, y left.
// nullopt when Hx = Hy = 0 (no horizontal field, no heading). Hz is not used: the
// formula assumes a level sensor.
std::optional<double> heading_degrees(double hx, double hy);

// Adds a declination (degrees, east positive) and wraps into [0, 360).
double true_heading_degrees(double magnetic_heading_deg, double declination_deg);

}  // namespace magcald
