#include "magcald/core/heading.hpp"
#include "magcald/core/units.hpp"

#include <cmath>

namespace magcald {

// fmod keeps the sign of its argument, hence the fix-up, and a tiny negative value would
// otherwise round up to exactly 360. A zero counts too: fmod gives -0 for -0 (atan2's north
// when the field's east part is -0) and for -360, which would be told as "-0.0"; 360 then
// makes it +0.
double wrap_degrees(double degrees) {
    double wrapped = std::fmod(degrees, 360.0);
    if (wrapped <= 0.0) wrapped += 360.0;
    if (wrapped >= 360.0) wrapped = 0.0;
    return wrapped;
}

std::optional<double> heading_degrees(double hx, double hy) {
    // The paper's formula (1.2), AN-203's piecewise form, kept literally so that the code
    // can be checked against the paper; it equals atan2(hy, hx) mapped to [0, 360).
    if (hy > 0.0) return wrap_degrees(90.0 - std::atan(hx / hy) * kRadToDeg);
    if (hy < 0.0) return wrap_degrees(270.0 - std::atan(hx / hy) * kRadToDeg);
    if (hx < 0.0) return 180.0;
    if (hx > 0.0) return 0.0;
    return std::nullopt;
}

double level_inclination_degrees(double hx, double hy, double hz) {
    const double horizontal = std::hypot(hx, hy);
    if (!std::isfinite(horizontal) || !std::isfinite(hz) || (horizontal == 0.0 && hz == 0.0)) return std::nan("");
    return std::atan2(-hz, horizontal) * kRadToDeg;
}

double true_heading_degrees(double magnetic_heading_deg, double declination_deg) {
    return wrap_degrees(magnetic_heading_deg + declination_deg);
}

double heading_to_tenth(double heading_deg) {
    // Rounded first, so that 359.96 wraps to 0.0; "+ 0.0" makes a -0.0 (from -0.04) 0.0.
    return wrap_degrees(std::round(heading_deg * 10.0) / 10.0) + 0.0;
}

}  // namespace magcald
