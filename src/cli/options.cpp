#include "magcald/cli/options.hpp"

#include "magcald/chip/hmc5883l/hmc5883l.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/text.hpp"
#include "magcald/io/device_opener.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>

namespace magcald::cli {

namespace {

// A gain some supported chip has; throws ParseError listing them per chip.
void check_gain(double gain_lsb_per_gauss) {
    if (chip::Hmc5883l::gain_for_lsb_per_gauss(gain_lsb_per_gauss)) return;
    if (gain_lsb_per_gauss == 12000 || gain_lsb_per_gauss == 3000) return;
    throw ParseError(fmt::format("{} LSB/gauss is no chip's gain (HMC5883L: {}; QMC5883L: 12000 3000)",
                                 gain_lsb_per_gauss, chip::Hmc5883l::gain_choices()));
}

}  // namespace

chip::ChipChoice chip_choice(const DeviceOptions& options) {
    chip::ChipChoice choice;
    if (to_lower(options.chip) != "auto") {
        const std::optional<ChipModel> model = parse_chip_name(options.chip);
        if (!model) throw ParseError(fmt::format("--chip {}: unknown chip (supported: auto, {})", options.chip,
                                                 known_chip_names()));
        choice.model = *model;
    }
    if (options.address != 0) choice.address = static_cast<std::uint8_t>(options.address);
    return choice;
}

chip::AccelChoice accel_choice(const DeviceOptions& options) {
    chip::AccelChoice choice;
    const std::string name = to_lower(options.accel);
    if (name == "none") {
        choice.mode = chip::AccelChoice::Mode::None;
    } else if (name != "auto") {
        const std::optional<AccelModel> model = parse_accel_name(options.accel);
        if (!model)
            throw ParseError(fmt::format("--accel {}: unknown accelerometer (supported: auto, none, {})", options.accel,
                                         known_accel_names()));
        choice.mode = chip::AccelChoice::Mode::Fixed;
        choice.model = *model;
    }
    return choice;
}

namespace {

chip::DeviceOpener opener_for(const DeviceOptions& options) {
    return [path = options.path](std::uint8_t address) { return io::open_i2c_device(path, address); };
}

}  // namespace

chip::Sensor open_sensor(const DeviceOptions& options) {
    const chip::AccelChoice accel = accel_choice(options);
    if (const std::string bypass = chip::open_mpu_bypass(opener_for(options), accel); !bypass.empty())
        fmt::print(stderr, "{}\n", bypass);
    return chip::Sensor::find(opener_for(options), chip_choice(options));
}

std::optional<chip::AccelSensor> open_accelerometer(const DeviceOptions& options, double sample_rate_hz) {
    const chip::AccelChoice choice = accel_choice(options);
    chip::AccelSearch search;
    std::optional<chip::AccelSensor> accel = chip::AccelSensor::find(opener_for(options), choice, &search);
    if (!accel) {
        if (choice.mode == chip::AccelChoice::Mode::Fixed)
            throw Error(fmt::format("no {} found on {}: {}", chip::describe_accel_choice(choice), options.path,
                                    search.tried));
        return std::nullopt;
    }
    accel->chip().configure(chip::AccelSettings{.range_g = 2, .filter_hz = {}, .sample_rate_hz = sample_rate_hz});
    return accel;
}

CLI::Option* add_gain_option(CLI::App& command, double& gain_lsb_per_gauss, const std::string& description) {
    const CLI::Validator gain_check(
        [](std::string& text) -> std::string {
            double gain = 0;
            if (!CLI::detail::lexical_cast(text, gain))
                return fmt::format("{} is not a number (a chip's gain in LSB/gauss: HMC5883L {}; QMC5883L 12000 3000)",
                                   text, chip::Hmc5883l::gain_choices());
            try {
                check_gain(gain);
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
    const std::string allowed = fmt::format("a number from {} to {} {}", format_number(low), format_number(high), unit);
    return CLI::Validator(
        [=](std::string& text) -> std::string {
            double value = 0.0;
            if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value))
                return fmt::format("{} is not a number ({})", text, allowed);
            if (value < low || value > high) return fmt::format("{} is out of range ({})", text, allowed);
            return {};
        },
        fmt::format("{}..{}", low, high));
}

CLI::Validator whole_number_in_range(long long low, long long high, const std::string& allowed_words) {
    const std::string allowed =
        allowed_words.empty() ? fmt::format("a whole number from {} to {}", low, high) : allowed_words;
    return CLI::Validator(
        [=](std::string& text) -> std::string {
            long long value = 0;
            // CLI11's own reading: "0x1e" is hexadecimal, as the option's conversion takes it.
            if (CLI::detail::lexical_cast(text, value)) {
                if (value < low || value > high) return fmt::format("{} is out of range ({})", text, allowed);
                return {};
            }
            double number = 0.0;
            if (CLI::detail::lexical_cast(text, number) && std::isfinite(number))
                return fmt::format("{} is not a whole number ({})", text, allowed);
            return fmt::format("{} is not a number ({})", text, allowed);
        },
        fmt::format("{}..{}", low, high));
}

CLI::Option* add_address_option(CLI::App& command, int& address) {
    // CLI11 reads "0x1e" as hexadecimal.
    return command.add_option("--address", address, "7-bit I2C address of the chip (default: the chip's own, 0x1e or 0x0d)")
        ->check(whole_number_in_range(i2c::kFirstAddress, i2c::kLastAddress,
                                      fmt::format("a 7-bit address from {:#04x} to {:#04x}", i2c::kFirstAddress,
                                                  i2c::kLastAddress)));
}

void add_device_options(CLI::App& command, DeviceOptions& options) {
    command.add_option("--device", options.path,
                       "I2C bus device (e.g. /dev/i2c-1), or 'sim' ('sim:hmc5883l', 'sim:qmc5883l') for a simulated chip")
        ->required();
    command.add_option("--chip", options.chip, "auto (probe 0x1e for an HMC5883L, then 0x0d for a QMC5883L), hmc5883l or qmc5883l")
        ->capture_default_str();
    add_address_option(command, options.address);
    command.add_option("--accel", options.accel,
                       "accelerometer: auto (probe an MPU6050 family at 0x68/0x69, then an ADXL345 at 0x53/0x1d), none, "
                       "mpu6050, mpu6500, mpu9250 or adxl345")
        ->capture_default_str();
}

std::vector<std::string> method_names_and_auto() {
    std::vector<std::string> names;
    for (CalibrationMethod method : fit_methods()) names.emplace_back(method_name(method));
    names.emplace_back(kAutoMethod);
    return names;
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
