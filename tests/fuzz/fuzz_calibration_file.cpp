// The calibration file (core/calibration_file): any text either parses or is refused with a
// ParseError; what parses is a calibration the file's own rules accept, and it survives
// format_calibration unchanged (the documented exact round trip).
#include "fuzz_support.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"

#include <array>
#include <span>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using magcald::fuzz::check;
    magcald::Calibration cal;
    try {
        cal = magcald::parse_calibration(magcald::fuzz::as_text(data, size), "fuzz.conf");
    } catch (const magcald::ParseError&) {
        return 0;
    }
    try {
        magcald::validate_calibration_values(cal.matrix, cal.offset_ut);
    } catch (const magcald::ParseError&) {
        check(false, "a parsed calibration fails the validation the parser applies");
    }
    const std::string text = magcald::format_calibration(cal);
    const magcald::Calibration again = magcald::parse_calibration(text, "formatted.conf");
    check(magcald::format_calibration(again) == text, "a parsed calibration does not survive a round trip");
    // The D-Bus path (SetCalibration) rebuilds a calibration from its parts and detail keys:
    // the same one, but for the gain and chip, which the daemon records.
    const std::array<double, 9> row_major{cal.matrix(0, 0), cal.matrix(0, 1), cal.matrix(0, 2),
                                          cal.matrix(1, 0), cal.matrix(1, 1), cal.matrix(1, 2),
                                          cal.matrix(2, 0), cal.matrix(2, 1), cal.matrix(2, 2)};
    magcald::Calibration rebuilt = magcald::calibration_from_parts(
        row_major, std::span<const double>(cal.offset_ut.data(), 3), magcald::method_name(cal.method),
        magcald::calibration_detail_keys(cal));
    rebuilt.gain_lsb_per_gauss = cal.gain_lsb_per_gauss;
    rebuilt.chip = cal.chip;
    check(magcald::format_calibration(rebuilt) == text, "calibration_from_parts does not rebuild the calibration");
    return 0;
}
