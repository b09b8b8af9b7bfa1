// The sample CSV parser (core/sample_csv): any text either parses or is refused with a
// ParseError; what parses survives its own format unchanged, and holds only counts the chip
// can give.
#include "fuzz_support.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/sample_csv.hpp"

#include <cmath>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using magcald::fuzz::check;
    magcald::SampleCsv parsed;
    try {
        parsed = magcald::parse_sample_csv(magcald::fuzz::as_text(data, size), "fuzz.csv");
    } catch (const magcald::ParseError&) {
        return 0;  // refused, with a message: the expected outcome for most inputs
    }
    check(parsed.saturated_rows_skipped >= 0, "a negative count of skipped rows");
    for (const magcald::Sample& s : parsed.samples) {
        for (int axis = 0; axis < 3; ++axis) {
            const double v = s.raw[axis];
            check(std::isfinite(v) && v >= -32768 && v <= 32767, "a raw value outside the counts' range");
            check(v != -4096, "a saturated row was kept");
        }
        check(!s.turn_deg || std::isfinite(*s.turn_deg), "a non-finite turn");
        check(!s.turn_deg || s.face, "a turn without a face");
    }
    // What parsed formats to a text that parses to the same samples.
    const std::string text = magcald::format_sample_csv(parsed.samples);
    const magcald::SampleCsv again = magcald::parse_sample_csv(text, "formatted.csv");
    check(again.samples.size() == parsed.samples.size(), "the formatted samples reparse to another count");
    check(magcald::format_sample_csv(again.samples) == text, "the formatted samples do not survive a round trip");
    return 0;
}
