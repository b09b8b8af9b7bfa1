// The paper's heading formula (1.2), AN-203: heading from the level-plane field components.
#pragma once

#include <optional>

namespace magcald {

// Degrees clockwise from magnetic north in [0, 360), body frame x forward, y left.
// nullopt when Hx = Hy = 0 (no horizontal field, no heading). Hz is not used: the
// formula assumes a level sensor.
std::optional<double> heading_degrees(double hx, double hy);

// The inclination of a field seen by a level body, degrees in [-90, 90], positive where the
// field points down (the WMM's convention: positive in the northern hemisphere). Body frame
// x forward, y left, z up, so a field dipping down has a negative z: I = atan2(-hz, hypot(hx, hy)).
// NaN for a zero or non-finite field. Like the heading, it assumes the sensor is level: a tilt
// of the body changes it by up to the tilt angle.
double level_inclination_degrees(double hx, double hy, double hz);

// Any angle in degrees wrapped into [0, 360): a tiny negative angle is 0, not the 360 that
// adding 360 would round it to.
double wrap_degrees(double degrees);

// Adds a declination (degrees, east positive) and wraps into [0, 360).
double true_heading_degrees(double magnetic_heading_deg, double declination_deg);

// A heading rounded to a tenth of a degree, in [0, 360): 359.96 is 0.0, never 360.0, and never
// -0.0. What every one-decimal display of a heading needs (an NMEA sentence, `magcald status`).
double heading_to_tenth(double heading_deg);

}  // namespace magcald
