#include "magcald/cli/options.hpp"

#include "magcald/chip/hmc5883l.hpp"
#include "magcald/core/error.hpp"

#include <fmt/chrono.h>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

namespace magcald::cli {
namespace {

constexpr std::uint8_t kGainCodes = 8;

std::string valid_gains() {
    std::vector<double> gains;
    for (std::uint8_t code = 0; code < kGainCodes; ++code) gains.push_back(chip::Hmc5883l::gain_lsb_per_gauss(code));
    return fmt::format("{}", fmt::join(gains, " "));
}

std::optional<std::uint8_t> find_gain_code(double gain) {
    for (std::uint8_t code = 0; code < kGainCodes; ++code) {
        if (chip::Hmc5883l::gain_lsb_per_gauss(code) == gain) return code;
    }
    return std::nullopt;
}

}  // namespace

std::uint8_t gain_code_for(double gain_lsb_per_gauss) {
    if (const auto code = find_gain_code(gain_lsb_per_gauss)) return *code;
    throw ParseError(fmt::format("{} LSB/gauss is not an HMC5883L gain (one of {})", gain_lsb_per_gauss, valid_gains()));
}

CLI::Option* add_gain_option(CLI::App& command, double& gain_lsb_per_gauss, const std::string& description) {
    const CLI::Validator hmc5883l_gain(
        [](std::string& text) -> std::string {
            double gain = 0;
            if (!CLI::detail::lexical_cast(text, gain)) return fmt::format("'{}' is not a number", text);
            if (!find_gain_code(gain)) return fmt::format("{} is not an HMC5883L gain (one of {})", text, valid_gains());
            return {};
        },
        "LSB_PER_GAUSS");
    return command.add_option("--gain", gain_lsb_per_gauss, description)
        ->check(hmc5883l_gain)
        ->capture_default_str();
}

void add_device_options(CLI::App& command, DeviceOptions& options) {
    command.add_option("--device", options.path, "I2C bus device (e.g. /dev/i2c-1), or 'sim' for the simulated chip")
        ->required();
    // CLI11 reads "0x1e" as hexadecimal. 0x03..0x77 is the range of ordinary 7-bit addresses.
    command.add_option("--address", options.address, "7-bit I2C address of the chip (default 0x1e)")
        ->check(CLI::Range(0x03, 0x77));
}

std::string utc_timestamp_now() {
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm utc{};
    gmtime_r(&now, &utc);
    return fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", utc);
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
