#include "magcald/service/config.hpp"

#include "magcald/core/compass.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/ini.hpp"
#include "magcald/core/text.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/io/files.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/stat.h>

namespace magcald::service {
namespace {

// The sections and keys the parser takes, in the order its refusals list them: a mistyped key
// or section is answered with what it could have been. A unit test
// (ServiceConfigKeys.TheRefusalsListExactlyTheSectionsAndKeysTheParserTakes) tries every quoted
// word of this file as a key of every section, so this table cannot drift from the apply_*_key
// functions; the man-page check (tests/integration/check-man-pages.sh) reads it from the refusals.
struct SectionKeys {
    std::string_view section;
    std::string_view keys;  // separated by spaces
};
constexpr std::array<SectionKeys, 8> kSections{{
    {"Sensor", "Device Address Chip Gain Averaging Oversampling SampleRate MountRotation"},
    {"Compass", "Declination DisturbanceThreshold InclinationThreshold DisturbanceHoldSec"},
    {"Location", "Latitude Longitude AltitudeKm Model"},
    {"Accelerometer", "Chip Address MountRotation Range Filter TiltHoldSec"},
    {"Gyroscope", "Enabled Range Rate"},
    {"Service", "SignalRate CalibrationPath"},
    {"Nmea", "Sentences Talker Rate Udp Tcp MaxClients"},
    {"Compat", "SensorProxy"},
}};

// "A, B or C".
std::string in_words(const std::vector<std::string>& items) {
    std::string text;
    for (std::size_t i = 0; i < items.size(); ++i) {
        if (i > 0) text += i + 1 == items.size() ? " or " : ", ";
        text += items[i];
    }
    return text;
}

std::string unknown_key_in(std::string_view section) {
    std::vector<std::string> keys;
    for (const SectionKeys& s : kSections) {
        if (s.section != section) continue;
        for (const std::string_view key : split_whitespace(s.keys)) keys.emplace_back(key);
    }
    return fmt::format("unknown key in [{}] (expected {})", section, in_words(keys));
}

std::string unknown_section() {
    std::vector<std::string> sections;
    sections.reserve(kSections.size());
    for (const SectionKeys& s : kSections) sections.push_back(fmt::format("[{}]", s.section));
    return fmt::format("unknown section (expected {})", in_words(sections));
}

double parse_number(std::string_view text) {
    double value = 0;
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (ec != std::errc{} || ptr != end) throw ParseError("not a number");
    if (!std::isfinite(value)) throw ParseError("not a finite number");
    return value;
}

double parse_in_range(std::string_view text, double low, double high) {
    const double value = parse_number(text);
    if (value < low || value > high) throw ParseError(fmt::format("must be in [{}, {}]", low, high));
    return value;
}

std::uint8_t parse_address(std::string_view text) {
    int base = 10;
    if (text.starts_with("0x") || text.starts_with("0X")) {
        text.remove_prefix(2);
        base = 16;
    }
    unsigned value = 0;
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, value, base);
    if (text.empty() || ec != std::errc{} || ptr != end) throw ParseError("not an address (like 0x1e)");
    if (!i2c::is_valid_address(value))
        throw ParseError(fmt::format("must be a 7-bit address in {:#04x}..{:#04x}", i2c::kFirstAddress,
                                     i2c::kLastAddress));
    return static_cast<std::uint8_t>(value);
}

Eigen::Vector3d parse_angles(std::string_view text) {
    const std::vector<std::string_view> words = split_whitespace(text);
    if (words.size() != 3) throw ParseError("needs three angles in degrees: ROLL PITCH YAW");
    Eigen::Vector3d angles;
    for (int i = 0; i < 3; ++i) angles[i] = parse_in_range(words[static_cast<std::size_t>(i)], -360, 360);
    return angles;
}

std::optional<ChipModel> parse_chip(std::string_view text) {
    if (to_lower(text) == "auto") return std::nullopt;
    const std::optional<ChipModel> chip = parse_chip_name(text);
    if (!chip) throw ParseError(fmt::format("unknown chip (supported: auto, {})", known_chip_names()));
    return *chip;
}

int parse_whole(std::string_view text) {
    const double n = parse_number(text);
    if (n != std::floor(n) || std::abs(n) > 1e6) throw ParseError("must be a whole number");
    return static_cast<int>(n);
}

void apply_sensor_key(DaemonConfig& config, std::string_view key, std::string_view value) {
    if (key == "Device") {
        if (value.empty()) throw ParseError("needs a device path (like /dev/i2c-1) or sim");
        config.device = value;
    } else if (key == "Address") {
        config.address = parse_address(value);
    } else if (key == "Chip") {
        config.chip = parse_chip(value);
    } else if (key == "Gain") {
        config.gain_lsb_per_gauss = parse_number(value);  // checked per chip (check_sensor)
    } else if (key == "Averaging") {
        config.averaging = parse_whole(value);
    } else if (key == "Oversampling") {
        config.oversampling = parse_whole(value);
    } else if (key == "SampleRate") {
        // At least 0.1 Hz: the sample period (and ReadRaw's timeouts) must stay a sane number of
        // microseconds; at most the fastest chip's rate (each chip checks its own).
        config.sample_rate_hz = parse_number(value);
        if (config.sample_rate_hz < 0.1 || config.sample_rate_hz > 200)
            throw ParseError("must be at least 0.1 and at most 200 (Hz; the HMC5883L stops at 75)");
    } else if (key == "MountRotation") {
        config.mount_rotation_deg = parse_angles(value);
    } else {
        throw ParseError(unknown_key_in("Sensor"));
    }
}

constexpr double kOff = std::numeric_limits<double>::infinity();

// A limit in [low, high], or "off" (infinity: not judged).
double parse_limit(std::string_view value, double low, double high) {
    if (value == "off") return kOff;
    return parse_in_range(value, low, high);
}

void apply_compass_key(DaemonConfig& config, std::string_view key, std::string_view value) {
    if (key == "Declination") {
        config.declination_auto = value == "auto";
        config.declination_given = true;
        if (!config.declination_auto) config.declination_deg = parse_in_range(value, -180, 180);
    } else if (key == "DisturbanceThreshold") {
        if (value.ends_with('%')) value.remove_suffix(1);
        config.disturbance_percent = parse_limit(trim(value), 1, 100);
    } else if (key == "InclinationThreshold") {
        config.inclination_limit_deg = parse_limit(value, 0.1, 90);
    } else if (key == "DisturbanceHoldSec") {
        config.disturbance_hold_sec = parse_in_range(value, 0, 60);
    } else {
        throw ParseError(unknown_key_in("Compass"));
    }
}

chip::AccelChoice parse_accel_chip(std::string_view text, chip::AccelChoice choice) {
    const std::string lower = to_lower(text);
    if (lower == "auto") {
        choice.mode = chip::AccelChoice::Mode::Auto;
        choice.model.reset();
    } else if (lower == "none") {
        choice.mode = chip::AccelChoice::Mode::None;
        choice.model.reset();
    } else if (const std::optional<AccelModel> model = parse_accel_name(text)) {
        choice.mode = chip::AccelChoice::Mode::Fixed;
        choice.model = *model;
    } else {
        throw ParseError(fmt::format("unknown accelerometer (supported: auto, none, {})", known_accel_names()));
    }
    return choice;
}

void apply_accel_key(DaemonConfig& config, std::string_view key, std::string_view value) {
    if (key == "Chip") {
        config.accel_choice = parse_accel_chip(value, config.accel_choice);
    } else if (key == "Address") {
        config.accel_choice.address = parse_address(value);
    } else if (key == "MountRotation") {
        config.accel_mount_rotation_deg = parse_angles(value);
    } else if (key == "Range") {
        const int range = parse_whole(value);
        if (range != 2 && range != 4 && range != 8 && range != 16) throw ParseError("must be 2, 4, 8 or 16 (g)");
        config.accel_range_g = range;
    } else if (key == "Filter") {
        config.accel_filter_hz = parse_in_range(value, 1, 500);
    } else if (key == "TiltHoldSec") {
        config.tilt_hold_sec = parse_in_range(value, 0, 60);
    } else {
        throw ParseError(unknown_key_in("Accelerometer"));
    }
}

void apply_gyro_key(DaemonConfig& config, std::string_view key, std::string_view value) {
    if (key == "Enabled") {
        const std::string lower = to_lower(value);
        if (lower != "auto" && lower != "no") throw ParseError("must be auto or no");
        config.gyro_enabled = lower == "auto";
    } else if (key == "Range") {
        const int range = parse_whole(value);
        if (range != 250 && range != 500 && range != 1000 && range != 2000)
            throw ParseError("must be 250, 500, 1000 or 2000 (deg/s)");
        config.gyro.range_dps = range;
    } else if (key == "Rate") {
        config.gyro.sample_rate_hz = parse_in_range(value, chip::kMinGyroRateHz, chip::kMaxGyroRateHz);
    } else {
        throw ParseError(unknown_key_in("Gyroscope"));
    }
}

void apply_location_key(DaemonConfig& config, std::string_view key, std::string_view value) {
    GeodeticPosition& place = config.location ? *config.location : config.location.emplace();
    if (key == "Latitude") {
        place.latitude_deg = parse_in_range(value, kWmmMinLatitudeDeg, kWmmMaxLatitudeDeg);
    } else if (key == "Longitude") {
        place.longitude_deg = parse_in_range(value, kWmmMinLongitudeDeg, kWmmMaxLongitudeDeg);
    } else if (key == "AltitudeKm") {
        place.altitude_km = parse_in_range(value, kWmmMinAltitudeKm, kWmmMaxAltitudeKm);
    } else if (key == "Model") {
        if (!value.starts_with('/')) throw ParseError("must be an absolute path");
        config.wmm_model_path = value;
    } else {
        throw ParseError(unknown_key_in("Location"));
    }
}

// "ADDRESS:PORT", "[IPV6]:PORT", "ADDRESS" (the NMEA port) or, where `bare_port_address` is
// given, "PORT" alone on that address. A listening socket may take port 0: the kernel picks
// one, and the log says which.
IpEndpoint parse_endpoint(std::string_view text, std::string_view bare_port_address, bool listening) {
    IpEndpoint endpoint{.address = {}, .port = kNmeaPort};
    std::string_view address = text, port;
    if (text.starts_with('[')) {
        const auto close = text.find(']');
        if (close == std::string_view::npos) throw ParseError("an IPv6 address in brackets needs its ]");
        address = text.substr(1, close - 1);
        const std::string_view rest = text.substr(close + 1);
        if (!rest.empty() && !rest.starts_with(':')) throw ParseError("expected :PORT after the ]");
        if (!rest.empty()) port = rest.substr(1);
    } else if (const auto colon = text.rfind(':'); colon != std::string_view::npos && text.find(':') == colon) {
        address = text.substr(0, colon);
        port = text.substr(colon + 1);
    } else if (!bare_port_address.empty() && !text.empty() &&
               text.find_first_not_of("0123456789") == std::string_view::npos) {
        address = bare_port_address;
        port = text;
    }
    if (address.empty()) throw ParseError("needs an address (like 127.0.0.1:10110)");
    const std::string numeric(address);
    in6_addr scratch{};
    if (::inet_pton(AF_INET, numeric.c_str(), &scratch) != 1 && ::inet_pton(AF_INET6, numeric.c_str(), &scratch) != 1)
        throw ParseError("not a numeric IPv4 or IPv6 address (host names are not looked up: a daemon must not wait on DNS)");
    endpoint.address = numeric;
    if (!port.empty()) {
        const int n = parse_whole(port);
        const int lowest = listening ? 0 : 1;
        if (n < lowest || n > 65535) throw ParseError(fmt::format("the port must be in [{}, 65535]", lowest));
        endpoint.port = static_cast<std::uint16_t>(n);
    }
    return endpoint;
}

std::vector<NmeaSentence> parse_sentences(std::string_view text) {
    std::vector<NmeaSentence> sentences;
    std::string words(text);
    for (char& c : words)
        if (c == ',') c = ' ';
    for (const std::string_view word : split_whitespace(words)) {
        const std::optional<NmeaSentence> sentence = parse_nmea_sentence(word);
        if (!sentence) throw ParseError(fmt::format("unknown sentence {} (supported: HDG HDM HDT ROT XDR)", message_excerpt(word)));
        if (std::find(sentences.begin(), sentences.end(), *sentence) != sentences.end())
            throw ParseError(fmt::format("{} is named twice", nmea_sentence_name(*sentence)));
        sentences.push_back(*sentence);
    }
    if (sentences.empty()) throw ParseError("needs at least one of HDG HDM HDT ROT XDR");
    return sentences;
}

void apply_nmea_key(NmeaConfig& nmea, std::string_view key, std::string_view value) {
    if (key == "Sentences") {
        nmea.sentences = parse_sentences(value);
    } else if (key == "Talker") {
        if (const std::string why = nmea_talker_problem(value); !why.empty()) throw ParseError(why);
        nmea.talker = value;
    } else if (key == "Rate") {
        nmea.rate_hz = parse_in_range(value, 0.1, 50);
    } else if (key == "Udp") {
        nmea.udp = parse_endpoint(value, "", false);
    } else if (key == "Tcp") {
        nmea.tcp = parse_endpoint(value, "127.0.0.1", true);
    } else if (key == "MaxClients") {
        const int n = parse_whole(value);
        if (n < 1 || n > kMaxNmeaClientsLimit) throw ParseError(fmt::format("must be in [1, {}]", kMaxNmeaClientsLimit));
        nmea.max_clients = n;
    } else {
        throw ParseError(unknown_key_in("Nmea"));
    }
}

// Where each "Section.Key" was set (its line and value), for the checks across keys.
struct KeyAt {
    int line = 0;
    std::string value;
};
using KeyLines = std::map<std::string, KeyAt, std::less<>>;

// The keys that only make sense together: a location is Latitude and Longitude; Declination=auto,
// AltitudeKm and Model need one. Throws ParseError naming the line of the key that is alone.
void check_location(DaemonConfig& config, const KeyLines& lines, std::string_view source_name) {
    const auto line_of = [&](std::string_view key) -> int {
        const auto it = lines.find(key);
        return it == lines.end() ? 0 : it->second.line;
    };
    const auto fail = [&](std::string_view key, std::string_view why) {
        const auto dot = key.find('.');
        const KeyAt& at = lines.find(key)->second;
        throw ParseError(fmt::format("{}:{}: [{}] {}={}: {}", source_name, at.line, key.substr(0, dot),
                                     key.substr(dot + 1), message_excerpt(at.value), why));
    };
    const bool latitude = line_of("Location.Latitude") > 0, longitude = line_of("Location.Longitude") > 0;
    if (latitude && !longitude) fail("Location.Latitude", "needs Longitude= too");
    if (longitude && !latitude) fail("Location.Longitude", "needs Latitude= too");
    if (!latitude) {
        config.location.reset();  // only Model= or AltitudeKm= may have made one
        if (line_of("Location.AltitudeKm") > 0) fail("Location.AltitudeKm", "needs Latitude= and Longitude=");
        if (line_of("Location.Model") > 0) fail("Location.Model", "needs Latitude= and Longitude=");
        if (config.declination_auto)
            fail("Compass.Declination",
                 "auto needs a location: set Latitude= and Longitude= in [Location], or give the declination in "
                 "degrees");
    } else if (line_of("Compass.Declination") == 0) {
        config.declination_auto = true;  // the default when a location is set
    }
}

// [Nmea] keys without Udp= or Tcp= would configure an output that never sends: say so.
void check_nmea(const NmeaConfig& nmea, const KeyLines& lines, std::string_view source_name) {
    if (nmea.enabled()) return;
    for (const auto& [key, at] : lines)
        if (key.starts_with("Nmea."))
            throw ParseError(fmt::format("{}:{}: [Nmea] {}={}: the NMEA output needs Udp= or Tcp= (where to send)",
                                         source_name, at.line, key.substr(5), message_excerpt(at.value)));
}

// The words of every chip in question refusing `settings`; empty when one of them takes them.
std::string refusals(const std::optional<ChipModel>& fixed, const chip::MeasurementSettings& settings) {
    std::string why;
    for (ChipModel model : {ChipModel::Hmc5883l, ChipModel::Qmc5883l}) {
        if (fixed && *fixed != model) continue;
        try {
            chip::validate_settings(model, settings);
            return {};
        } catch (const Error& e) {
            why += (why.empty() ? "" : "; ") + std::string(e.what());
        }
    }
    return why;
}

// The [Sensor] keys against the chip they are for. With a fixed chip the driver's own rules
// apply now, naming the allowed values; with Chip=auto a key that no chip takes is refused now
// (the rest waits for the chip found). The error names the line of the key at fault.
void check_sensor(const DaemonConfig& config, const KeyLines& lines, std::string_view source_name) {
    const chip::MeasurementSettings all = config.measurement_settings();
    const auto fail_at = [&](std::string_view key, const std::string& why) {
        const auto it = lines.find(key);
        if (it == lines.end()) throw ParseError(fmt::format("{}: [Sensor]: {}", source_name, why));
        throw ParseError(fmt::format("{}:{}: [Sensor] {}={}: {}", source_name, it->second.line, key.substr(7),
                                     message_excerpt(it->second.value), why));
    };
    // One key at a time, so the message points at the line that is wrong.
    const std::pair<std::string_view, chip::MeasurementSettings> alone[] = {
        {"Sensor.Gain", {.gain_lsb_per_gauss = all.gain_lsb_per_gauss, .averaging = {}, .oversampling = {}}},
        {"Sensor.Averaging", {.gain_lsb_per_gauss = {}, .averaging = all.averaging, .oversampling = {}}},
        {"Sensor.Oversampling", {.gain_lsb_per_gauss = {}, .averaging = {}, .oversampling = all.oversampling}},
        {"Sensor.SampleRate",
         {.gain_lsb_per_gauss = {}, .averaging = {}, .oversampling = {}, .sample_rate_hz = all.sample_rate_hz}},
    };
    for (const auto& [key, settings] : alone)
        if (const std::string why = refusals(config.chip, settings); !why.empty()) fail_at(key, why);
    if (const std::string why = refusals(config.chip, all); !why.empty())
        fail_at(lines.contains("Sensor.Chip") ? "Sensor.Chip" : "Sensor.Averaging", "no chip takes these settings together: " + why);
}

// [Compat]: interfaces of other programs magcald can stand in for.
void apply_compat_key(DaemonConfig& config, std::string_view key, std::string_view value) {
    if (key != "SensorProxy") throw ParseError(unknown_key_in("Compat"));
    const std::string lower = to_lower(value);
    if (lower != "yes" && lower != "no") throw ParseError("must be yes or no");
    config.sensor_proxy = lower == "yes";
}

void apply_key(DaemonConfig& config, std::string_view section, std::string_view key, std::string_view value) {
    if (section == "Sensor") {
        apply_sensor_key(config, key, value);
    } else if (section == "Compass") {
        apply_compass_key(config, key, value);
    } else if (section == "Location") {
        apply_location_key(config, key, value);
    } else if (section == "Accelerometer") {
        apply_accel_key(config, key, value);
    } else if (section == "Gyroscope") {
        apply_gyro_key(config, key, value);
    } else if (section == "Service") {
        if (key == "SignalRate") {
            config.signal_rate_hz = parse_in_range(value, 0.1, 1000);
        } else if (key == "CalibrationPath") {
            if (!value.starts_with('/')) throw ParseError("must be an absolute path");
            config.calibration_path = value;
        } else {
            throw ParseError(unknown_key_in("Service"));
        }
    } else if (section == "Nmea") {
        apply_nmea_key(config.nmea, key, value);
    } else if (section == "Compat") {
        apply_compat_key(config, key, value);
    } else {
        throw ParseError(unknown_section());
    }
}

DaemonConfig defaults() {
    DaemonConfig config;
    config.calibration_path = default_calibration_path();
    return config;
}

}  // namespace

