#include "magcald/service/config.hpp"

#include "magcald/core/error.hpp"
#include "magcald/io/files.hpp"

#include <Eigen/Geometry>
#include <fmt/core.h>
#include <ini.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <sys/stat.h>

namespace magcald::service {
namespace {

constexpr std::array<double, 8> kGains{1370, 1090, 820, 660, 440, 390, 330, 230};

// inih options are process-wide globals; set ours for one parse and put theirs back.
class IniOptionsGuard {
public:
    IniOptionsGuard()
        : multiline_(ini_allow_multiline), stop_(ini_stop_on_first_error) {
        ini_allow_multiline = false;      // an indented line is an error, not a continuation
        ini_stop_on_first_error = true;   // report the first bad line, not the last
    }
    ~IniOptionsGuard() {
        ini_allow_multiline = multiline_;
        ini_stop_on_first_error = stop_;
    }
    IniOptionsGuard(const IniOptionsGuard&) = delete;
    IniOptionsGuard& operator=(const IniOptionsGuard&) = delete;

private:
    bool multiline_;
    bool stop_;
};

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
    // 7-bit addresses outside the reserved ranges 0x00-0x07 and 0x78-0x7f.
    if (value < 0x08 || value > 0x77) throw ParseError("must be a 7-bit address in 0x08..0x77");
    return static_cast<std::uint8_t>(value);
}

Eigen::Vector3d parse_angles(std::string_view text) {
    std::istringstream in{std::string(text)};
    std::array<std::string, 3> words;
    std::string extra;
    if (!(in >> words[0] >> words[1] >> words[2]) || (in >> extra))
        throw ParseError("needs three angles in degrees: ROLL PITCH YAW");
    Eigen::Vector3d angles;
    for (int i = 0; i < 3; ++i) angles[i] = parse_in_range(words[static_cast<std::size_t>(i)], -360, 360);
    return angles;
}

std::string parse_chip(std::string_view text) {
    std::string upper;
    for (char c : text) upper.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
    if (upper != "HMC5883L") throw ParseError("the only supported chip is HMC5883L");
    return upper;
}

void apply_key(DaemonConfig& config, std::string_view section, std::string_view key, std::string_view value) {
    if (section == "Sensor") {
        if (key == "Device") {
            if (value.empty()) throw ParseError("needs a device path (like /dev/i2c-1) or sim");
            config.device = value;
        } else if (key == "Address") {
            config.address = parse_address(value);
        } else if (key == "Chip") {
            config.chip = parse_chip(value);
        } else if (key == "Gain") {
            config.gain_lsb_per_gauss = parse_number(value);
            gain_code_for(config.gain_lsb_per_gauss);  // throws naming the allowed values
        } else if (key == "Averaging") {
            const double n = parse_number(value);
            if (n != 1 && n != 2 && n != 4 && n != 8) throw ParseError("must be 1, 2, 4 or 8");
            config.averaging = static_cast<int>(n);
        } else if (key == "SampleRate") {
            config.sample_rate_hz = parse_number(value);
            if (config.sample_rate_hz <= 0 || config.sample_rate_hz > 75)
                throw ParseError("must be more than 0 and at most 75 (Hz, the chip's fastest rate)");
        } else if (key == "MountRotation") {
            config.mount_rotation_deg = parse_angles(value);
        } else {
            throw ParseError("unknown key in [Sensor]");
        }
    } else if (section == "Compass") {
        if (key == "Declination") {
            config.declination_deg = parse_in_range(value, -180, 180);
        } else {
            throw ParseError("unknown key in [Compass]");
        }
    } else if (section == "Service") {
        if (key == "SignalRate") {
            config.signal_rate_hz = parse_in_range(value, 0.1, 1000);
        } else if (key == "CalibrationPath") {
            if (!value.starts_with('/')) throw ParseError("must be an absolute path");
            config.calibration_path = value;
        } else {
            throw ParseError("unknown key in [Service]");
        }
    } else {
        throw ParseError("unknown section (expected [Sensor], [Compass] or [Service])");
    }
}

struct ParseState {
    DaemonConfig config;
    std::set<std::string> seen;  // "Section.Key", to refuse duplicates
    std::string first_error;
};

int handle_entry(void* user, const char* section, const char* name, const char* value) {
    auto& state = *static_cast<ParseState*>(user);
    const std::string where = fmt::format("[{}] {}={}", section, name, value);
    try {
        if (!state.seen.insert(fmt::format("{}.{}", section, name)).second)
            throw ParseError("set twice");
        apply_key(state.config, section, name, value);
        return 1;
    } catch (const ParseError& e) {
        state.first_error = fmt::format("{}: {}", where, e.what());
        return 0;
    }
}

}  // namespace

Eigen::Matrix3d DaemonConfig::mount_matrix() const {
    const Eigen::Vector3d r = mount_rotation_deg * (M_PI / 180.0);
    return (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
}

std::string default_config_path() { return std::string(MAGCALD_SYSCONFDIR) + "/magcald/magcald.conf"; }

std::string default_calibration_path() {
    return std::string(MAGCALD_LOCALSTATEDIR) + "/lib/magcald/calibration.conf";
}

std::uint8_t gain_code_for(double gain_lsb_per_gauss) {
    for (std::size_t code = 0; code < kGains.size(); ++code)
        if (kGains[code] == gain_lsb_per_gauss) return static_cast<std::uint8_t>(code);
    throw ParseError("must be one of the HMC5883L gains 1370 1090 820 660 440 390 330 230 (LSB/gauss)");
}

DaemonConfig parse_config(std::string_view text, std::string_view source_name) {
    ParseState state;
    state.config.calibration_path = default_calibration_path();
    const std::string owned(text);  // inih wants a NUL-terminated string
    int line = 0;
    {
        IniOptionsGuard guard;
        line = ini_parse_string(owned.c_str(), handle_entry, &state);
    }
    if (line > 0) {
        const std::string why = state.first_error.empty()
                                    ? "not a [Section] header, a Key=value line or a comment"
                                    : state.first_error;
        throw ParseError(fmt::format("{}:{}: {}", source_name, line, why));
    }
    if (line < 0) throw ParseError(fmt::format("{}: out of memory while parsing", source_name));
    return state.config;
}

DaemonConfig load_config(const std::string& path, bool missing_ok) {
    struct stat info {};
    if (missing_ok && ::stat(path.c_str(), &info) != 0 && errno == ENOENT) {
        DaemonConfig defaults;
        defaults.calibration_path = default_calibration_path();
        return defaults;
    }
    return parse_config(io::read_file(path), path);
}

}  // namespace magcald::service
