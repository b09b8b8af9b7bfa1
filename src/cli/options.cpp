#include "magcald/cli/options.hpp"

#include "magcald/chip/hmc5883l.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>

namespace magcald::cli {

chip::Hmc5883l::Gain hmc5883l_gain(double gain_lsb_per_gauss) {
    if (const auto gain = chip::Hmc5883l::gain_for_lsb_per_gauss(gain_lsb_per_gauss)) return *gain;
    throw ParseError(fmt::format("{} LSB/gauss is not an HMC5883L gain (one of {})", gain_lsb_per_gauss,
                                 chip::Hmc5883l::gain_choices()));
}

CLI::Option* add_gain_option(CLI::App& command, double& gain_lsb_per_gauss, const std::string& description) {
    const CLI::Validator gain_check(
        [](std::string& text) -> std::string {
            double gain = 0;
            if (!CLI::detail::lexical_cast(text, gain)) return fmt::format("'{}' is not a number", text);
            try {
                hmc5883l_gain(gain);
            } catch (const ParseError& e) {
                return e.what();
            }
            return {};
        },
        "LSB_PER_GAUSS");
    return command.add_option("--gain", gain_lsb_per_gauss, description)
        ->check(gain_check)
        ->capture_default_str();
}

CLI::Validator number_in_range(double low, double high, const std::string& unit) {
    return CLI::Validator(
        [=](std::string& text) -> std::string {
            double value = 0.0;
            if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value)) {
                return fmt::format("'{}' is not a number", text);
            }
            if (value < low || value > high) return fmt::format("{} is outside {} to {} {}", text, low, high, unit);
            return {};
        },
        fmt::format("{}..{}", low, high));
}

CLI::Option* add_address_option(CLI::App& command, int& address) {
    // CLI11 reads "0x1e" as hexadecimal.
    return command.add_option("--address", address, "7-bit I2C address of the chip (default 0x1e)")
        ->check(CLI::Range(static_cast<int>(i2c::kFirstAddress), static_cast<int>(i2c::kLastAddress)));
}

void add_device_options(CLI::App& command, DeviceOptions& options) {
    command.add_option("--device", options.path, "I2C bus device (e.g. /dev/i2c-1), or 'sim' for the simulated chip")
        ->required();
    add_address_option(command, options.address);
}

std::string utc_timestamp_now() { return format_utc_timestamp(sys::realtime_usec()); }

void warn_if_not_durable(const io::WriteResult& result) {
    if (!result.warning.empty()) fmt::print(stderr, "magcald: warning: {}\n", result.warning);
}

void write_output(const std::string& path, const std::string& text) {
    if (path == "-") {
        const bool written = std::fwrite(text.data(), 1, text.size(), stdout) == text.size();
        const bool flushed = std::fflush(stdout) == 0;
        if (!written || !flushed) throw Error("cannot write to standard output");
        return;
    }
    warn_if_not_durable(io::write_file_atomically(path, text));
}
std::string format_fixed(double value, int decimals) {
    const double scale = std::pow(10.0, decimals);
    if (std::round(value * scale) == 0.0) value = 0.0;  // no "-0.0000"
    return fmt::format("{:.{}f}", value, decimals);
}

std::string format_heading(double heading_deg, int decimals) {
    const double scale = std::pow(10.0, decimals);
    double rounded = std::round(heading_deg * scale) / scale;
    if (rounded >= 360.0) rounded -= 360.0;
    return format_fixed(rounded, decimals);
}

std::string format_vector(const Eigen::Vector3d& v, int decimals) {
    return fmt::format("{} {} {}", format_fixed(v.x(), decimals), format_fixed(v.y(), decimals),
                       format_fixed(v.z(), decimals));
}

}  // namespace magcald::cli