Eigen::Matrix3d DaemonConfig::mount_matrix() const { return mount_rotation_matrix(mount_rotation_deg); }

Eigen::Matrix3d DaemonConfig::accel_mount_matrix() const { return mount_rotation_matrix(accel_mount_rotation_deg); }

chip::AccelSettings DaemonConfig::accel_settings() const {
    return {.range_g = accel_range_g, .filter_hz = accel_filter_hz, .sample_rate_hz = sample_rate_hz};
}

std::optional<chip::GyroSettings> DaemonConfig::gyro_settings() const {
    if (!gyro_enabled) return std::nullopt;
    return gyro;
}

chip::MeasurementSettings DaemonConfig::measurement_settings() const {
    return {.gain_lsb_per_gauss = gain_lsb_per_gauss, .averaging = averaging, .oversampling = oversampling,
            .sample_rate_hz = sample_rate_hz};
}

DisturbanceLimits DaemonConfig::disturbance_limits() const {
    DisturbanceLimits limits;
    limits.strength_percent = disturbance_percent;
    limits.inclination_deg = inclination_limit_deg.value_or(default_inclination_limit_deg(disturbance_percent));
    limits.hold_usec = static_cast<std::uint64_t>(std::llround(disturbance_hold_sec * 1e6));
    return limits;
}

