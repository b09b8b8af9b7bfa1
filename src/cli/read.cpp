// `magcald read`: readings from the chip (raw counts, uT, and corrected field and heading
// when given a calibration).
#include "magcald/chip/sensor.hpp"
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/device_opener.hpp"

#include <fmt/core.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>

namespace magcald::cli {
namespace {

struct ReadArguments {
    DeviceOptions device;
    int count = 10;
    int interval_ms = 100;
    std::string calibration;  // empty: none
    double gain = kDefaultGainLsbPerGauss;
    const CLI::Option* gain_option = nullptr;  // to tell a given --gain from the default
};

// Without --gain: the calibration's gain (its counts were taken there), else the chip's default.
std::optional<double> chosen_gain(const ReadArguments& args, const std::optional<Calibration>& cal) {
    if (args.gain_option->count() > 0) return args.gain;
    if (cal) return cal->gain_lsb_per_gauss;
    return std::nullopt;
}

void print_header(bool calibrated) {
    fmt::print("{:>7} {:>7} {:>7} {:>9} {:>9} {:>9}", "raw_x", "raw_y", "raw_z", "x_uT", "y_uT", "z_uT");
    if (calibrated) fmt::print(" {:>9} {:>9} {:>9} {:>8}", "cal_x_uT", "cal_y_uT", "cal_z_uT", "heading");
    fmt::print("\n");
}

void print_reading(const chip::Measurement& reading, const std::optional<Calibration>& cal) {
    const double gain = reading.gain_lsb_per_gauss;
    fmt::print("{:>7} {:>7} {:>7}", reading.raw[0], reading.raw[1], reading.raw[2]);
    if (reading.saturated) {
        fmt::print(" saturated: an axis over-ranged (field beyond the range at {} LSB/G; try a lower gain)\n", gain);
        return;
    }
    const Eigen::Vector3d field_ut = counts_to_microtesla(reading.counts, gain);
    fmt::print(" {:>9} {:>9} {:>9}", format_fixed(field_ut.x(), 3), format_fixed(field_ut.y(), 3),
               format_fixed(field_ut.z(), 3));
    if (cal) {
        const Eigen::Vector3d corrected = apply_calibration(*cal, field_ut);
        const std::optional<double> heading = heading_degrees(corrected.x(), corrected.y());
        fmt::print(" {:>9} {:>9} {:>9} {:>8}", format_fixed(corrected.x(), 3), format_fixed(corrected.y(), 3),
                   format_fixed(corrected.z(), 3), heading ? format_heading(*heading, 2) : "none");
    }
    fmt::print("\n");
}

void run_read(const ReadArguments& args) {
    std::optional<Calibration> cal;
    if (!args.calibration.empty()) cal = io::load_calibration(args.calibration);
    chip::Sensor sensor = open_sensor(args.device);
    if (cal && cal->chip != sensor.model())
        throw Error(fmt::format("{} is a calibration made on a {}, but the chip on {} is a {}: the units agree, the "
                                "sensor does not; calibrate this one",
                                args.calibration, chip_name(cal->chip), args.device.path, chip_name(sensor.model())));
    chip::Magnetometer& chip = sensor.chip();
    // The command line reads slowly: the chip's slowest output rate keeps its noise lowest.
    chip::MeasurementSettings settings;
    settings.gain_lsb_per_gauss = chosen_gain(args, cal);
    settings.sample_rate_hz = 10;
    chip.configure(settings);
    fmt::print(stderr, "{} on {}: {}\n", chip_name(sensor.model()), sensor.description(), chip.describe_settings());

    print_header(cal.has_value());
    for (int i = 0; args.count == 0 || i < args.count; ++i) {
        if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(args.interval_ms));
        print_reading(chip.read(), cal);
        // One line at a time when piped; a reader that went away ends an endless read.
        if (std::fflush(stdout) != 0) throw Error("cannot write to standard output");
    }
}

}  // namespace

void add_read_command(CLI::App& app) {
    auto args = std::make_shared<ReadArguments>();
    CLI::App* command = app.add_subcommand("read", "Print readings from the chip: raw counts, uT, and with "
                                                   "--calibration the corrected field and heading");
    add_device_options(*command, args->device);
    command->add_option("--count", args->count, "number of readings; 0 = until interrupted")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    command->add_option("--interval-ms", args->interval_ms, "pause between readings (ms)")
        ->check(CLI::Range(0, 3600 * 1000))
        ->capture_default_str();
    command->add_option("--calibration", args->calibration, "calibration file to correct the readings with");
    args->gain_option = add_gain_option(*command, args->gain,
                                        "gain to configure, LSB per gauss (default: the calibration's, else the chip's: 1090 HMC5883L, 12000 QMC5883L)");
    command->callback([args] { run_read(*args); });
}

}  // namespace magcald::cli
