#include "magcald/core/wmm.hpp"

#include "magcald/core/text.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

namespace magcald {
namespace {

// ---------------------------------------------------------------------------------------------
// Calendar

bool is_leap_year(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

int days_in_month(int year, int month) {
    static constexpr std::array<int, 12> kDays{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    return month == 2 && is_leap_year(year) ? 29 : kDays[static_cast<std::size_t>(month - 1)];
}

// Why year-month-day is not a date, or nullopt when it is one.
std::optional<std::string> calendar_date_problem(int year, int month, int day) {
    if (year < 1 || year > 9999) return fmt::format("year {} is outside 1..9999", year);
    if (month < 1 || month > 12) return fmt::format("month {} is outside 1..12", month);
    const int days = days_in_month(year, month);
    if (day < 1 || day > days) {
        const std::string_view why = month == 2 && day == 29 ? " (not a leap year)" : "";
        return fmt::format("day {} is outside 1..{} for {:04}-{:02}{}", day, days, year, month, why);
    }
    return std::nullopt;
}

// Exactly `digits` decimal digits (no sign, no spaces), as a number.
std::optional<int> parse_fixed_digits(std::string_view text, std::size_t digits) {
    if (text.size() != digits || !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        return std::nullopt;
    }
    int value = 0;
    std::from_chars(text.data(), text.data() + text.size(), value);
    return value;
}

// Splits "AAAA<sep>BB<sep>CC"-like text into its three digit groups of the given widths.
std::optional<std::array<int, 3>> split_date_digits(std::string_view text, char separator,
                                                     const std::array<std::size_t, 3>& widths) {
    const std::vector<std::string_view> parts = split_fields(text, separator);
    if (parts.size() != 3) return std::nullopt;
    std::array<int, 3> values{};
    for (std::size_t i = 0; i < 3; ++i) {
        const std::optional<int> value = parse_fixed_digits(parts[i], widths[i]);
        if (!value) return std::nullopt;
        values[i] = *value;
    }
    return values;
}

// ---------------------------------------------------------------------------------------------
// The COF parser

class LineContext {
public:
    LineContext(std::string_view source, std::size_t line) : source_(source), line_(line) {}

    [[noreturn]] void fail(const std::string& what) const {
        throw ParseError(fmt::format("{}:{}: {}", source_, line_, what));
    }
    std::size_t line() const { return line_; }

private:
    std::string_view source_;
    std::size_t line_;
};

constexpr std::string_view kHeaderForm = "'EPOCH MODEL MM/DD/YYYY' (e.g. '2025.0 WMM-2025 11/13/2024')";
constexpr std::string_view kRowForm = "'n m g h g_dot h_dot'";
constexpr int kTermCount = kWmmDegree * (kWmmDegree + 3) / 2;  // (n, m) pairs for n = 1..12: 90

// A line of nothing but 9s ends the table (NOAA writes two of 48 each).
bool is_terminator(std::string_view line) {
    const std::string_view text = trim(line);
    return text.size() >= 4 && std::all_of(text.begin(), text.end(), [](char c) { return c == '9'; });
}

void parse_release_date(std::string_view text, const LineContext& where) {
    const auto digits = split_date_digits(text, '/', {2, 2, 4});
    if (!digits) where.fail(fmt::format("the release date '{}' is not MM/DD/YYYY (header {})", text, kHeaderForm));
    const auto [month, day, year] = *digits;
    if (const auto problem = calendar_date_problem(year, month, day)) {
        where.fail(fmt::format("the release date '{}' is not a date: {}", text, *problem));
    }
}

void parse_header(std::string_view line, WmmModel& model, const LineContext& where) {
    const std::vector<std::string_view> fields = split_whitespace(trim(line));
    if (fields.size() != 3) {
        where.fail(fmt::format("the header has {} field{}, expected {}; found '{}'", fields.size(),
                               fields.size() == 1 ? "" : "s", kHeaderForm, trim(line)));
    }
    const std::optional<double> epoch = parse_finite_double(fields[0]);
    if (!epoch) where.fail(fmt::format("the epoch '{}' is not a finite number (header {})", fields[0], kHeaderForm));
    if (parse_finite_double(fields[1])) {
        where.fail(fmt::format("the model name '{}' is a number (header {})", fields[1], kHeaderForm));
    }
    parse_release_date(fields[2], where);
    model.epoch = *epoch;
    model.name = std::string(fields[1]);
    model.release_date = std::string(fields[2]);
}

int parse_index(std::string_view field, std::string_view name, const LineContext& where) {
    int value = 0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
    if (ec != std::errc{} || end != field.data() + field.size()) {
        where.fail(fmt::format("{} '{}' is not a whole number (row {})", name, field, kRowForm));
    }
    return value;
}

double parse_value(std::string_view field, std::string_view name, const LineContext& where) {
    const std::optional<double> value = parse_finite_double(field);
    if (!value) where.fail(fmt::format("{} '{}' is not a finite number (row {})", name, field, kRowForm));
    return *value;
}

struct CoefficientRow {
    int n = 0;
    int m = 0;
    WmmTerm term;
};

CoefficientRow parse_row(std::string_view line, const LineContext& where) {
    if (trim(line).empty()) where.fail("blank line inside the coefficient table");
    const std::vector<std::string_view> fields = split_whitespace(trim(line));
    if (fields.size() != 6) {
        where.fail(fmt::format("a coefficient row has 6 fields {}, found {}: '{}'", kRowForm, fields.size(), trim(line)));
    }
    CoefficientRow row;
    row.n = parse_index(fields[0], "n", where);
    row.m = parse_index(fields[1], "m", where);
    if (row.n < 1 || row.n > kWmmDegree) where.fail(fmt::format("degree n = {} is outside 1..{}", row.n, kWmmDegree));
    if (row.m < 0 || row.m > row.n) where.fail(fmt::format("order m = {} is outside 0..n = 0..{}", row.m, row.n));
    row.term = WmmTerm{.g = parse_value(fields[2], "g", where),
                       .h = parse_value(fields[3], "h", where),
                       .g_dot = parse_value(fields[4], "g_dot", where),
                       .h_dot = parse_value(fields[5], "h_dot", where)};
    if (row.m == 0 && (row.term.h != 0.0 || row.term.h_dot != 0.0)) {
        where.fail(fmt::format("h and h_dot must be 0 where m = 0 (n = {}: h {}, h_dot {})", row.n, row.term.h,
                               row.term.h_dot));
    }
    return row;
}

// Records which line gave each (n, m), to name both lines of a duplicate.
class TermRegistry {
public:
    void add(const CoefficientRow& row, WmmModel& model, const LineContext& where) {
        std::size_t& first = first_line_[static_cast<std::size_t>(row.n)][static_cast<std::size_t>(row.m)];
        if (first != 0) {
            where.fail(fmt::format("coefficient n = {}, m = {} appears twice (first on line {})", row.n, row.m, first));
        }
        first = where.line();
        model.terms[static_cast<std::size_t>(row.n)][static_cast<std::size_t>(row.m)] = row.term;
    }

    void require_complete(const LineContext& where) const {
        std::vector<std::string> missing;
        for (int n = 1; n <= kWmmDegree; ++n)
            for (int m = 0; m <= n; ++m)
                if (first_line_[static_cast<std::size_t>(n)][static_cast<std::size_t>(m)] == 0)
                    missing.push_back(fmt::format("({}, {})", n, m));
        if (missing.empty()) return;
        const std::size_t shown = std::min<std::size_t>(missing.size(), 5);
        where.fail(fmt::format("the table ends with {} of the {} coefficients (n, m) missing: {}{}", missing.size(),
                               kTermCount, fmt::join(missing.begin(), missing.begin() + static_cast<long>(shown), " "),
                               shown < missing.size() ? " ..." : ""));
    }

private:
    std::array<std::array<std::size_t, kWmmDegree + 1>, kWmmDegree + 1> first_line_{};  // 0: not seen
};

// The two lines of 9s at `index` (0-based), then nothing but blank lines.
void parse_trailer(const std::vector<std::string_view>& lines, std::size_t index, std::string_view source) {
    if (index + 1 >= lines.size() || !is_terminator(lines[index + 1])) {
        LineContext(source, index + 2).fail("expected the second terminating line of 9s");
    }
    for (std::size_t i = index + 2; i < lines.size(); ++i) {
        if (!trim(lines[i]).empty()) LineContext(source, i + 1).fail("text after the terminating lines of 9s");
    }
}

// ---------------------------------------------------------------------------------------------
// Validation of a query

void require_in_range(double value, double low, double high, std::string_view what, std::string_view unit,
                      std::string_view range_note) {
    if (std::isfinite(value) && value >= low && value <= high) return;
    const std::string_view problem = std::isfinite(value) ? "is out of range" : "is not a finite number";
    throw WmmRangeError(fmt::format("{} {}{} {}: {} {}{} to {}{}", what, value, unit, problem, range_note, low, unit,
                                    high, unit));
}

void check_position(const GeodeticPosition& position) {
    require_in_range(position.latitude_deg, kWmmMinLatitudeDeg, kWmmMaxLatitudeDeg, "latitude", " deg",
                     "the geodetic latitude must be from");
    require_in_range(position.longitude_deg, kWmmMinLongitudeDeg, kWmmMaxLongitudeDeg, "longitude", " deg",
                     "the longitude (east positive) must be from");
    require_in_range(position.altitude_km, kWmmMinAltitudeKm, kWmmMaxAltitudeKm, "altitude", " km",
                     "the WMM is intended for altitudes above the WGS-84 ellipsoid from");
}

// Empty when the date is inside the validity; the warning text when outside and allowed.
std::string check_date(const WmmModel& model, double decimal_year, const WmmOptions& options) {
    if (!std::isfinite(decimal_year)) {
        throw WmmRangeError(fmt::format("date {} is not a finite decimal year", decimal_year));
    }
    if (decimal_year >= model.valid_from() && decimal_year <= model.valid_until()) return {};
    const std::string message =
        fmt::format("date {} is outside the validity of {}, {:.1f} to {:.1f}", decimal_year, model.name,
                    model.valid_from(), model.valid_until());
    if (!options.allow_outside_validity) throw WmmValidityError(message);
    return message + "; the values are extrapolated";
}

// ---------------------------------------------------------------------------------------------
// Synthesis

// WGS-84, and the WMM's reference radius for the spherical harmonics.
constexpr double kWgs84SemiMajorKm = 6378.137;
constexpr double kWgs84Flattening = 1.0 / 298.257223563;
constexpr double kWgs84EccentricitySquared = kWgs84Flattening * (2.0 - kWgs84Flattening);
constexpr double kReferenceRadiusKm = 6371.2;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

using Grid = std::array<std::array<double, kWmmDegree + 1>, kWmmDegree + 1>;  // [n][m]

// The point in geocentric spherical coordinates, and the angle between the geocentric and the
// geodetic vertical there (to turn the field back into the geodetic frame).
struct SphericalPoint {
    double radius_km = 0.0;
    double sin_latitude = 0.0;  // geocentric
    double cos_latitude = 0.0;
    double longitude_rad = 0.0;
    double sin_tilt = 0.0;      // tilt = geocentric latitude - geodetic latitude
    double cos_tilt = 1.0;
};

bool at_geographic_pole(const GeodeticPosition& position) { return std::abs(position.latitude_deg) == 90.0; }

SphericalPoint to_spherical(const GeodeticPosition& position) {
    const double latitude_rad = position.latitude_deg / kDegPerRad;
    // cos(pi/2) is 6e-17, not 0: make the pole exact, so the pole's limits are taken exactly.
    const double sin_lat = at_geographic_pole(position) ? std::copysign(1.0, position.latitude_deg) : std::sin(latitude_rad);
    const double cos_lat = at_geographic_pole(position) ? 0.0 : std::cos(latitude_rad);
    const double prime_vertical_radius = kWgs84SemiMajorKm / std::sqrt(1.0 - kWgs84EccentricitySquared * sin_lat * sin_lat);
    const double equatorial_distance = (prime_vertical_radius + position.altitude_km) * cos_lat;
    const double axial_distance = (prime_vertical_radius * (1.0 - kWgs84EccentricitySquared) + position.altitude_km) * sin_lat;
    SphericalPoint point;
    point.radius_km = std::hypot(equatorial_distance, axial_distance);
    point.sin_latitude = axial_distance / point.radius_km;
    point.cos_latitude = equatorial_distance / point.radius_km;
    point.longitude_rad = position.longitude_deg / kDegPerRad;
    point.sin_tilt = point.sin_latitude * cos_lat - point.cos_latitude * sin_lat;
    point.cos_tilt = point.cos_latitude * cos_lat + point.sin_latitude * sin_lat;
    return point;
}

// Schmidt semi-normalised associated Legendre functions P[n][m] of mu = sin(geocentric latitude)
// = cos(colatitude theta), their derivatives dP/dtheta, and P/cos(latitude) for m >= 1. The
// last is recurred on its own (it starts from P[m-1][m-1], not from a division), so the east
// component stays exact at the poles where cos(latitude) is 0.
struct Legendre {
    Grid p{};
    Grid dp_dtheta{};
    Grid p_over_cos{};
};

Legendre schmidt_legendre(double mu, double cos_latitude) {
    Legendre l;
    const double s = cos_latitude;  // sin(theta)
    l.p[0][0] = 1.0;
    for (std::size_t m = 1; m <= kWmmDegree; ++m) {
        // The diagonal: P[m][m] = k * sin(theta) * P[m-1][m-1], k = 1 for m = 1 (P[0][0] carries
        // no Schmidt factor), sqrt((2m - 1) / 2m) above.
        const double k = m == 1 ? 1.0 : std::sqrt((2.0 * m - 1.0) / (2.0 * m));
        l.p[m][m] = k * s * l.p[m - 1][m - 1];
        l.dp_dtheta[m][m] = k * (mu * l.p[m - 1][m - 1] + s * l.dp_dtheta[m - 1][m - 1]);
        l.p_over_cos[m][m] = k * l.p[m - 1][m - 1];
    }
    for (std::size_t m = 0; m <= kWmmDegree; ++m) {
        for (std::size_t n = m + 1; n <= kWmmDegree; ++n) {
            // P[n][m] = (a * mu * P[n-1][m] - b * P[n-2][m]), the Schmidt form of the Ferrers recursion.
            const double root = std::sqrt(static_cast<double>(n * n - m * m));
            const double a = (2.0 * n - 1.0) / root;
            const double b = std::sqrt(static_cast<double>((n - 1) * (n - 1) - m * m)) / root;
            const auto two_below = [&](const Grid& g) { return n >= m + 2 ? g[n - 2][m] : 0.0; };
            l.p[n][m] = a * mu * l.p[n - 1][m] - b * two_below(l.p);
            l.dp_dtheta[n][m] = a * (mu * l.dp_dtheta[n - 1][m] - s * l.p[n - 1][m]) - b * two_below(l.dp_dtheta);
            l.p_over_cos[n][m] = a * mu * l.p_over_cos[n - 1][m] - b * two_below(l.p_over_cos);
        }
    }
    return l;
}

// Everything about the point that the sum needs, computed once for the field and its rate.
struct SynthesisBasis {
    Legendre legendre;
    std::array<double, kWmmDegree + 1> cos_m_lon{};
    std::array<double, kWmmDegree + 1> sin_m_lon{};
    std::array<double, kWmmDegree + 1> radius_ratio_power{};  // (re / r)^(n + 2)
};

SynthesisBasis make_basis(const SphericalPoint& point) {
    SynthesisBasis basis;
    basis.legendre = schmidt_legendre(point.sin_latitude, point.cos_latitude);
    const double ratio = kReferenceRadiusKm / point.radius_km;
    for (std::size_t i = 0; i <= kWmmDegree; ++i) {
        basis.cos_m_lon[i] = std::cos(static_cast<double>(i) * point.longitude_rad);
        basis.sin_m_lon[i] = std::sin(static_cast<double>(i) * point.longitude_rad);
        basis.radius_ratio_power[i] = std::pow(ratio, static_cast<double>(i) + 2.0);
    }
    return basis;
}

struct FieldVector {
    double north = 0.0;
    double east = 0.0;
    double down = 0.0;
};

// B = -grad V with V = re * sum (re/r)^(n+1) (g cos m lon + h sin m lon) P[n][m], in the
// geocentric north-east-down frame.
FieldVector synthesise(const SynthesisBasis& basis, const Grid& g, const Grid& h) {
    FieldVector b;
    const Legendre& l = basis.legendre;
    for (std::size_t n = 1; n <= kWmmDegree; ++n) {
        FieldVector degree;
        for (std::size_t m = 0; m <= n; ++m) {
            const double in_phase = g[n][m] * basis.cos_m_lon[m] + h[n][m] * basis.sin_m_lon[m];
            const double quadrature = g[n][m] * basis.sin_m_lon[m] - h[n][m] * basis.cos_m_lon[m];
            degree.north += in_phase * l.dp_dtheta[n][m];
            degree.east += static_cast<double>(m) * quadrature * l.p_over_cos[n][m];
            degree.down -= static_cast<double>(n + 1) * in_phase * l.p[n][m];
        }
        b.north += basis.radius_ratio_power[n] * degree.north;
        b.east += basis.radius_ratio_power[n] * degree.east;
        b.down += basis.radius_ratio_power[n] * degree.down;
    }
    return b;
}

// From the geocentric frame to the geodetic one: a rotation about east by the tilt.
FieldVector to_geodetic_frame(const FieldVector& b, const SphericalPoint& point) {
    return FieldVector{.north = b.north * point.cos_tilt - b.down * point.sin_tilt,
                       .east = b.east,
                       .down = b.north * point.sin_tilt + b.down * point.cos_tilt};
}

struct CoefficientsAt {
    Grid g{};
    Grid h{};
};

// g(t) = g + (t - epoch) g_dot (or, with `rates`, just g_dot), likewise h.
CoefficientsAt coefficients(const WmmModel& model, double years_since_epoch, bool rates) {
    CoefficientsAt c;
    for (std::size_t n = 1; n <= kWmmDegree; ++n) {
        for (std::size_t m = 0; m <= n; ++m) {
            const WmmTerm& t = model.terms[n][m];
            c.g[n][m] = rates ? t.g_dot : t.g + years_since_epoch * t.g_dot;
            c.h[n][m] = rates ? t.h_dot : t.h + years_since_epoch * t.h_dot;
        }
    }
    return c;
}

MagneticElements elements_of(const FieldVector& b) {
    MagneticElements e;
    e.north_nt = b.north;
    e.east_nt = b.east;
    e.down_nt = b.down;
    e.horizontal_nt = std::hypot(b.north, b.east);
    e.total_nt = std::hypot(e.horizontal_nt, b.down);
    e.declination_deg = std::atan2(b.east, b.north) * kDegPerRad;
    e.inclination_deg = std::atan2(b.down, e.horizontal_nt) * kDegPerRad;
    return e;
}

// The rates of the derived elements: the derivatives of H, F, D, I along the field's change.
MagneticElements rates_of(const MagneticElements& e, const FieldVector& rate) {
    MagneticElements r;
    r.north_nt = rate.north;
    r.east_nt = rate.east;
    r.down_nt = rate.down;
    const double h2 = e.horizontal_nt * e.horizontal_nt;
    const double f2 = e.total_nt * e.total_nt;
    r.horizontal_nt = (e.north_nt * rate.north + e.east_nt * rate.east) / e.horizontal_nt;
    r.total_nt = (e.north_nt * rate.north + e.east_nt * rate.east + e.down_nt * rate.down) / e.total_nt;
    r.declination_deg = (e.north_nt * rate.east - e.east_nt * rate.north) / h2 * kDegPerRad;
    r.inclination_deg = (e.horizontal_nt * rate.down - e.down_nt * r.horizontal_nt) / f2 * kDegPerRad;
    return r;
}

}  // namespace

WmmModel parse_wmm_coefficients(std::string_view text, std::string_view source_name) {
    const std::vector<std::string_view> lines = split_lines(text);
    if (lines.empty() || trim(lines[0]).empty()) {
        LineContext(source_name, 1).fail(fmt::format("no header: expected {}", kHeaderForm));
    }
    WmmModel model;
    parse_header(lines[0], model, LineContext(source_name, 1));
    TermRegistry registry;
    std::size_t index = 1;
    for (; index < lines.size() && !is_terminator(lines[index]); ++index) {
        const LineContext where(source_name, index + 1);
        registry.add(parse_row(lines[index], where), model, where);
    }
    if (index == lines.size()) {
        LineContext(source_name, lines.size()).fail("the file ends without the two terminating lines of 9s");
    }
    registry.require_complete(LineContext(source_name, index + 1));
    parse_trailer(lines, index, source_name);
    return model;
}

double decimal_year_of_date(int year, int month, int day) {
    if (const auto problem = calendar_date_problem(year, month, day)) {
        throw ParseError(fmt::format("{:04}-{:02}-{:02} is not a date: {}", year, month, day, *problem));
    }
    int day_of_year = day;
    for (int earlier = 1; earlier < month; ++earlier) day_of_year += days_in_month(year, earlier);
    const double days_in_year = is_leap_year(year) ? 366.0 : 365.0;
    return year + (day_of_year - 1) / days_in_year;
}

double parse_decimal_year(std::string_view text) {
    const std::string_view trimmed = trim(text);
    if (const auto digits = split_date_digits(trimmed, '-', {4, 2, 2})) {
        const auto [year, month, day] = *digits;
        return decimal_year_of_date(year, month, day);
    }
    if (const std::optional<double> year = parse_finite_double(trimmed)) return *year;
    throw ParseError(fmt::format("'{}' is not a date: expected YYYY-MM-DD (e.g. 2025-07-01) or a decimal year "
                                 "(e.g. 2025.5)",
                                 trimmed));
}

WmmResult evaluate(const WmmModel& model, const GeodeticPosition& position, double decimal_year,
                   const WmmOptions& options) {
    check_position(position);
    WmmResult result;
    result.warning = check_date(model, decimal_year, options);
    result.outside_validity = !result.warning.empty();

    const SphericalPoint point = to_spherical(position);
    const SynthesisBasis basis = make_basis(point);
    const CoefficientsAt now = coefficients(model, decimal_year - model.epoch, /*rates=*/false);
    const CoefficientsAt rate = coefficients(model, 0.0, /*rates=*/true);
    const FieldVector field = to_geodetic_frame(synthesise(basis, now.g, now.h), point);
    const FieldVector change = to_geodetic_frame(synthesise(basis, rate.g, rate.h), point);

    result.field = elements_of(field);
    result.change_per_year = rates_of(result.field, change);
    if (at_geographic_pole(position)) {
        result.field.declination_deg = std::numeric_limits<double>::quiet_NaN();
        result.change_per_year.declination_deg = std::numeric_limits<double>::quiet_NaN();
    }
    return result;
}

}  // namespace magcald
