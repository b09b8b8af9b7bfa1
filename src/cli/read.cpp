// `magcald read`: readings from the chip (raw counts, uT, and corrected field and heading
// when given a calibration), with the accelerometer's reading, pitch and roll when the board
// has one, and then the tilt-compensated heading beside the level formula's.
#include "magcald/chip/sensor.hpp"
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/compass.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/device_opener.hpp"

#include <fmt/core.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <thread>

namespace magcald::cli {
namespace {

struct ReadArguments {
    DeviceOptions device;
    int count = 10;
    int interval_ms = 100;
    std::string calibration;  // empty: none
    std::string record;       // empty: no recording; else the CSV to write (t, x,y,z, ax..az, gx..gz)
    double gain = kDefaultGainLsbPerGauss;
    const CLI::Option* gain_option = nullptr;  // to tell a given --gain from the default
};

// Without --gain: the calibration's gain (its counts were taken there), else the chip's default.
std::optional<double> chosen_gain(const ReadArguments& args, const std::optional<Calibration>& cal) {
    if (args.gain_option->count() > 0) return args.gain;
    if (cal) return cal->gain_lsb_per_gauss;
    return std::nullopt;
}

void print_header(bool calibrated, bool accelerometer) {
    fmt::print("{:>7} {:>7} {:>7} {:>9} {:>9} {:>9}", "raw_x", "raw_y", "raw_z", "x_uT", "y_uT", "z_uT");
    if (calibrated) fmt::print(" {:>9} {:>9} {:>9} {:>8}", "cal_x_uT", "cal_y_uT", "cal_z_uT", "heading");
    if (accelerometer) fmt::print(" {:>7} {:>7} {:>7} {:>7} {:>7}", "acc_x_g", "acc_y_g", "acc_z_g", "pitch", "roll");
    if (calibrated && accelerometer) fmt::print(" {:>8}", "tilt_hdg");
    fmt::print("\n");
}

// The accelerometer's columns: its reading in g (body frame once calibrated), pitch and roll,
// and with a calibration the tilt-compensated heading of the corrected field.
void print_accel(const std::optional<chip::AccelMeasurement>& accel, const std::optional<Calibration>& cal,
                 const std::optional<Eigen::Vector3d>& field) {
    if (!accel || accel->saturated) {
        // Saturated: shaken beyond the range; nothing: the chip had no new reading.
        const char* mark = accel ? "sat" : "-";
        fmt::print(" {:>7} {:>7} {:>7} {:>7} {:>7}", mark, mark, mark, "-", "-");
        if (cal) fmt::print(" {:>8}", "none");
        return;
    }
    CompassSettings settings;
    if (cal && cal->accel) settings.accel_calibration = *cal->accel;
    const Eigen::Vector3d f = body_specific_force(accel->g, settings);
    const std::optional<Tilt> tilt = tilt_from_specific_force(f);
    fmt::print(" {:>7} {:>7} {:>7} {:>7} {:>7}", format_fixed(f.x(), 4), format_fixed(f.y(), 4), format_fixed(f.z(), 4),
               tilt ? format_fixed(tilt->pitch_deg, 2) : "-", tilt ? format_fixed(tilt->roll_deg, 2) : "-");
    if (!cal) return;
    const TiltHeading heading = field ? tilt_compensated_heading(*field, f) : TiltHeading{};
    fmt::print(" {:>8}", heading.heading_deg ? format_heading(*heading.heading_deg, 2) : "none");
}

void print_reading(const chip::Measurement& reading, const std::optional<Calibration>& cal,
                   const std::optional<chip::AccelMeasurement>& accel, bool has_accel) {
    const double gain = reading.gain_lsb_per_gauss;
    fmt::print("{:>7} {:>7} {:>7}", reading.raw[0], reading.raw[1], reading.raw[2]);
    if (reading.saturated) {
        fmt::print(" saturated: an axis over-ranged (field beyond the range at {} LSB/G; try a lower gain)\n", gain);
        return;
    }
    std::optional<Eigen::Vector3d> corrected_field;
    const Eigen::Vector3d field_ut = counts_to_microtesla(reading.counts, gain);
    fmt::print(" {:>9} {:>9} {:>9}", format_fixed(field_ut.x(), 3), format_fixed(field_ut.y(), 3),
               format_fixed(field_ut.z(), 3));
    if (cal) {
        const Eigen::Vector3d corrected = apply_calibration(*cal, field_ut);
        corrected_field = corrected;
        const std::optional<double> heading = heading_degrees(corrected.x(), corrected.y());
        fmt::print(" {:>9} {:>9} {:>9} {:>8}", format_fixed(corrected.x(), 3), format_fixed(corrected.y(), 3),
                   format_fixed(corrected.z(), 3), heading ? format_heading(*heading, 2) : "none");
    }
    if (has_accel) print_accel(accel, cal, corrected_field);
    fmt::print("\n");
}

// `read --record`: rows of the raw readings with their time, for `magcald apply` to replay. With
// a gyroscope the chip's FIFO gives every sample (one row each, t from its sample clock, x, y, z
// the newest magnetometer reading); without one a row per reading, t from the monotonic clock.
class Recorder {
public:
    explicit Recorder(std::string path) : path_(std::move(path)), start_(std::chrono::steady_clock::now()) {}

