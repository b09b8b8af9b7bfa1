// Helpers shared by the subcommands: common options and the way numbers are shown.
#pragma once

#include "magcald/chip/probe.hpp"
#include "magcald/chip/accel_sensor.hpp"
#include "magcald/chip/sensor.hpp"
#include "magcald/io/files.hpp"

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace magcald::cli {

// --gain LSB_PER_GAUSS, checked against the gains of every supported chip (HMC5883L: 1370 1090
// 820 660 440 390 330 230; QMC5883L: 12000 3000); the chip found checks its own.
CLI::Option* add_gain_option(CLI::App& command, double& gain_lsb_per_gauss, const std::string& description);

// Where the chip is: --device PATH|sim|sim:qmc5883l (required), --chip auto|hmc5883l|qmc5883l
// (default auto: 0x1e, then 0x0d) and --address (default: the chip's own; 7-bit, in the range
// every front end accepts: i2c::kFirstAddress..kLastAddress).
struct DeviceOptions {
    std::string path;
    int address = 0;  // 0: the chip's own. int, not uint8_t: CLI11 would read a uint8_t as a character
    std::string chip = "auto";
    std::string accel = "auto";  // --accel: auto, none, or an accelerometer's name
};
void add_device_options(CLI::App& command, DeviceOptions& options);
// The chip and address the options ask for; throws ParseError for an unknown chip.
chip::ChipChoice chip_choice(const DeviceOptions& options);
// The accelerometer --accel asks for; throws ParseError for an unknown one.
chip::AccelChoice accel_choice(const DeviceOptions& options);
// Finds the chip the options name on their device (chip::Sensor::find's errors), after opening
// an MPU's I2C bypass where one answers (GY-86/GY-87), which it reports on stderr.
chip::Sensor open_sensor(const DeviceOptions& options);
// The accelerometer --accel asks for on the device, configured for `sample_rate_hz`; nullopt
// when none answers (auto) or --accel none. A fixed chip that does not answer is an Error.
std::optional<chip::AccelSensor> open_accelerometer(const DeviceOptions& options, double sample_rate_hz);

// --method of fit and calibrate: every fit method's name, and `auto`, which is no method a
// calibration can have: it picks one of the others (fit_auto.hpp).
inline constexpr const char* kAutoMethod = "auto";
std::vector<std::string> method_names_and_auto();

// Now as ISO 8601 UTC, e.g. "2026-12-13T16:00:00Z": the Date of a new calibration.
std::string utc_timestamp_now();

// --address: the I2C address option, checked against the one valid range.
CLI::Option* add_address_option(CLI::App& command, int& address);

// CLI11 checks of a number option; CLI11 prefixes the option's name. A finite number in
// [low, high]: "north is not a number (a number from -90 to 90 deg)", "91 is out of range (...)".
CLI::Validator number_in_range(double low, double high, const std::string& unit);
// A whole number in [low, high] (hexadecimal "0x1e" too): "abc is not a number", "1.5 is not a
// whole number", "5 is out of range", each with what is allowed: `allowed_words`, or "a whole
// number from LOW to HIGH".
CLI::Validator whole_number_in_range(long long low, long long high, const std::string& allowed_words = {});

// Fixed four decimals, with "-0.0000" shown as "0.0000".
std::string format_fixed(double value, int decimals = 4);
// A heading rounded to `decimals`, kept in [0, 360) after rounding (359.99999 -> "0.0000").
std::string format_heading(double heading_deg, int decimals = 4);

// An output file of a command: "-" is standard output; anything else is written atomically
// (io::write_file_atomically's rules), with its warning, if any, on stderr.
void write_output(const std::string& path, const std::string& text);
// Prints a write's warning (the file is in place but may not be durable yet) on stderr.
void warn_if_not_durable(const io::WriteResult& result);

// "x y z" with fixed decimals, separated by spaces.
std::string format_vector(const Eigen::Vector3d& v, int decimals = 4);

}  // namespace magcald::cli
