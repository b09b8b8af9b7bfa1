// The daemon's config file (service/config, read by the strict INI reader core/ini): any text
// either parses or is refused with a ParseError; the INI reader's entries are what the text
// says (one line each, never split); a parsed config holds only values in the documented ranges.
#include "fuzz_support.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/ini.hpp"
#include "magcald/service/config.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

namespace {

using magcald::fuzz::check;

// Every entry lies inside the text, on the line it names, and holds no line break.
void check_ini_entries(std::string_view text, bool inline_comments) {
    std::vector<magcald::IniEntry> entries;
    try {
        entries = magcald::parse_ini(text, "fuzz.ini", magcald::IniOptions{.inline_comments = inline_comments});
    } catch (const magcald::ParseError&) {
        return;
    }
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    int previous_line = 0;
    for (const magcald::IniEntry& e : entries) {
        check(!e.key.empty(), "an entry without a key");
        check(e.key.data() >= begin && e.key.data() + e.key.size() <= end, "a key outside the text");
        check(e.value.data() >= begin && e.value.data() + e.value.size() <= end, "a value outside the text");
        check(e.line > previous_line, "entries out of line order");
        previous_line = e.line;
        check(e.key.find('\n') == std::string_view::npos && e.value.find('\n') == std::string_view::npos,
              "an entry spans lines");
        check(e.value.find('\0') == std::string_view::npos, "a NUL byte in a value");
        // The line number is the text's: count the line breaks before the key.
        const std::string_view before(begin, static_cast<std::size_t>(e.key.data() - begin));
        const auto breaks = static_cast<int>(std::count(before.begin(), before.end(), '\n'));
        check(e.line == breaks + 1, "an entry names the wrong line");
    }
}

void check_config_ranges(const magcald::service::DaemonConfig& c) {
    check(!c.device.empty(), "an empty device");
    // The config's own range: the QMC5883L's fastest (200 Hz); each chip checks its own.
    check(c.sample_rate_hz >= 0.1 && c.sample_rate_hz <= 200, "SampleRate outside [0.1, 200]");
    check(c.signal_rate_hz >= 0.1 && c.signal_rate_hz <= 1000, "SignalRate outside [0.1, 1000]");
    check(c.address <= 0x7f, "an address wider than 7 bits");
    check(c.mount_rotation_deg.allFinite(), "a non-finite mount rotation");
    check(std::isfinite(c.declination_deg), "a non-finite declination");
    check(!c.declination_auto || c.location, "Declination=auto without a location");
    check(c.disturbance_hold_sec >= 0 && c.disturbance_hold_sec <= 60, "DisturbanceHoldSec outside [0, 60]");
    check(!std::isnan(c.disturbance_percent), "a NaN disturbance threshold");
    check(c.calibration_path.empty() || c.calibration_path.front() == '/', "a relative CalibrationPath");
    check(c.wmm_model_path.empty() || c.wmm_model_path.front() == '/', "a relative Model path");
    // The period the daemon derives from the rate must be a sane number of microseconds.
    const double period_usec = 1e6 / c.sample_rate_hz;
    check(period_usec >= 1e6 / 200 && period_usec <= 1e7, "a sample period outside its range");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text = magcald::fuzz::as_text(data, size);
    check_ini_entries(text, true);
    check_ini_entries(text, false);
    try {
        const magcald::service::DaemonConfig config = magcald::service::parse_config(text, "fuzz.conf");
        check_config_ranges(config);
        (void)config.measurement_settings();
        (void)config.disturbance_limits();
        check(config.mount_matrix().allFinite(), "a non-finite mount matrix");
    } catch (const magcald::ParseError&) {
    }
    return 0;
}
