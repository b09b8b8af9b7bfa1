// `magcald apply`: a calibration applied to raw samples, giving the corrected field and heading.
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/attitude_filter.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/compass.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/files.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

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

// A row's cells, the line end left to the caller: the calibrated field `field` x, y, z (uT),
// |field|, heading (the level formula; empty where there is none), and with the accelerometer's
// columns (`tilt`) pitch, roll and tilt_heading.
std::string corrected_cells(const Eigen::Vector3d& field, const Sample& sample, const CompassSettings* tilt) {
    const std::optional<double> heading = heading_degrees(field.x(), field.y());
    return fmt::format("{},{},{},{},{}{}", format_fixed(field.x()), format_fixed(field.y()),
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

// A recording's nominal sample period: the median step of its time column (a first row, or a
// repeated time, takes it), so one late row does not set the integration's step for all.
double nominal_period_s(const Samples& samples) {
    std::vector<double> steps;
    for (std::size_t i = 1; i < samples.size(); ++i)
        if (samples[i].time_s && samples[i - 1].time_s && *samples[i].time_s > *samples[i - 1].time_s)
            steps.push_back(*samples[i].time_s - *samples[i - 1].time_s);
    if (steps.empty()) return 0.01;
    std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
    return steps[steps.size() / 2];
}

// A recording with the gyroscope replayed through the attitude filter, row by row, as the daemon
// runs it: ",fused_heading,fused_pitch,fused_roll,rate_of_turn,filter_state" per row (empty cells
// on a row without a gyroscope reading: the filter is not moved by it). The field is the row's
// calibrated x, y, z; the daemon's own field check (its expected field) is not replayed, the
// filter's magnetic rejection is.
class Replay {
public:
    explicit Replay(const Samples& samples) : period_s_(nominal_period_s(samples)) {}

    // The calibration's stored gyroscope bias (calibrate's), as the daemon seeds its filter:
    // without it (or a rest in the recording) the filter does not settle.
    void seed(const std::optional<GyroBias>& bias, const CompassSettings& settings) {
        if (bias) filter_.set_gyro_bias_dps(body_angular_rate(bias->bias_dps, settings));
    }

    std::string cells(const Eigen::Vector3d& field, const Sample& sample, const CompassSettings& settings) {
        if (!sample.gyro_dps || !sample.accel_g) return ",,,,,";
        double dt = period_s_;
        if (last_time_ && sample.time_s && *sample.time_s > *last_time_) dt = *sample.time_s - *last_time_;
        // A gap of more than a second (a recording paused, rows lost) is no step to integrate over.
        if (dt > 1.0) {
            filter_.restart();
            dt = period_s_;
        }
        if (sample.time_s) last_time_ = sample.time_s;
        ImuSample imu;
        imu.gyro_dps = body_angular_rate(*sample.gyro_dps, settings);
        imu.specific_force_g = body_specific_force(*sample.accel_g, settings);
        // A recording repeats the newest magnetometer reading on every FIFO row until the next:
        // only a changed x, y, z is a new field (the filter holds it in between, as the daemon's
        // does; a repeated one would be fed as fresh at every row).
        if (!last_raw_ || sample.raw != *last_raw_) imu.field = field;
        last_raw_ = sample.raw;
        filter_.update(imu, dt);
        return fmt::format(",{},{},{},{},{}", format_heading(filter_.heading_deg()), format_fixed(filter_.pitch_deg()),
                           format_fixed(filter_.roll_deg()), format_fixed(filter_.rate_of_turn_dps()),
                           filter_state_word(filter_.state()));
    }

private:
    AttitudeFilter filter_;
    double period_s_;
    std::optional<double> last_time_;
    std::optional<Eigen::Vector3d> last_raw_;
};

void run_apply(const ApplyArguments& args) {
    const Calibration cal = io::load_calibration(args.calibration);
    const SampleCsv csv = parse_sample_csv(io::read_file(args.input, io::kMaxSampleCsvBytes), args.input);
    if (csv.saturated_rows_skipped > 0) {
        fmt::print(stderr, "magcald: {}: skipped {} rows with -4096 (saturated)\n", args.input,
                   csv.saturated_rows_skipped);
    }
    std::optional<CompassSettings> tilt;
    if (csv.has_accel_columns) tilt = tilt_settings(cal, args.calibration);
    std::optional<Replay> replay;
    if (csv.has_gyro_columns) {
        if (!csv.has_accel_columns)
            throw ParseError(fmt::format("{}: gx, gy, gz without ax, ay, az: the attitude filter needs the "
                                         "accelerometer beside the gyroscope",
                                         args.input));
        if (!csv.samples.empty() && !csv.samples.front().time_s)
            throw ParseError(fmt::format("{}: the gyroscope's gx, gy, gz need the time column t (seconds) to be "
                                         "replayed: record with `magcald read --record`",
                                         args.input));
        replay.emplace(csv.samples);
        replay->seed(cal.gyro_bias, *tilt);
    }
    std::string out = tilt ? "x,y,z,magnitude,heading,pitch,roll,tilt_heading" : "x,y,z,magnitude,heading";
    out += replay ? ",fused_heading,fused_pitch,fused_roll,rate_of_turn,filter_state\n" : "\n";
    for (const Sample& sample : csv.samples) {
        const Eigen::Vector3d field = apply_calibration(cal, counts_to_microtesla(sample.raw, cal.gain_lsb_per_gauss));
        out += corrected_cells(field, sample, tilt ? &*tilt : nullptr);
        if (replay) out += replay->cells(field, sample, *tilt);
        out += '\n';
    }
    write_output(args.output.empty() ? "-" : args.output, out);
}

}  // namespace

void add_apply_command(CLI::App& app) {
    auto args = std::make_shared<ApplyArguments>();
    CLI::App* command = app.add_subcommand(
        "apply", "Correct raw samples with a calibration: CSV x,y,z,magnitude,heading (uT, degrees), "
                 "pitch,roll,tilt_heading for samples with ax,ay,az, and a recording with gx,gy,gz replayed through "
                 "the attitude filter: fused_heading,fused_pitch,fused_roll,rate_of_turn,filter_state");
    command->add_option("--calibration", args->calibration, "calibration file (from `magcald fit`)")->required();
    command->add_option("--input", args->input,
                        "raw sample CSV (x,y,z counts, ax,ay,az g, t s and gx,gy,gz deg/s; other columns ignored)")
        ->required();
    command->add_option("--output", args->output, "CSV to write (atomically); - or none: standard output");
    command->callback([args] { run_apply(*args); });
}

}  // namespace magcald::cli
