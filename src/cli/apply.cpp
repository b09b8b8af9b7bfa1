// `magcald apply`: a calibration applied to raw samples, giving the corrected field and heading.
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/compass.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/files.hpp"

#include <fmt/core.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

namespace magcald::cli {
namespace {

struct ApplyArguments {
    std::string calibration;
    std::string input;
    std::string output;  // empty: stdout
};

// The accelerometer's columns for a row: ",pitch,roll,tilt_heading" (degrees) of the body the
// settings' accelerometer calibration puts the reading in; empty cells where the row has no
// reading, and no tilt_heading where tilt.hpp refuses one (past 80 degrees of pitch, a vertical field).
std::string tilt_cells(const Eigen::Vector3d& field, const Sample& sample, const CompassSettings& settings) {
    if (!sample.accel_g) return ",,,";
    const Eigen::Vector3d force = body_specific_force(*sample.accel_g, settings);
    const std::optional<Tilt> tilt = tilt_from_specific_force(force);
    const std::optional<double> heading = tilt_compensated_heading(field, force).heading_deg;
    return fmt::format(",{},{},{}", tilt ? format_fixed(tilt->pitch_deg) : std::string{},
                       tilt ? format_fixed(tilt->roll_deg) : std::string{},
                       heading ? format_heading(*heading) : std::string{});
}

// One output row: corrected x, y, z (uT), |corrected|, heading (the level formula; empty where
// there is none), and with the accelerometer's columns (`tilt`) pitch, roll and tilt_heading.
std::string corrected_row(const Calibration& cal, const Sample& sample, const CompassSettings* tilt) {
    const Eigen::Vector3d field = apply_calibration(cal, counts_to_microtesla(sample.raw, cal.gain_lsb_per_gauss));
    const std::optional<double> heading = heading_degrees(field.x(), field.y());
    return fmt::format("{},{},{},{},{}{}\n", format_fixed(field.x()), format_fixed(field.y()),
                       format_fixed(field.z()), format_fixed(field.norm()),
                       heading ? format_heading(*heading) : std::string{},
                       tilt ? tilt_cells(field, sample, *tilt) : std::string{});
}

// The accelerometer as apply uses it: the calibration's accelerometer part, or the raw reading
// (said on stderr) when it has none.
CompassSettings tilt_settings(const Calibration& cal, const std::string& calibration_path) {
    CompassSettings settings;
    settings.calibration = cal;
    if (cal.accel) {
        settings.accel_calibration = *cal.accel;
    } else {
        fmt::print(stderr,
                   "magcald: {} has no accelerometer calibration: pitch, roll and tilt_heading are from the raw "
                   "ax, ay, az (uncalibrated)\n",
                   calibration_path);
    }
    return settings;
}

void run_apply(const ApplyArguments& args) {
    const Calibration cal = io::load_calibration(args.calibration);
    const SampleCsv csv = parse_sample_csv(io::read_file(args.input, io::kMaxSampleCsvBytes), args.input);
    if (csv.saturated_rows_skipped > 0) {
        fmt::print(stderr, "magcald: {}: skipped {} rows with -4096 (saturated)\n", args.input,
                   csv.saturated_rows_skipped);
    }
    std::optional<CompassSettings> tilt;
    if (csv.has_accel_columns) tilt = tilt_settings(cal, args.calibration);
    std::string out = tilt ? "x,y,z,magnitude,heading,pitch,roll,tilt_heading\n" : "x,y,z,magnitude,heading\n";
    for (const Sample& sample : csv.samples) out += corrected_row(cal, sample, tilt ? &*tilt : nullptr);
    write_output(args.output.empty() ? "-" : args.output, out);
}

}  // namespace

void add_apply_command(CLI::App& app) {
    auto args = std::make_shared<ApplyArguments>();
    CLI::App* command = app.add_subcommand(
        "apply", "Correct raw samples with a calibration: CSV x,y,z,magnitude,heading (uT, degrees), and "
                 "pitch,roll,tilt_heading for samples with ax,ay,az");
    command->add_option("--calibration", args->calibration, "calibration file (from `magcald fit`)")->required();
    command->add_option("--input", args->input, "raw sample CSV (x,y,z counts, ax,ay,az g; other columns ignored)")
        ->required();
    command->add_option("--output", args->output, "CSV to write (atomically); - or none: standard output");
    command->callback([args] { run_apply(*args); });
}

}  // namespace magcald::cli
