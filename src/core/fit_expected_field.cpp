// The fits' last step when the place's field is known: refuse a field the place cannot have,
// else scale to it.
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/text.hpp"

#include <fmt/format.h>

#include <cmath>

namespace magcald {

Calibration scale_to_expected_field(Calibration cal, const FitOptions& options) {
    if (!options.expected_field_ut) return cal;
    const double expected = *options.expected_field_ut;
    if (!std::isfinite(expected) || expected <= 0.0 || expected > 1000.0)
        throw FitError(fmt::format("the expected field {} uT is not a plausible field strength", expected));
    const double measured = cal.quality.mean_field_ut;
    if (!std::isfinite(measured) || measured <= 0.0)
        throw FitError("the readings have no field strength to compare with the expected one");
    const double departure = measured / expected - 1.0;
    if (std::abs(departure) > kMaxExpectedFieldDeparture) {
        throw FitError(fmt::format(
            "the field in these readings is {:.1f} uT, but {:.1f} uT is expected at this place ({:.0f} % {}; more "
            "than {:.0f} % is not the Earth's field there): a magnet, steel or a power cable near the brick, or the "
            "wrong place",
            measured, expected, 100.0 * std::abs(departure), departure > 0 ? "more" : "less",
            100.0 * kMaxExpectedFieldDeparture));
    }
    const double scale = expected / measured;
    cal.matrix *= scale;
    cal.quality.mean_field_ut *= scale;
    cal.quality.vertical_field_ut *= scale;
    cal.expected_field_ut = expected;
    return cal;
}

}  // namespace magcald
