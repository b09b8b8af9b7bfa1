// Tilt compensation: the heading of a body that is not level, from the calibrated magnetic
// field and the calibrated specific force (what an accelerometer at rest measures: +1 g up).
//
// Frame: body x forward, y left, z up (the magnetometer's body frame). A level body at rest
// reads specific force (0, 0, +1 g).
//   pitch: nose up positive,  atan2(f_x, hypot(f_y, f_z))          [-90, 90]
//   roll:  right side down positive (left side up), atan2(f_y, f_z) (-180, 180]
// The heading is the vector form (tilt.md section 4): u = f/|f| the up direction,
// east = (m x u)/|m x u|, north = u x east, heading = atan2(east_x, north_x), clockwise from
// magnetic north. It needs no Euler angles and is the same at every roll.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>

namespace magcald {

// Beyond this pitch the body's x axis points nearly up or down: its horizontal part is too
// short to give a heading (and roll is noise), so the heading is not published.
inline constexpr double kMaxTiltCompensatedPitchDeg = 80.0;

struct Tilt {
    double pitch_deg = 0.0;
    double roll_deg = 0.0;
};

// nullopt for a zero or non-finite specific force.
std::optional<Tilt> tilt_from_specific_force(const Eigen::Vector3d& specific_force_g);

// Why a tilt-compensated heading could not be made, in words ("" when it could).
struct TiltHeading {
    std::optional<double> heading_deg;   // [0, 360), clockwise from magnetic north
    // Of the field against the measured horizontal plane, down positive: asin(-m.u / |m|),
    // with u the up direction. Set whenever both readings are usable (also when the heading
    // is refused for the pitch or a vertical field); NaN when either is zero or not finite.
    double inclination_deg = 0.0;
    std::string why_not;                 // set when heading_deg is empty
};

// The heading of body x, tilt-compensated. Empty (with why_not) for a zero or non-finite
// input, a pitch beyond kMaxTiltCompensatedPitchDeg, or a field (nearly) along the vertical.
TiltHeading tilt_compensated_heading(const Eigen::Vector3d& field, const Eigen::Vector3d& specific_force_g);

}  // namespace magcald
