#include "magcald/cli/status_report.hpp"

#include "magcald/core/heading.hpp"
#include "magcald/core/utc_time.hpp"

#include <fmt/format.h>

#include <cmath>
#include <optional>

namespace magcald::cli {
namespace {

constexpr const char* kDaemonName = "org.magcald.Magnetometer1";

// "Label:" padded to the value column, as calibrate's report does ("Field:         48.50 uT").
std::string row(std::string_view label, std::string_view value) {
    return fmt::format("{:<15}{}\n", std::string(label) + ":", value);
}
// A second line under the value column.
std::string more(std::string_view value) { return fmt::format("{:<15}{}\n", "", value); }

bool known(const std::optional<double>& value) { return value && std::isfinite(*value); }

std::string text_or(const BusProperties& p, std::string_view name, std::string_view fallback = "") {
    return bus_text(p, name).value_or(std::string(fallback));
}

std::string degrees(double value, int decimals = 1) {
    std::string text = fmt::format("{:.{}f}", value, decimals);
    if (text.starts_with('-') && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
    return text + "°";
}

std::string heading_text(double value) { return degrees(heading_to_tenth(value)); }

std::string signed_degrees(double value) {
    const std::string text = degrees(value);
    return text.starts_with('-') || text == "0.0°" ? text : "+" + text;
}

std::string declination_source_words(const std::string& source) {
    if (source == "model") return "the World Magnetic Model at the location";
    if (source == "config") return "the config's Declination=, 0 when unset";
    if (source == "fallback") return "a fallback: the model is unavailable";
    return source.empty() ? "unknown source" : source;
}

std::string state_rows(const BusProperties& p) {
    const std::string state = text_or(p, "State", "unknown");
    const std::string detail = text_or(p, "StateDetail");
    std::string out = row("State", state);
    if (!detail.empty()) out += more(detail);
    return out;
}

std::string heading_rows(const BusProperties& p) {
    const std::optional<double> heading = bus_number(p, "Heading");
    const std::optional<double> true_heading = bus_number(p, "TrueHeading");
    const std::optional<double> declination = bus_number(p, "Declination");
    std::string out;
    if (known(heading)) {
        out += row("Heading", heading_text(*heading) + " magnetic");
    } else {
        // The daemon publishes NaN rather than a wrong heading; State/StateDetail or the tilt say why.
        const std::string tilt_detail = text_or(p, "TiltState") == "unknown" ? text_or(p, "TiltDetail") : "";
        out += row("Heading", tilt_detail.empty() ? "none (no valid sample: see State)" : "none: " + tilt_detail);
    }
    const std::string source = declination_source_words(text_or(p, "DeclinationSource"));
    if (known(true_heading)) out += row("True heading", heading_text(*true_heading));
    if (known(declination)) out += row("Declination", fmt::format("{} (from {})", signed_degrees(*declination), source));
    return out;
}

std::string tilt_rows(const BusProperties& p) {
    const std::optional<std::string> tilt_state = bus_text(p, "TiltState");
    if (!tilt_state) return {};
    if (*tilt_state == "none") return row("Tilt", "not measured (no accelerometer: the heading assumes a level body)");
    const std::optional<double> pitch = bus_number(p, "Pitch");
    const std::optional<double> roll = bus_number(p, "Roll");
    std::string value;
    if (known(pitch) && known(roll)) value = fmt::format("pitch {}, roll {} ({})", degrees(*pitch), degrees(*roll), *tilt_state);
    else value = *tilt_state;
    std::string out = row("Tilt", value);
    if (const std::string detail = text_or(p, "TiltDetail"); !detail.empty() && detail != text_or(p, "StateDetail"))
        out += more(detail);
    return out;
}

std::string filter_rows(const BusProperties& p) {
    const std::optional<std::string> filter_state = bus_text(p, "FilterState");
    if (!filter_state || *filter_state == "none") return {};  // no gyroscope: nothing to show
    std::string value = "attitude filter " + *filter_state;
    if (const std::optional<double> rate = bus_number(p, "RateOfTurn"); known(rate))
        value += fmt::format(", rate of turn {:.1f}°/s", *rate);
    std::string out = row("Gyroscope", value);
    // Often the same words as StateDetail (which shows them already).
    if (const std::string detail = text_or(p, "FilterDetail"); !detail.empty() && detail != text_or(p, "StateDetail"))
        out += more(detail);
    return out;
}

std::string calibration_rows(const BusProperties& p, std::uint64_t now_usec) {
    const BusValue* calibrated = find_bus_value(p, "Calibrated");
    const bool is_calibrated = calibrated && std::holds_alternative<bool>(*calibrated) && std::get<bool>(*calibrated);
    const std::string path = text_or(p, "CalibrationPath");
    if (!is_calibrated) {
        std::string out = row("Calibration", "none: the raw field is used (run magcald calibrate)");
        if (!path.empty()) out += more("read from " + path + " (absent or not applied)");
        return out;
    }
    std::string value = text_or(p, "CalibrationMethod", "unknown method");
    const std::optional<double> made = bus_number(p, "CalibrationTimeUSec");
    if (made && *made > 0) {
        const auto made_usec = static_cast<std::uint64_t>(*made);
        value += fmt::format(", made {} ({})", describe_age(made_usec, now_usec), format_utc_timestamp(made_usec));
    } else {
        value += ", made at an unknown time";
    }
    std::string out = row("Calibration", value);
    if (const std::optional<double> error = bus_number(p, "CalibrationExpectedErrorDeg"); known(error))
        out += more(fmt::format("expected heading error {:.2f}° RMS", *error));
    else
        out += more("expected heading error unknown");
    if (!path.empty()) out += more(path);
    return out;
}

std::string address_words(const std::optional<double>& address) {
    if (!address || *address <= 0) return {};
    return fmt::format(" at {:#04x}", static_cast<unsigned>(*address));
}

std::string chip_rows(const BusProperties& p) {
    const std::string chip = text_or(p, "Chip");
    const std::string device = text_or(p, "Device");
    std::string value = chip.empty() ? "not found yet" : chip + address_words(bus_number(p, "Address"));
    if (!device.empty()) value += " on " + device;
    if (const std::optional<double> rate = bus_number(p, "SampleRate"); known(rate))
        value += fmt::format(", {:g} samples/s", *rate);
    std::string out = row("Chip", value);
    if (const std::optional<std::string> accel = bus_text(p, "AccelerometerChip")) {
        out += row("Accelerometer",
                   accel->empty() ? "none" : *accel + address_words(bus_number(p, "AccelerometerAddress")));
    }
    return out;
}

std::string location_rows(const BusProperties& p) {
    const std::optional<std::vector<double>> location = bus_numbers(p, "Location");
    std::string out;
    if (!location || location->size() != 3 || !std::isfinite((*location)[0]) || !std::isfinite((*location)[1])) {
        out += row("Location", "not set ([Location] in the config gives the declination and the expected field)");
    } else {
        const double latitude = (*location)[0], longitude = (*location)[1];
        std::string value = fmt::format("{:.4f}° {}, {:.4f}° {}", std::fabs(latitude), latitude < 0 ? 'S' : 'N',
                                        std::fabs(longitude), longitude < 0 ? 'W' : 'E');
        if (std::isfinite((*location)[2])) value += fmt::format(", {:g} km", (*location)[2]);
        out += row("Location", value);
    }
    if (const std::string detail = text_or(p, "LocationDetail"); !detail.empty()) out += more(detail);
    return out;
}

std::string field_rows(const BusProperties& p) {
    const std::optional<double> strength = bus_number(p, "FieldStrength");
    if (!known(strength)) return {};
    std::string value = fmt::format("{:.1f} uT", *strength);
    const std::optional<double> expected = bus_number(p, "ExpectedFieldStrength");
    const std::optional<double> disturbance = bus_number(p, "Disturbance");
    if (known(expected)) value += fmt::format(" (expected {:.1f} uT", *expected);
    if (known(disturbance)) value += fmt::format("{}{:+.1f} %", known(expected) ? ", " : " (", *disturbance);
    if (known(expected) || known(disturbance)) value += ")";
    return row("Field", value);
}

}  // namespace

std::string describe_age(std::uint64_t then_usec, std::uint64_t now_usec) {
    if (then_usec > now_usec + 60'000'000u) return "in the future (is the clock right?)";
    const std::uint64_t seconds = now_usec > then_usec ? (now_usec - then_usec) / 1'000'000u : 0;
    const auto plural = [](std::uint64_t n, std::string_view unit) {
        return fmt::format("{} {}{} ago", n, unit, n == 1 ? "" : "s");
    };
    if (seconds < 10) return "just now";
    if (seconds < 120) return plural(seconds, "second");
    if (seconds < 2 * 3600) return plural(seconds / 60, "minute");
    if (seconds < 2 * 86400) return plural(seconds / 3600, "hour");
    return plural(seconds / 86400, "day");
}

std::string not_running_message(const std::string& bus) {
    if (bus == "system")
        return fmt::format("magcald is not running on the system bus (no owner of {}): start it with "
                           "systemctl start magcald",
                           kDaemonName);
    if (bus == "session")
        return fmt::format("magcald is not running on the session bus (no owner of {}): start it with "
                           "magcald run --bus session",
                           kDaemonName);
    return fmt::format("magcald is not running on the bus {} (no owner of {}): start it with magcald run --bus {}", bus,
                       kDaemonName, bus);
}

std::string status_report(const BusProperties& properties, std::uint64_t now_usec, const std::string& where) {
    std::string out = fmt::format("magcald on {}\n", where);
    out += state_rows(properties);
    out += heading_rows(properties);
    out += tilt_rows(properties);
    out += filter_rows(properties);
    out += calibration_rows(properties, now_usec);
    out += chip_rows(properties);
    out += location_rows(properties);
    out += field_rows(properties);
    return out;
}

}  // namespace magcald::cli
