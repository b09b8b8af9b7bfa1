// The World Magnetic Model: NOAA's 100 test values, the COF parser's refusals, dates, the
// validity and range checks, and the poles.
#include "magcald/core/error.hpp"
#include "magcald/core/text.hpp"
#include "magcald/core/wmm.hpp"
#include "magcald/io/files.hpp"
#include "test_paths.hpp"
#include "magcald/io/wmm_file.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

namespace magcald {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kCofPath = magcald::io::source_tree_wmm_file();
const std::string kTestValuesPath = std::string(magcald::test_paths::data_dir()) + "/wmm/WMM2025_TestValues.txt";

const WmmModel& wmm2025() {
    static const WmmModel model = parse_wmm_coefficients(io::read_file(kCofPath), "WMM2025.COF");
    return model;
}

WmmResult field_at(double latitude, double longitude, double altitude_km, double year, WmmOptions options = {}) {
    return evaluate(wmm2025(), {.latitude_deg = latitude, .longitude_deg = longitude, .altitude_km = altitude_km},
                    year, options);
}

// ---------------------------------------------------------------------------------------------
// NOAA's test values

// A printed number and the half unit of its last printed digit.
struct Printed {
    double value = 0.0;
    double half_unit = 0.0;
};

Printed printed(std::string_view text) {
    const std::size_t dot = text.find('.');
    const int decimals = dot == std::string_view::npos ? 0 : static_cast<int>(text.size() - dot - 1);
    return {parse_finite_double(text).value(), 0.5 * std::pow(10.0, -decimals)};
}

// One row: year, altitude, latitude, longitude, then D I H X Y Z F and their seven rates.
struct NoaaPoint {
    int line = 0;
    double year = 0.0;
    double altitude_km = 0.0;
    double latitude = 0.0;
    double longitude = 0.0;
    std::array<Printed, 7> elements;
    std::array<Printed, 7> rates;
};

std::vector<NoaaPoint> noaa_points() {
    std::vector<NoaaPoint> points;
    const std::string text = io::read_file(kTestValuesPath);  // outlives the views into it
    int line_number = 0;
    for (std::string_view line : split_lines(text)) {
        ++line_number;
        if (trim(line).empty() || trim(line).front() == '#') continue;
        const std::vector<std::string_view> f = split_whitespace(line);
        EXPECT_EQ(f.size(), 18u) << "test values line " << line_number;
        if (f.size() != 18u) continue;
        NoaaPoint p{line_number, printed(f[0]).value, printed(f[1]).value, printed(f[2]).value, printed(f[3]).value,
                    {}, {}};
        for (std::size_t i = 0; i < 7; ++i) {
            p.elements[i] = printed(f[4 + i]);
            p.rates[i] = printed(f[11 + i]);
        }
        points.push_back(p);
    }
    return points;
}

std::array<double, 7> as_array(const MagneticElements& e) {
    return {e.declination_deg, e.inclination_deg, e.horizontal_nt, e.north_nt, e.east_nt, e.down_nt, e.total_nt};
}

constexpr std::array<const char*, 7> kElementNames{"D", "I", "H", "X", "Y", "Z", "F"};

// How close to NOAA's printed values each element must come.
//
// D and I (printed to 2 decimals), Y, and the rates of D, I, Y and Z: within half a unit of the
// last printed digit, i.e. the same numbers once rounded as NOAA printed them.
//
// X, H and F (and their rates) cannot be held to their sixth decimal: NOAA's north component
// differs from this code's by up to 7.2e-4 nT (about 1e-8 of the field), while Y agrees to the
// printed half unit. An independent long-double evaluation of the north component by finite
// differences of the potential V agrees with this code to 2e-7 nT, and NOAA's table is
// self-consistent (its H and F follow from its X), so the difference is in NOAA's generator's
// spherical north component. It reaches H and F fully, and Z through the rotation to geodetic
// axes, scaled by sin(geocentric - geodetic latitude) <= 0.0034. Those elements get that
// discrepancy as extra tolerance: 1e-3 nT (2e-6 nT/year for the rates) -- still 100 times finer
// than the coefficients' own 0.1 nT.
constexpr double kNorthDiscrepancyNt = 1e-3;
constexpr double kNorthRateDiscrepancyNt = 2e-6;
constexpr double kMaxLatitudeTilt = 0.0034;  // sin(0.19 deg), the largest geocentric-geodetic tilt

// Extra tolerance beyond half a printed unit, by element (D I H X Y Z F).
constexpr std::array<double, 7> kExtra{0, 0, kNorthDiscrepancyNt, kNorthDiscrepancyNt, 0,
                                       kNorthDiscrepancyNt * kMaxLatitudeTilt, kNorthDiscrepancyNt};
constexpr std::array<double, 7> kExtraRate{0, 0, kNorthRateDiscrepancyNt, kNorthRateDiscrepancyNt, 0,
                                           kNorthRateDiscrepancyNt * kMaxLatitudeTilt, kNorthRateDiscrepancyNt};

void expect_matches(double got, const Printed& expected, double extra, const std::string& what, const NoaaPoint& p) {
    // 1e-4 of a half unit (5e-11 nT) covers the double rounding of the sums (about 1e-15 of the
    // field) and of the printed value: one Y in the table sits 8e-12 nT inside its half unit.
    EXPECT_NEAR(got, expected.value, expected.half_unit * (1.0 + 1e-4) + extra)
        << what << " at test values line " << p.line << " (" << p.year << ", " << p.altitude_km << " km, "
        << p.latitude << ", " << p.longitude << ")";
}

TEST(WmmNoaaTestValues, AllHundredPointsMatchThePrintedValues) {
    const std::vector<NoaaPoint> points = noaa_points();
    ASSERT_EQ(points.size(), 100u);
    std::array<double, 14> worst{};
    for (const NoaaPoint& p : points) {
        const WmmResult r = field_at(p.latitude, p.longitude, p.altitude_km, p.year);
        EXPECT_FALSE(r.outside_validity);
        const std::array<double, 7> got = as_array(r.field);
        const std::array<double, 7> got_rates = as_array(r.change_per_year);
        for (std::size_t i = 0; i < 7; ++i) {
            expect_matches(got[i], p.elements[i], kExtra[i], kElementNames[i], p);
            expect_matches(got_rates[i], p.rates[i], kExtraRate[i], std::string("d/dt ") + kElementNames[i], p);
            worst[i] = std::max(worst[i], std::abs(got[i] - p.elements[i].value));
            worst[7 + i] = std::max(worst[7 + i], std::abs(got_rates[i] - p.rates[i].value));
        }
    }
    for (std::size_t i = 0; i < 7; ++i) {
        std::printf("worst |%s - NOAA| %.3g, d/dt %.3g\n", kElementNames[i], worst[i], worst[7 + i]);
    }
}

// ---------------------------------------------------------------------------------------------
// The COF parser

// A number is the view's characters only: a view of "12" inside "123" is 12, and a view that
// stops inside a number's exponent is no number.
TEST(ParseFiniteDouble, ReadsTheViewAndNothingPastIt) {
    const std::string text = "123 4e5";
    EXPECT_EQ(parse_finite_double(std::string_view(text).substr(0, 2)), 12.0);
    EXPECT_EQ(parse_finite_double(std::string_view(text).substr(0, 3)), 123.0);
    EXPECT_FALSE(parse_finite_double(std::string_view(text).substr(4, 2)));
    EXPECT_EQ(parse_finite_double(std::string_view(text).substr(4, 3)), 4e5);
    // One leading '+' is a sign, as from_chars alone would not take it; a second is no number.
    EXPECT_EQ(parse_finite_double("+5"), 5.0);
    EXPECT_FALSE(parse_finite_double("++5"));
}

TEST(WmmCoefficients, ParsesTheShippedFile) {
    const WmmModel& m = wmm2025();
    EXPECT_EQ(m.name, "WMM-2025");
    EXPECT_EQ(m.epoch, 2025.0);
    EXPECT_EQ(m.release_date, "11/13/2024");
    EXPECT_EQ(m.valid_from(), 2025.0);
    EXPECT_EQ(m.valid_until(), 2030.0);
    EXPECT_EQ(m.terms[1][0].g, -29351.8);
    EXPECT_EQ(m.terms[1][0].g_dot, 12.0);
    EXPECT_EQ(m.terms[1][1].h, 4545.4);
    EXPECT_EQ(m.terms[1][1].h_dot, -21.5);
    EXPECT_EQ(m.terms[12][12].g, -0.7);
    EXPECT_EQ(m.terms[12][12].h, 0.2);
    EXPECT_EQ(m.terms[12][12].g_dot, -0.1);
    EXPECT_EQ(m.terms[12][12].h_dot, -0.1);
}

std::vector<std::string> cof_lines() {
    std::vector<std::string> lines;
    const std::string text = io::read_file(kCofPath);  // outlives the views into it
    for (std::string_view line : split_lines(text)) lines.emplace_back(line);
    return lines;
}

std::string joined_lines(const std::vector<std::string>& lines, std::string_view end = "\n") {
    std::string text;
    for (const std::string& line : lines) (text += line) += end;
    return text;
}

std::string cof_error_of(const std::string& text) {
    try {
        parse_wmm_coefficients(text, "test.COF");
    } catch (const ParseError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no ParseError for:\n" << text;
    return {};
}

// The shipped file with line `line_number` (1-based) replaced.
std::string cof_with_line(int line_number, const std::string& replacement) {
    std::vector<std::string> lines = cof_lines();
    lines.at(static_cast<std::size_t>(line_number - 1)) = replacement;
    return joined_lines(lines);
}

std::string cof_without_line(int line_number) {
    std::vector<std::string> lines = cof_lines();
    lines.erase(lines.begin() + (line_number - 1));
    return joined_lines(lines);
}

TEST(WmmCoefficients, AcceptsCrlfAndTrailingBlankLines) {
    const WmmModel m = parse_wmm_coefficients(joined_lines(cof_lines(), "\r\n") + "\n  \n", "crlf.COF");
    EXPECT_EQ(m.terms[7][3].g, wmm2025().terms[7][3].g);
    EXPECT_EQ(m.terms[12][11].g, -1.3);
}

TEST(WmmCoefficients, RefusesABadHeader) {
    EXPECT_THAT(cof_error_of(""), AllOf(HasSubstr("test.COF:1:"), HasSubstr("no header")));
    EXPECT_THAT(cof_error_of(cof_with_line(1, "2025.0 WMM-2025")),
                AllOf(HasSubstr("test.COF:1:"), HasSubstr("header has 2 fields"), HasSubstr("EPOCH MODEL MM/DD/YYYY")));
    EXPECT_THAT(cof_error_of(cof_with_line(1, "20x5.0 WMM-2025 11/13/2024")),
                AllOf(HasSubstr("test.COF:1:"), HasSubstr("epoch '20x5.0' is not a finite number")));
    EXPECT_THAT(cof_error_of(cof_with_line(1, "2025.0 2025 11/13/2024")),
                AllOf(HasSubstr("test.COF:1:"), HasSubstr("model name '2025' is a number")));
    EXPECT_THAT(cof_error_of(cof_with_line(1, "2025.0 WMM-2025 2024-11-13")),
                AllOf(HasSubstr("test.COF:1:"), HasSubstr("release date '2024-11-13' is not MM/DD/YYYY")));
    EXPECT_THAT(cof_error_of(cof_with_line(1, "2025.0 WMM-2025 02/29/2023")),
                AllOf(HasSubstr("test.COF:1:"), HasSubstr("day 29 is outside 1..28"), HasSubstr("not a leap year")));
    // Each group all digits: a letter after a digit is no date, though a number starts there.
    EXPECT_THAT(cof_error_of(cof_with_line(1, "2025.0 WMM-2025 1a/13/2024")),
                AllOf(HasSubstr("test.COF:1:"), HasSubstr("release date '1a/13/2024' is not MM/DD/YYYY")));
}

TEST(WmmCoefficients, RefusesABadRowNamingTheLineAndField) {
    EXPECT_THAT(cof_error_of(cof_with_line(3, "  1  1   -1410.8    4545.4        9.7")),
                AllOf(HasSubstr("test.COF:3:"), HasSubstr("6 fields"), HasSubstr("found 5")));
    EXPECT_THAT(cof_error_of(cof_with_line(2, "  1.0  0  -29351.8 0.0 12.0 0.0")),
                AllOf(HasSubstr("test.COF:2:"), HasSubstr("n '1.0' is not a whole number")));
    EXPECT_THAT(cof_error_of(cof_with_line(2, "  13  0  -29351.8 0.0 12.0 0.0")),
                AllOf(HasSubstr("test.COF:2:"), HasSubstr("degree n = 13 is outside 1..12")));
    EXPECT_THAT(cof_error_of(cof_with_line(5, "  2  3  1649.3 -815.1 -8.0 -12.1")),
                AllOf(HasSubstr("test.COF:5:"), HasSubstr("order m = 3 is outside 0..n = 0..2")));
    EXPECT_THAT(cof_error_of(cof_with_line(5, "  2  -1  1649.3 -815.1 -8.0 -12.1")),
                AllOf(HasSubstr("test.COF:5:"), HasSubstr("order m = -1")));
    EXPECT_THAT(cof_error_of(cof_with_line(4, "  2  0  nan 0.0 -11.6 0.0")),
                AllOf(HasSubstr("test.COF:4:"), HasSubstr("g 'nan' is not a finite number")));
    EXPECT_THAT(cof_error_of(cof_with_line(4, "  2  0  -2556.6 0.0 -11.6x 0.0")),
                AllOf(HasSubstr("test.COF:4:"), HasSubstr("g_dot '-11.6x'")));
    EXPECT_THAT(cof_error_of(cof_with_line(4, "  2  0  -2556.6 3.0 -11.6 0.0")),
                AllOf(HasSubstr("test.COF:4:"), HasSubstr("h and h_dot must be 0 where m = 0")));
    EXPECT_THAT(cof_error_of(cof_with_line(10, "")), AllOf(HasSubstr("test.COF:10:"), HasSubstr("blank line")));
}

TEST(WmmCoefficients, RefusesADuplicateNamingBothLines) {
    // Line 3 (n = 1, m = 1) becomes a second copy of line 2 (n = 1, m = 0).
    EXPECT_THAT(cof_error_of(cof_with_line(3, cof_lines()[1])),
                AllOf(HasSubstr("test.COF:3:"), HasSubstr("n = 1, m = 0 appears twice (first on line 2)")));
}

TEST(WmmCoefficients, RefusesAMissingCoefficientAtTheEndOfTheTable) {
    // Without line 91 (n = 12, m = 12) the first line of 9s moves up to line 91.
    EXPECT_THAT(cof_error_of(cof_without_line(91)),
                AllOf(HasSubstr("test.COF:91:"), HasSubstr("1 of the 90 coefficients (n, m) missing: (12, 12)")));
    EXPECT_THAT(cof_error_of(cof_without_line(91)), Not(HasSubstr("...")))
        << "every coefficient missing is named: nothing is left to elide";
    // More than five missing: the first five are named, then an ellipsis (lines 86 to 91 gone,
    // n = 12 and m = 7 to 12).
    std::vector<std::string> lines = cof_lines();
    lines.erase(lines.begin() + 85, lines.begin() + 91);
    EXPECT_THAT(cof_error_of(joined_lines(lines)),
                HasSubstr("6 of the 90 coefficients (n, m) missing: (12, 7) (12, 8) (12, 9) (12, 10) (12, 11) ..."));
    // A zonal term (m = 0) is a coefficient like any other: without line 4 (n = 2, m = 0).
    EXPECT_THAT(cof_error_of(cof_without_line(4)), HasSubstr("1 of the 90 coefficients (n, m) missing: (2, 0)"));
    // The dipole's own terms too, the first of the table: without line 2 (n = 1, m = 0).
    EXPECT_THAT(cof_error_of(cof_without_line(2)), HasSubstr("1 of the 90 coefficients (n, m) missing: (1, 0)"));
}

TEST(WmmCoefficients, RefusesAMissingOrIncompleteTerminatorAndTextAfterIt) {
    std::vector<std::string> lines = cof_lines();
    ASSERT_EQ(lines.size(), 93u);
    const std::string second_terminator = lines.back();
    lines.pop_back();
    EXPECT_THAT(cof_error_of(joined_lines(lines)),
                AllOf(HasSubstr("test.COF:93:"), HasSubstr("expected the second terminating line of 9s")));
    lines.pop_back();
    EXPECT_THAT(cof_error_of(joined_lines(lines)),
                AllOf(HasSubstr("test.COF:91:"), HasSubstr("ends without the two terminating lines of 9s")));
    EXPECT_THAT(cof_error_of(joined_lines(cof_lines()) + "\n 1 0 1.0 0.0 0.0 0.0\n"),
                AllOf(HasSubstr("test.COF:95:"), HasSubstr("text after the terminating lines")));
    // A terminating line is any line of four or more 9s, not only NOAA's 48.
    std::vector<std::string> short_nines = cof_lines();
    short_nines[short_nines.size() - 2] = "9999";
    short_nines.back() = "99999";
    EXPECT_NO_THROW(parse_wmm_coefficients(joined_lines(short_nines), "test.COF"));
}

// ---------------------------------------------------------------------------------------------
// Dates

TEST(WmmDates, CalendarDateToDecimalYearCountsLeapDays) {
    EXPECT_EQ(decimal_year_of_date(2024, 1, 1), 2024.0);
    EXPECT_DOUBLE_EQ(decimal_year_of_date(2024, 3, 1), 2024.0 + 60.0 / 366.0);  // 31 + 29 days before
    EXPECT_DOUBLE_EQ(decimal_year_of_date(2025, 3, 1), 2025.0 + 59.0 / 365.0);  // 31 + 28
    EXPECT_DOUBLE_EQ(decimal_year_of_date(2024, 12, 31), 2024.0 + 365.0 / 366.0);
    EXPECT_DOUBLE_EQ(decimal_year_of_date(2025, 12, 31), 2025.0 + 364.0 / 365.0);
    EXPECT_DOUBLE_EQ(decimal_year_of_date(2000, 12, 31), 2000.0 + 365.0 / 366.0);  // 400-year rule
    EXPECT_DOUBLE_EQ(decimal_year_of_date(2100, 12, 31), 2100.0 + 364.0 / 365.0);  // 100-year rule
}

std::string date_error_of(int year, int month, int day) {
    try {
        decimal_year_of_date(year, month, day);
    } catch (const ParseError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no ParseError for " << year << "-" << month << "-" << day;
    return {};
}

TEST(WmmDates, RefusesDatesThatDoNotExist) {
    EXPECT_NO_THROW(decimal_year_of_date(2028, 2, 29));
    EXPECT_NO_THROW(decimal_year_of_date(2000, 2, 29));
    EXPECT_THAT(date_error_of(2027, 2, 29), AllOf(HasSubstr("2027-02-29"), HasSubstr("not a leap year")));
    EXPECT_THAT(date_error_of(1900, 2, 29), HasSubstr("not a leap year"));
    // Only February the 29th is a leap year's question: the 30th is in no year, leap or not.
    EXPECT_THAT(date_error_of(2024, 2, 30), AllOf(HasSubstr("day 30 is outside 1..29"), Not(HasSubstr("leap"))));
    EXPECT_THAT(date_error_of(2027, 2, 30), Not(HasSubstr("leap")));
    EXPECT_THAT(date_error_of(2026, 13, 1), HasSubstr("month 13 is outside 1..12"));
    EXPECT_THAT(date_error_of(2026, 4, 31), HasSubstr("day 31 is outside 1..30"));
    EXPECT_THAT(date_error_of(2026, 1, 0), HasSubstr("day 0 is outside 1..31"));
    EXPECT_THAT(date_error_of(0, 1, 1), HasSubstr("year 0 is outside 1..9999"));
    EXPECT_THAT(date_error_of(10000, 1, 1), HasSubstr("year 10000 is outside 1..9999"));
    EXPECT_NO_THROW(decimal_year_of_date(9999, 12, 31)) << "both ends of the range are dates";
    EXPECT_NO_THROW(decimal_year_of_date(1, 1, 1));
}

// Every month's last day is a date and the day after it is not, December's 31st and 32nd too
// (a common year; a leap year's February has 29).
TEST(WmmDates, EachMonthEndsOnItsOwnLastDay) {
    const std::array<int, 12> lengths{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    for (int month = 1; month <= 12; ++month) {
        const int last = lengths[static_cast<std::size_t>(month - 1)];
        EXPECT_NO_THROW(decimal_year_of_date(2026, month, last)) << "month " << month;
        EXPECT_THAT(date_error_of(2026, month, last + 1),
                    HasSubstr(fmt::format("day {} is outside 1..{} for 2026-{:02}", last + 1, last, month)));
    }
    EXPECT_NO_THROW(decimal_year_of_date(2028, 2, 29));
}

TEST(WmmDates, ParsesIsoDatesAndDecimalYears) {
    EXPECT_DOUBLE_EQ(parse_decimal_year("2025-07-02"), 2025.0 + 182.0 / 365.0);
    EXPECT_EQ(parse_decimal_year("2027.5"), 2027.5);
    EXPECT_EQ(parse_decimal_year(" 2026 "), 2026.0);
    EXPECT_THAT([] { parse_decimal_year("2026-02-30"); },
                ::testing::ThrowsMessage<ParseError>(HasSubstr("day 30 is outside 1..28")));
}

TEST(WmmDates, RefusesOtherTextNamingBothForms) {
    for (const char* text : {"2025-7-2", "2025/07/02", "tomorrow", "", "2025.5x", "nan", "2025-07-02T00:00"}) {
        try {
            parse_decimal_year(text);
            ADD_FAILURE() << "accepted '" << text << "'";
        } catch (const ParseError& e) {
            EXPECT_THAT(e.what(), AllOf(HasSubstr("'" + std::string(text) + "' is not a date"),
                                        HasSubstr("YYYY-MM-DD"), HasSubstr("decimal year")));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Validity and ranges

TEST(WmmValidity, RefusesDatesOutsideTheModelNamingItsRange) {
    for (double year : {2024.999, 2030.001, 1990.0}) {
        EXPECT_THAT([&] { field_at(45, 7, 0, year); },
                    ::testing::ThrowsMessage<WmmValidityError>(
                        AllOf(HasSubstr("outside the validity of WMM-2025"), HasSubstr("2025.0 to 2030.0"))))
            << year;
    }
    EXPECT_THAT([] { field_at(45, 7, 0, std::nan("")); },
                ::testing::ThrowsMessage<WmmRangeError>(HasSubstr("not a finite decimal year")));
}

TEST(WmmValidity, BothEndsOfTheValidityAreInside) {
    for (double year : {2025.0, 2030.0}) {
        const WmmResult r = field_at(45, 7, 0, year);
        EXPECT_FALSE(r.outside_validity) << year;
        EXPECT_TRUE(r.warning.empty()) << year;
    }
}

TEST(WmmValidity, OverrideExtrapolatesLinearlyAndSaysSo) {
    const WmmOptions allow{.allow_outside_validity = true};
    const WmmResult end = field_at(45, 7, 0, 2030.0, allow);
    const WmmResult after = field_at(45, 7, 0, 2031.0, allow);
    EXPECT_TRUE(after.outside_validity);
    EXPECT_THAT(after.warning, AllOf(HasSubstr("2025.0 to 2030.0"), HasSubstr("extrapolated")));
    // X, Y, Z are linear in time: one year on is the end value plus one year's rate.
    EXPECT_NEAR(after.field.north_nt, end.field.north_nt + end.change_per_year.north_nt, 1e-6);
    EXPECT_NEAR(after.field.east_nt, end.field.east_nt + end.change_per_year.east_nt, 1e-6);
    EXPECT_NEAR(after.field.down_nt, end.field.down_nt + end.change_per_year.down_nt, 1e-6);
    EXPECT_THAT([] { field_at(45, 7, 0, std::nan(""), WmmOptions{.allow_outside_validity = true}); },
                ::testing::Throws<WmmRangeError>());
}

TEST(WmmRanges, RefusesBadLatitudeLongitudeAndAltitudeNamingTheRange) {
    const auto refused = [](double lat, double lon, double alt, const std::string& what, const std::string& range) {
        EXPECT_THAT([&] { field_at(lat, lon, alt, 2026.0); },
                    ::testing::ThrowsMessage<WmmRangeError>(AllOf(HasSubstr(what), HasSubstr(range))))
            << lat << " " << lon << " " << alt;
    };
    refused(90.0001, 0, 0, "latitude 90.0001 deg is out of range", "-90 deg to 90 deg");
    refused(-91, 0, 0, "latitude -91 deg", "-90 deg to 90 deg");
    refused(std::nan(""), 0, 0, "latitude nan deg is not a finite number", "-90 deg to 90 deg");
    refused(0, -180.5, 0, "longitude -180.5 deg is out of range", "-180 deg to 360 deg");
    refused(0, 360.5, 0, "longitude 360.5", "-180 deg to 360 deg");
    refused(0, INFINITY, 0, "longitude inf deg is not a finite number", "-180 deg to 360 deg");
    refused(0, 0, -1.01, "altitude -1.01 km is out of range", "-1 km to 850 km");
    refused(0, 0, 850.5, "altitude 850.5 km", "-1 km to 850 km");
}

TEST(WmmRanges, AcceptsTheEndsOfEachRangeAndBothLongitudeConventions) {
    EXPECT_NO_THROW(field_at(0, -180, -1, 2026.0));
    EXPECT_NO_THROW(field_at(0, 360, 850, 2026.0));
    const WmmResult west = field_at(-80, -120, 0, 2027.5);
    const WmmResult east = field_at(-80, 240, 0, 2027.5);
    const std::array<double, 7> a = as_array(west.field), b = as_array(east.field);
    for (std::size_t i = 0; i < 7; ++i) EXPECT_NEAR(a[i], b[i], 1e-8) << kElementNames[i];
}

// ---------------------------------------------------------------------------------------------
// The geographic poles

TEST(WmmPoles, DeclinationIsUndefinedAtThePoleButTheRestIsThere) {
    for (double lat : {90.0, -90.0}) {
        const WmmResult r = field_at(lat, 30, 0, 2026.0);
        EXPECT_TRUE(std::isnan(r.field.declination_deg)) << lat;
        EXPECT_TRUE(std::isnan(r.change_per_year.declination_deg)) << lat;
        for (double v : {r.field.inclination_deg, r.field.horizontal_nt, r.field.north_nt, r.field.east_nt,
                         r.field.down_nt, r.field.total_nt, r.change_per_year.total_nt}) {
            EXPECT_TRUE(std::isfinite(v)) << lat;
        }
        EXPECT_GT(r.field.horizontal_nt, 500.0) << lat;  // the dip poles are not at the geographic ones
        EXPECT_NEAR(r.field.total_nt, std::hypot(r.field.horizontal_nt, r.field.down_nt), 1e-9);
    }
}

// At the pole the horizontal field is one vector; north and east are its components along the
// given meridian's limit, so the angle between them turns with the longitude (one way at the
// north pole, the other at the south), while H, Z and F do not change.
TEST(WmmPoles, ThePolesHorizontalFieldIsOneVectorSeenFromEachMeridian) {
    for (double lat : {90.0, -90.0}) {
        const WmmResult zero = field_at(lat, 0, 0, 2026.0);
        const WmmResult turned = field_at(lat, 100, 0, 2026.0);
        EXPECT_NEAR(turned.field.horizontal_nt, zero.field.horizontal_nt, 1e-8);
        EXPECT_NEAR(turned.field.down_nt, zero.field.down_nt, 1e-8);
        const double angle = [](const WmmResult& r) { return std::atan2(r.field.east_nt, r.field.north_nt); }(zero);
        const double turned_angle = std::atan2(turned.field.east_nt, turned.field.north_nt);
        const double expected_turn = (lat > 0 ? 100.0 : -100.0) * std::numbers::pi / 180.0;
        EXPECT_NEAR(std::remainder(turned_angle - angle - expected_turn, 2 * std::numbers::pi), 0.0, 1e-12) << lat;
    }
}

TEST(WmmPoles, NorthAndEastAtThePoleAreTheLimitsAlongTheMeridian) {
    for (double lat : {90.0, -90.0}) {
        const WmmResult pole = field_at(lat, -121, 28, 2025.0);
        const WmmResult near = field_at(std::copysign(89.999999, lat), -121, 28, 2025.0);  // 11 cm away
        EXPECT_NEAR(pole.field.north_nt, near.field.north_nt, 0.01) << lat;
        EXPECT_NEAR(pole.field.east_nt, near.field.east_nt, 0.01) << lat;
        EXPECT_NEAR(pole.field.down_nt, near.field.down_nt, 0.01) << lat;
        EXPECT_TRUE(std::isfinite(near.field.declination_deg));
    }
}

}  // namespace
}  // namespace magcald