    void add_frames(std::span<const chip::ImuFrame> frames, double period_s, const std::array<std::int16_t, 3>& mag) {
        for (const chip::ImuFrame& frame : frames) {
            Sample row = mag_row(mag);
            row.time_s = static_cast<double>(frames_++) * period_s;
            row.accel_g = frame.accel_g;
            row.gyro_dps = frame.gyro_dps;
            if (frame.accel_saturated || frame.gyro_saturated) {
                ++saturated_;
                continue;
            }
            rows_.push_back(row);
        }
    }
    void add_reading(const std::array<std::int16_t, 3>& mag, const std::optional<chip::AccelMeasurement>& accel) {
        Sample row = mag_row(mag);
        row.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        if (accel && !accel->saturated) row.accel_g = accel->g;
        rows_.push_back(row);
    }
    // Atomically, once: a recording cut short by an error is not left half-written.
    void write() const {
        write_output(path_, format_sample_csv(rows_));
        fmt::print(stderr, "recorded {} rows to {}{}\n", rows_.size(), path_,
                   saturated_ > 0 ? fmt::format(" ({} over-ranged frames left out)", saturated_) : std::string{});
    }

private:
    static Sample mag_row(const std::array<std::int16_t, 3>& mag) {
        Sample row;
        row.raw = Eigen::Vector3d(mag[0], mag[1], mag[2]);
        return row;
    }

