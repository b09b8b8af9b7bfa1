// The World Magnetic Model (WMM2025, NOAA/BGS): its coefficient file (COF) and the field it
// predicts at a place and time. Pure: text in, numbers out; no file or clock access.
//
// Conventions (those of NOAA's model and test values):
// - position: geodetic latitude and longitude in degrees and altitude in km above the WGS-84
//   ellipsoid;
// - time: a decimal year, e.g. 2025.5 (see decimal_year_of_date for the calendar mapping);
// - results: declination (east positive) and inclination (down positive) in degrees; the north
//   (X), east (Y) and down (Z) components, horizontal intensity H and total intensity F in nT.
#pragma once

#include "magcald/core/error.hpp"

#include <array>
#include <string>
#include <string_view>

namespace magcald {

inline constexpr int kWmmDegree = 12;            // n = 1..12, the degree of the main-field model
inline constexpr double kWmmValidityYears = 5.0;  // every WMM is valid for five years from its epoch

// What evaluate accepts. Longitudes 180..360 are the same meridians as -180..0 (both
// conventions are in use). The altitudes are NOAA's stated range for the WMM: from the deepest
// dry land (about -0.4 km) to low Earth orbit; below and above, the model is not meant to hold.
inline constexpr double kWmmMinLatitudeDeg = -90.0;
inline constexpr double kWmmMaxLatitudeDeg = 90.0;
inline constexpr double kWmmMinLongitudeDeg = -180.0;
inline constexpr double kWmmMaxLongitudeDeg = 360.0;
inline constexpr double kWmmMinAltitudeKm = -1.0;
inline constexpr double kWmmMaxAltitudeKm = 850.0;

// A position (or date) the model does not cover. The message names the value and the range.
class WmmRangeError : public Error {
public:
    using Error::Error;
};

// A date outside the model's validity: the one refusal a caller may override
// (WmmOptions::allow_outside_validity).
class WmmValidityError : public WmmRangeError {
public:
    using WmmRangeError::WmmRangeError;
};

// One Gauss coefficient pair at the epoch and its secular variation (nT, nT per year).
struct WmmTerm {
    double g = 0.0;
    double h = 0.0;
    double g_dot = 0.0;
    double h_dot = 0.0;
};

struct WmmModel {
    std::string name;          // "WMM-2025"
    double epoch = 0.0;        // 2025.0: the coefficients' reference time (decimal year)
    std::string release_date;  // "11/13/2024", as written in the header (MM/DD/YYYY)
    // terms[n][m] for 1 <= n <= kWmmDegree, 0 <= m <= n; every other slot stays zero.
    std::array<std::array<WmmTerm, kWmmDegree + 1>, kWmmDegree + 1> terms{};

    double valid_from() const { return epoch; }
    double valid_until() const { return epoch + kWmmValidityYears; }
};

// Parses a WMM .COF file strictly:
//   line 1      "EPOCH MODEL MM/DD/YYYY", e.g. "    2025.0            WMM-2025     11/13/2024"
//   then        "n m g h g_dot h_dot" for every 1 <= n <= 12, 0 <= m <= n exactly once (any order),
//               n and m whole numbers, the rest finite, h and h_dot zero where m = 0
//   then        two lines of 9s ("9999...") that end the table; only blank lines may follow.
// CRLF line ends are accepted. Any other line (a blank line inside the table, a wrong field
// count, a duplicate, a missing pair, a missing terminator) throws ParseError
// "SOURCE:LINE: what is wrong".
WmmModel parse_wmm_coefficients(std::string_view text, std::string_view source_name);

// The decimal year of a calendar date at 00:00 UTC, NOAA's way: year + (day of year - 1) / days
// in that year. 2024-01-01 -> 2024.0, 2024-12-31 -> 2024 + 365/366. Throws ParseError for a
// date that does not exist (month 13, February 29 in a common year), or a year outside 1..9999.
double decimal_year_of_date(int year, int month, int day);

// "YYYY-MM-DD" (a calendar date, as above) or a decimal year ("2025.5", "2027"). Throws
// ParseError naming the text and the two accepted forms. Does not check the model's validity.
double parse_decimal_year(std::string_view text);

struct GeodeticPosition {
    double latitude_deg = 0.0;   // -90..90, north positive
    double longitude_deg = 0.0;  // -180..360, east positive (e.g. 240 = -120)
    double altitude_km = 0.0;    // above the WGS-84 ellipsoid, -1..850 (NOAA's intended range)
};

// The seven magnetic elements, or their rates of change (per year) in the same units.
struct MagneticElements {
    double declination_deg = 0.0;  // NaN at a geographic pole (see evaluate)
    double inclination_deg = 0.0;
    double horizontal_nt = 0.0;
    double north_nt = 0.0;
    double east_nt = 0.0;
    double down_nt = 0.0;
    double total_nt = 0.0;
};

struct WmmOptions {
    // Extrapolate to a date outside [valid_from, valid_until] instead of refusing it; the
    // result then says so (outside_validity, warning).
    bool allow_outside_validity = false;
};

struct WmmResult {
    MagneticElements field;
    MagneticElements change_per_year;  // the secular variation: deg/year and nT/year
    bool outside_validity = false;
    std::string warning;  // non-empty exactly when outside_validity
};

// The field of `model` at `position` on `decimal_year`.
//
// Refuses, with WmmRangeError naming the value and the accepted range: a latitude outside
// [-90, 90], a longitude outside [-180, 360], an altitude outside [-1, 850] km, any NaN or
// infinity; and with WmmValidityError a date outside the model's validity (unless
// options.allow_outside_validity).
//
// At exactly +-90 degrees latitude there is no north, so the declination (and its rate) is
// NaN. H, Z, F and I are the pole's own values; north and east are the limits approached along
// the given longitude's meridian (so they stay continuous with nearby latitudes there).
WmmResult evaluate(const WmmModel& model, const GeodeticPosition& position, double decimal_year,
                   const WmmOptions& options = {});

}  // namespace magcald
