// `magcald fit`: samples (CSV: face rows, free-rotation rows or both) in, a calibration file out.
#include "magcald/cli/calibrate_report.hpp"
#include "magcald/cli/commands.hpp"
#include "magcald/cli/location_options.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/accel_calibration.hpp"
#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_auto.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/text.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/files.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>

namespace magcald::cli {
namespace {

struct FitArguments {
    std::string method;
    std::string input;
    std::string output;
    double gain = kDefaultGainLsbPerGauss;
    bool keep_backup = false;
    LocationArguments location;
    std::string accel_chip;  // empty: the accelerometer columns are not fitted
};

std::vector<std::string> accel_chip_names() {
    std::vector<std::string> names;
    for (AccelModel model : {AccelModel::Mpu6050, AccelModel::Mpu6500, AccelModel::Mpu9250, AccelModel::Adxl345})
        names.emplace_back(accel_name(model));
    return names;
}

// The accelerometer's six-position calibration from the face rows' ax, ay, az, into `cal`, as
// calibrate makes it; the words for the report ("" when not asked for). Its model must be
// given: a calibration names the chip it belongs to, and the daemon uses it only for that chip.
std::string fit_accelerometer(const FitArguments& args, const Samples& samples, Calibration& cal) {
    if (cal.method == CalibrationMethod::Gravity) {
        // Its body frame is the accelerometer's: the calibration is nothing without it.
        if (args.accel_chip.empty())
            throw Error(fmt::format("{}: the gravity method calibrates the accelerometer too, and a calibration names "
                                    "the accelerometer it belongs to: give --accel-chip ({})",
                                    args.input, known_accel_names()));
        return calibrate_accelerometer({}, parse_accel_name(args.accel_chip).value(), cal);
    }
    const bool has_readings =
        std::any_of(samples.begin(), samples.end(), [](const Sample& s) { return s.accel_g.has_value(); });
    if (args.accel_chip.empty()) {
        if (has_readings) {
            fmt::print(stderr,
                       "magcald: {}: the accelerometer columns (ax, ay, az) are not fitted: a calibration names "
                       "the accelerometer it belongs to; give --accel-chip ({}) to calibrate it too\n",
                       args.input, known_accel_names());
        }
        return "";
    }
    const AccelModel model = parse_accel_name(args.accel_chip).value();  // CLI11 checked
    if (!has_readings) {
        return fmt::format("Accelerometer: not calibrated ({} has no accelerometer readings: columns ax, ay, az); "
                           "the magnetometer's calibration stands.\n",
                           args.input);
    }
    return calibrate_accelerometer(accel_poses_of(samples), model, cal);
}

void print_calibration(const Calibration& cal, const std::string& input, std::FILE* out) {
    const Quality& q = cal.quality;
    fmt::print(out, "method     {} ({} samples from {}, gain {} LSB/G)\n", method_name(cal.method), q.sample_count, input,
               cal.gain_lsb_per_gauss);
    for (int row = 0; row < 3; ++row) {
        fmt::print(out, "{}[ {:>9} {:>9} {:>9} ]\n", row == 0 ? "matrix     " : "           ",
                   format_fixed(cal.matrix(row, 0), 6), format_fixed(cal.matrix(row, 1), 6),
                   format_fixed(cal.matrix(row, 2), 6));
    }
    fmt::print(out, "offset     {} uT (raw space)\n", format_vector(cal.offset_ut));
    fmt::print(out, "quality    field spread {} % of the mean field {} uT\n", format_fixed(q.field_spread_percent, 3),
               format_fixed(q.mean_field_ut, 3));
    fmt::print(out, "           axis angles {} {} {} deg (X^Y Y^Z Z^X)\n", format_fixed(q.axis_angles_deg[0], 3),
               format_fixed(q.axis_angles_deg[1], 3), format_fixed(q.axis_angles_deg[2], 3));
    fmt::print(out, "           vertical field {} uT, noise {} uT\n", format_fixed(q.vertical_field_ut, 3),
               format_fixed(q.noise_ut, 3));
    fmt::print(out, "           coverage {} % of the direction sphere, {} readings rejected, expected heading error {} deg\n",
               format_fixed(q.coverage_percent, 0), q.rejected_count, format_fixed(q.expected_heading_error_deg, 3));
    if (cal.method == CalibrationMethod::Hybrid || cal.method == CalibrationMethod::Gravity) {
        fmt::print(out, "           mounting rotation {} deg (rotation vector, sensor against the {})\n",
                   format_fixed(mount_angle_deg(q), 3),
                   cal.method == CalibrationMethod::Gravity ? "accelerometer" : "body");
    }
    // The same verdict as calibrate's: a fit from a file is no more trusted than one made live.
    const Verdict verdict = judge_calibration(cal);
    fmt::print(out, "verdict    {}\n", to_upper(level_name(verdict.level)));
    for (const std::string& reason : verdict.reasons) fmt::print(out, "           {}\n", reason);
}

// The method asked for, or for auto the one the data support best (and why, printed to `out`).
Calibration fit_as_asked(const FitArguments& args, const Samples& samples, const FitOptions& options, std::FILE* out) {
    if (args.method != kAutoMethod) return fit(parse_method(args.method).value(), samples, options);  // CLI11 checked
    const AutoFit chosen = fit_auto(samples, options);
    fmt::print(out, "auto chose {}\n", chosen.reason);
    return chosen.calibration;
}

void run_fit(const FitArguments& args) {
    const SampleCsv csv = parse_sample_csv(io::read_file(args.input, io::kMaxSampleCsvBytes), args.input);
    if (csv.saturated_rows_skipped > 0) {
        fmt::print(stderr, "magcald: {}: skipped {} rows with -4096 (saturated)\n", args.input,
                   csv.saturated_rows_skipped);
    }
    FitOptions options;
    options.gain_lsb_per_gauss = args.gain;
    std::optional<ExpectedField> expected;
    if (const auto position = args.location.position()) {
        expected = expected_field_today(*position, args.location.model);
        options.expected_field_ut = expected->total_ut;
        options.expected_inclination_deg = expected->inclination_deg;
    }
    Calibration cal;
    try {
        cal = fit_as_asked(args, csv.samples, options, args.output == "-" ? stderr : stdout);
    } catch (const FitError& e) {
        throw FitError(fmt::format("the {} fit refused {}: {}{}", args.method, args.input, e.what(),
                                   expected ? " (expected: " + describe(*expected) + ")" : ""));
    }
    if (expected) cal.location = expected->position;
    cal.gain_lsb_per_gauss = args.gain;
    // The gain says which chip took the counts: 12000 and 3000 LSB/G are the QMC5883L's ranges.
    cal.chip = args.gain == 12000 || args.gain == 3000 ? ChipModel::Qmc5883l : ChipModel::Hmc5883l;
    cal.date = utc_timestamp_now();
    const std::string accel_words = fit_accelerometer(args, csv.samples, cal);
    if (args.output == "-") {
        // The calibration file on standard output, the report beside it on stderr.
        parse_calibration(format_calibration(cal), "the calibration");  // what is printed must load again
        print_calibration(cal, args.input, stderr);
        fmt::print(stderr, "{}", accel_words);
        if (expected) fmt::print(stderr, "expected   {}: the corrected field is scaled to it\n", describe(*expected));
        write_output("-", format_calibration(cal));
        return;
    }
    warn_if_not_durable(io::save_calibration(args.output, cal, args.keep_backup));
    print_calibration(cal, args.input, stdout);
    fmt::print("{}", accel_words);
    if (expected) fmt::print("expected   {}: the corrected field is scaled to it\n", describe(*expected));
    fmt::print("wrote      {}\n", args.output);
}

}  // namespace

void add_fit_command(CLI::App& app) {
    auto args = std::make_shared<FitArguments>();
    CLI::App* command = app.add_subcommand(
        "fit", "Fit a calibration to samples (CSV: x,y,z[,face[,turn]][,ax,ay,az][,pose]) and write the calibration file");
    command->add_option("--method", args->method,
                        "seed (the paper's method), six-face (the faces), ellipsoid (free rotation: rows with no "
                        "face), hybrid (both kinds of rows), gravity (free rows and still poses with accelerometer "
                        "readings: the pose column, no brick; needs --accel-chip), or auto (the best the rows "
                        "support, and why)")
        ->required()
        ->check(CLI::IsMember(method_names_and_auto()));
    command->add_option("--input", args->input, "sample CSV (raw counts, face, turn)")->required();
    command->add_option("--output", args->output, "calibration file to write (atomically), or - for standard output")->required();
    add_gain_option(*command, args->gain, "gain the samples were recorded at, LSB per gauss");
    command->add_flag("--keep-backup", args->keep_backup, "copy an existing OUTPUT to OUTPUT.bak first");
    add_location_options(*command, args->location);
    command->add_option("--accel-chip", args->accel_chip,
                        "the accelerometer the samples' ax,ay,az were read from (MPU6050, MPU6500, MPU9250, "
                        "ADXL345): calibrate it too, on the six faces' mean readings")
        ->check(CLI::IsMember(accel_chip_names(), CLI::ignore_case));
    command->callback([args] { run_fit(*args); });
}

}  // namespace magcald::cli