    std::string path_;
    std::chrono::steady_clock::time_point start_;
    Samples rows_;
    long frames_ = 0;
    int saturated_ = 0;
};

// A batch is at most kMaxFifoFrames (160 ms at 100 Hz): a reading slower than that takes the
// backlog in several, as the daemon does (AccelSupervisor::collect_fifo), or the FIFO fills
// and overflows, losing frames, however long it holds. The MPU6050's 1024 bytes are 73 frames:
// five batches empty it; the bound only keeps a chip that never says "empty" from holding us.
constexpr int kMaxFifoBatchesPerReading = 8;

// The FIFO's frames into the recording; the newest frame's accelerometer, when there was one.
std::optional<chip::AccelMeasurement> record_fifo(chip::Imu& imu, Recorder& recorder,
                                                  const std::array<std::int16_t, 3>& mag) {
    std::optional<chip::AccelMeasurement> newest_accel;
    chip::drain_fifo(imu, kMaxFifoBatchesPerReading, [&](const chip::FifoBatch& batch) {
        if (batch.emptied())
            fmt::print(stderr, "the FIFO {}: {} frames lost (read more often: --interval-ms)\n",
                       batch.overflowed ? "overflowed" : "lost its alignment", batch.frames_lost);
        if (auto accel = chip::newest_accel_of(batch)) newest_accel = accel;
        recorder.add_frames(batch.view(), batch.sample_period_s, mag);
    });
    return newest_accel;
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
    // A recording for the attitude filter wants the field often (every chip does 50 Hz).
    settings.sample_rate_hz = args.record.empty() ? 10 : 50;
    chip.configure(settings);
    fmt::print(stderr, "{} on {}: {}\n", chip_name(sensor.model()), sensor.description(), chip.describe_settings());
    std::optional<chip::AccelSensor> accel = open_accelerometer(args.device, settings.sample_rate_hz);
    if (accel) {
        if (cal && cal->accel && cal->accel->model && !same_accel_family(*cal->accel->model, accel->model()))
            throw Error(fmt::format("{} holds an accelerometer calibration made with a {}, but the accelerometer on {} is "
                                    "a {}: calibrate this one",
                                    args.calibration, accel_name(*cal->accel->model), args.device.path,
                                    accel_name(accel->model())));
        fmt::print(stderr, "{} on {}: {}{}\n", accel_name(accel->model()), accel->description(),
                   accel->chip().describe_settings(), cal && cal->accel ? " (calibrated)" : " (uncalibrated)");
    }
    std::optional<Recorder> recorder;
    chip::Imu* imu = accel && !args.record.empty() ? accel->imu() : nullptr;
    if (!args.record.empty()) {
        recorder.emplace(args.record);
        if (imu) {
            imu->configure_gyroscope(chip::GyroSettings{});
            fmt::print(stderr, "recording the gyroscope too: {}\n", imu->describe_gyroscope());
        }
    }
    print_header(cal.has_value(), accel.has_value());
    for (int i = 0; args.count == 0 || i < args.count; ++i) {
        if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(args.interval_ms));
        const chip::Measurement reading = chip.read();
        std::optional<chip::AccelMeasurement> accel_reading;
        if (imu) {
            accel_reading = record_fifo(*imu, *recorder, reading.raw);
        } else {
            if (accel) accel_reading = accel->chip().collect();
            if (recorder) recorder->add_reading(reading.raw, accel_reading);
        }
        print_reading(reading, cal, accel_reading, accel.has_value());
        // One line at a time when piped; a reader that went away ends an endless read.
        if (std::fflush(stdout) != 0) throw Error("cannot write to standard output");
    }
    if (recorder) recorder->write();
}

}  // namespace

void add_read_command(CLI::App& app) {
    auto args = std::make_shared<ReadArguments>();
    CLI::App* command = app.add_subcommand("read", "Print readings from the chip: raw counts, uT, and with "
                                                   "--calibration the corrected field and heading");
    add_device_options(*command, args->device);
    command->add_option("--count", args->count, "number of readings; 0 = until interrupted")
        ->check(whole_number_in_range(0, std::numeric_limits<int>::max(), "a whole number, 0 or more"))
        ->capture_default_str();
    command->add_option("--interval-ms", args->interval_ms, "pause between readings (ms)")
        ->check(whole_number_in_range(0, 3600 * 1000))
        ->capture_default_str();
    command->add_option("--calibration", args->calibration, "calibration file to correct the readings with");
    command->add_option("--record", args->record,
                        "write the raw readings with their time to this CSV (t, x,y,z, ax,ay,az and, with a "
                        "gyroscope, every FIFO sample's gx,gy,gz) for `magcald apply` to replay, written when --count readings are done");
    args->gain_option = add_gain_option(*command, args->gain,
                                        "gain to configure, LSB per gauss (default: the calibration's, else the chip's: 1090 HMC5883L, 12000 QMC5883L)");
    command->callback([args] {
        if (!args->record.empty() && args->count == 0)
            throw Error("--record needs an end: give --count N (readings; the file is written when they are done)");
        run_read(*args);
    });
}

}  // namespace magcald::cli