std::string default_config_path() {
    const char* named = std::getenv(kConfigEnvironmentVariable);
    if (named != nullptr && *named != '\0') return named;
    return std::string(MAGCALD_SYSCONFDIR) + "/magcald/magcald.conf";
}

std::string default_calibration_path() {
    return std::string(MAGCALD_STATE_DIR) + "/calibration.conf";
}

DaemonConfig parse_config(std::string_view text, std::string_view source_name) {
    DaemonConfig config = defaults();
    KeyLines seen;  // "Section.Key" -> line, to refuse duplicates and check keys that go together
    for (const IniEntry& entry : parse_ini(text, source_name)) {
        try {
            if (!seen.emplace(fmt::format("{}.{}", entry.section, entry.key), KeyAt{entry.line, std::string(entry.value)})
                     .second)
                throw ParseError("set twice");
            apply_key(config, entry.section, entry.key, entry.value);
        } catch (const ParseError& e) {
            throw ParseError(fmt::format("{}:{}: [{}] {}={}: {}", source_name, entry.line, entry.section, entry.key,
                                         message_excerpt(entry.value),
                                         e.what()));
        }
    }
    check_location(config, seen, source_name);
    check_sensor(config, seen, source_name);
    check_nmea(config.nmea, seen, source_name);
    return config;
}

DaemonConfig load_config(const std::string& path, bool missing_ok) {
    struct stat info {};
    if (missing_ok && ::stat(path.c_str(), &info) != 0 && errno == ENOENT) return defaults();
    return parse_config(io::read_file(path, io::kMaxConfigBytes), path);
}

}  // namespace magcald::service
