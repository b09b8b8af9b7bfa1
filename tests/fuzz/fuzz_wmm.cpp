// The World Magnetic Model coefficient file (core/wmm, as io/wmm_file reads it): any text
// either parses or is refused with a ParseError; a parsed model evaluates anywhere in its
// range without undefined behaviour, and its field's components agree with each other. The
// first line also goes to the date parser (`--date`).
#include "fuzz_support.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/wmm.hpp"

#include <array>
#include <cmath>
#include <string_view>

namespace {

using magcald::fuzz::check;

void check_date_parser(std::string_view text) {
    const std::string_view first_line = text.substr(0, text.find('\n'));
    try {
        const double year = magcald::parse_decimal_year(first_line);
        check(std::isfinite(year), "a non-finite decimal year");
    } catch (const magcald::ParseError&) {
    }
}

// Places that reach the model's special cases: both poles, the date line, the altitude limits.
constexpr std::array<magcald::GeodeticPosition, 5> kPlaces{{
    {0.0, 0.0, 0.0},
    {90.0, 45.0, 850.0},
    {-90.0, -180.0, -1.0},
    {51.5, 359.9, 0.1},
    {-33.9, 151.2, 10.0},
}};

void check_evaluation(const magcald::WmmModel& model) {
    check(model.valid_until() > model.valid_from() || !std::isfinite(model.epoch), "an empty validity");
    for (const magcald::GeodeticPosition& place : kPlaces) {
        magcald::WmmResult result;
        try {
            result = magcald::evaluate(model, place, model.epoch + 1.0);
        } catch (const magcald::WmmRangeError&) {
            continue;  // an epoch the date checks refuse (e.g. too large to add a year to)
        }
        const magcald::MagneticElements& f = result.field;
        if (!std::isfinite(f.total_nt) || !std::isfinite(f.horizontal_nt) || !std::isfinite(f.down_nt)) continue;
        const double scale = std::max(1.0, f.total_nt * f.total_nt);
        check(std::abs(f.total_nt * f.total_nt - (f.horizontal_nt * f.horizontal_nt + f.down_nt * f.down_nt)) <=
                  1e-6 * scale,
              "F^2 != H^2 + Z^2");
        check(f.horizontal_nt >= 0 && f.total_nt >= 0, "a negative intensity");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text = magcald::fuzz::as_text(data, size);
    check_date_parser(text);
    magcald::WmmModel model;
    try {
        model = magcald::parse_wmm_coefficients(text, "fuzz.COF");
    } catch (const magcald::ParseError&) {
        return 0;
    }
    check(model.name.size() <= text.size(), "a model name longer than the file");
    check(std::isfinite(model.epoch), "a non-finite epoch");
    check_evaluation(model);
    return 0;
}
