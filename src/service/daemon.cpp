#include "magcald/service/daemon.hpp"

#include "magcald/core/attitude_filter.hpp"
#include "magcald/core/calibration_file.hpp"
#include "magcald/core/compass.hpp"
#include "magcald/core/disturbance.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/tilt_monitor.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/device_opener.hpp"
#include "magcald/io/wmm_file.hpp"
#include "magcald/service/access.hpp"
#include "magcald/service/accel_supervisor.hpp"
#include "magcald/service/bus_connection.hpp"
#include "magcald/service/callback_guard.hpp"
#include "magcald/service/config.hpp"
#include "magcald/service/dbus_object.hpp"
#include "magcald/service/location.hpp"
#include "magcald/service/log.hpp"
#include "magcald/service/nmea_output.hpp"
#include "magcald/service/sd_handles.hpp"
#include "magcald/service/sensor_proxy.hpp"
#include "magcald/service/sensor_supervisor.hpp"
#include "magcald/service/timer_period.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/core.h>
#include <sys/stat.h>
#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace magcald::service {
namespace {

constexpr std::uint64_t kStatusIntervalUsec = 1'000'000;
// Reconnecting to a bus that went away: first after 100 ms, then doubling up to 5 s.
constexpr std::uint64_t kFirstReconnectUsec = 100'000;
constexpr std::uint64_t kMaxReconnectUsec = 5'000'000;

bool file_exists(const std::string& path) {
    struct stat info {};
    return ::stat(path.c_str(), &info) == 0;
}

// "unix:path=/run/x,guid=0123" -> "unix:path=/run/x" (a guid pins one instance of a bus).
std::string without_guid(const std::string& address) {
    std::string out;
    std::size_t start = 0;
    while (start <= address.size()) {
        const std::size_t end = std::min(address.find(',', start), address.size());
        const std::string part = address.substr(start, end - start);
        if (!part.starts_with("guid=")) out += (out.empty() ? "" : ",") + part;
        start = end + 1;
    }
    return out;
}

// Whether two settings put the sensors' readings into different body frames: the field through
// the magnetometer's calibration, the specific force and the angular rate through the
// accelerometer's (body_specific_force, body_angular_rate), all of them through the mounts.
bool body_frames_differ(const CompassSettings& a, const CompassSettings& b) {
    return a.calibration.matrix != b.calibration.matrix || a.calibration.offset_ut != b.calibration.offset_ut ||
           a.accel_calibration.matrix != b.accel_calibration.matrix ||
           a.accel_calibration.offset_g != b.accel_calibration.offset_g || a.mount != b.mount ||
           a.accel_mount != b.accel_mount;
}

// The location's model is evaluated again when the UTC date changes: the timer looks at the
// next midnight (just after), and at least hourly so that a clock set late (a Raspberry Pi
// without a real-time clock, until NTP) or turned back is followed soon.
constexpr std::uint64_t kLocationCheckUsec = 3'600'000'000;

std::uint64_t next_location_check_usec(std::uint64_t realtime_now) {
    return std::min(next_utc_midnight_usec(realtime_now) + 1'000'000, realtime_now + kLocationCheckUsec);
}

// The model file for `config`, or why there is none. Only read when a location is set.
WmmSource load_wmm(const DaemonConfig& config) {
    WmmSource source;
    try {
        source.path = io::locate_wmm_file(
            io::wmm_file_candidates(config.wmm_model_path, std::getenv("MAGCALD_WMM_FILE"), "[Location] Model="),
            "[Location] Model=");
        source.model = io::load_wmm_model(source.path);
    } catch (const Error& e) {
        source.problem = e.what();
    }
    return source;
}

class Daemon final : public CalibrationSink {
public:
    explicit Daemon(const RunOptions& options) : options_(options) {}

    void run();

    void set_calibration(const Calibration& given) override;
    void reload_calibration() override;

private:
    DaemonConfig load_config_with_overrides() const;
    void apply_config(const DaemonConfig& config);
    void load_calibration_file(bool at_startup);
    void apply_calibration(const Calibration& cal);
    void apply_accel_calibration(const Calibration& cal);
    void seed_gyro_bias(const Calibration& cal);
    void update_tilt_limits();
    void connect_bus();
    void start_sensor_proxy();  // [Compat] SensorProxy=yes: net.hadess.SensorProxy too (or not, saying why)
    bool try_reconnect();
    void schedule_reconnect(std::uint64_t delay_usec);
    void add_signal(int signal_number);
    void start_timer();
    // The [Nmea] output (nmea_output.hpp), when configured; a failure to open it is logged and
    // the compass runs on without it.
    void start_nmea();
    void publish();           // the state as it is
    void reapply_settings();  // the last sample again through new settings, then publish
    void notify_status(bool force);
    void set_state(SensorState state, std::string detail);
    // The location (src/service/location.cpp) and the disturbance check.
    void configure_location();
    bool refresh_location(bool force);  // true when evaluated (a new date, or forced)
    void start_location_timer();
    static int on_location_timer(sd_event_source* source, std::uint64_t usec, void* userdata);
    void update_disturbance_reference();
    void judge_field();   // a valid sample: running or disturbed
    void forget_field();  // no valid sample

    static int on_tick(sd_event_source* source, std::uint64_t usec, void* userdata);
    static int on_signal(sd_event_source* source, const signalfd_siginfo* info, void* userdata);
    static int on_disconnected(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int on_reconnect_timer(sd_event_source* source, std::uint64_t usec, void* userdata);
    void tick();
    void tick_accelerometer(std::uint64_t now_usec);
    void on_accel_event(std::uint64_t now_usec, const AccelEvent& event);
    void open_bypass();
    bool tilt_in_use() const;
    void update_tilt_state();
    // The gyroscope (an MPU with [Gyroscope] Enabled=auto): its frames go through the attitude
    // filter, whose heading, pitch and roll replace the accelerometer-only ones once it settled.
    bool fusion_in_use() const { return accel_ && accel_->gyro_active(); }
    void take_frames(const AccelEvent& event);
    void restart_filter(std::string why);
    void feed_filter(bool with_field);
    void apply_fusion();
    std::string filter_words() const;
    void compute(const RawSample& raw, std::uint64_t timestamp_usec);
    void on_reading(const chip::Measurement& reading);
    void on_set_up(const SensorEvent& event);
    void apply_file_calibration();   // the file's calibration, if it is for the chip in use
    std::optional<ChipModel> chip_in_use() const;
    std::string running_detail() const;
    void on_failure(const SensorEvent& event);
    void reload();

    RunOptions options_;
    DaemonConfig config_;
    CompassSettings compass_;
    PublishedState state_;

    EventPtr event_;
    BusPtr bus_;
    SlotPtr disconnect_slot_;
    std::unique_ptr<DbusObject> object_;
    std::unique_ptr<SensorProxy> sensor_proxy_;  // null when off, or refused (sensor_proxy.hpp)
    EventSourcePtr reconnect_timer_;
    std::uint64_t reconnect_delay_usec_ = kFirstReconnectUsec;
    std::string bus_address_;  // --bus, without its guid once the bus was lost
    EventSourcePtr timer_;
    std::unique_ptr<NmeaOutput> nmea_;
    std::vector<EventSourcePtr> signal_sources_;
    std::optional<SensorSupervisor> sensor_;
    std::optional<AccelSupervisor> accel_;
    TiltMonitor tilt_;
    std::string accel_absent_;     // why there is no accelerometer (Chip=auto found none), or empty
    std::string bypass_words_;     // the last bypass attempt's words, to log a change once
    std::string heading_problem_;  // why the last sample has no tilt-compensated heading, or empty
    std::string accel_calibration_problem_;  // why the file's accelerometer calibration is not applied
    AttitudeFilter filter_;
    std::vector<ImuSample> pending_imu_;  // this tick's frames in the body frame, for the filter (capacity kept)
    double imu_period_s_ = 0.01;
    std::string filter_restart_why_;      // what last re-initialised the filter ("" at start-up)
    // The calibration's gyroscope bias is in the filter (or was refused, said once): the
    // accelerometer set up again after a failure keeps what the filter has learnt since.
    bool gyro_bias_seeded_ = false;
    std::uint64_t last_status_usec_ = 0;
    WmmSource wmm_;
    LocationEstimate location_;
    UtcDate location_date_;
    DisturbanceMonitor disturbance_;
    EventSourcePtr location_timer_;
    // The calibration file as loaded, and why it is not applied (made on another chip).
    std::optional<Calibration> file_calibration_;
    std::string calibration_problem_;
    // The chip and gain of the last reading: what SetCalibration records. None before a chip
    // was read (Chip= names a chip, but not its gain; the HMC5883L's default is no QMC5883L's).
    std::optional<ChipModel> read_chip_;
    double read_gain_lsb_per_gauss_ = 0.0;
};

DaemonConfig Daemon::load_config_with_overrides() const {
    const bool explicit_path = !options_.config_path.empty();
    DaemonConfig config = load_config(explicit_path ? options_.config_path : default_config_path(), !explicit_path);
    if (options_.device) config.device = *options_.device;
    return config;
}

// The settings that may change while running (everything but the device, address and chip).
void Daemon::apply_config(const DaemonConfig& config) {
    const CompassSettings before = compass_;
    config_ = config;
    compass_.mount = config_.mount_matrix();
    compass_.accel_mount = config_.accel_mount_matrix();
    // A new mount turns the body frame the filter works in, as a new calibration does.
    if (fusion_in_use() && body_frames_differ(before, compass_)) restart_filter("the mount rotation changed");
    update_tilt_limits();
    compass_.declination_deg = config_.declination_deg;
    state_.declination_deg = config_.declination_deg;
    state_.sample_rate_hz = config_.sample_rate_hz;
    state_.calibration_path = config_.calibration_path;
    configure_location();
}

void Daemon::configure_location() {
    disturbance_.set_limits(config_.disturbance_limits());
    wmm_ = config_.location ? load_wmm(config_) : WmmSource{};
    refresh_location(true);
}

bool Daemon::refresh_location(bool force) {
    const UtcDate today = utc_date(sys::realtime_usec());
    if (!force && today == location_date_) return false;
    location_date_ = today;
    LocationEstimate fresh = estimate_location(config_, wmm_, today);
    if (!fresh.warning.empty())
        log(LogLevel::Warning, "location: {}", fresh.detail);
    else if (!fresh.detail.empty())
        log(LogLevel::Info, "location: {}", fresh.detail);
    location_ = std::move(fresh);
    compass_.declination_deg = location_.declination_deg;
    publish_location(location_, config_, state_);
    update_disturbance_reference();
    return true;
}

int Daemon::on_location_timer(sd_event_source* source, std::uint64_t, void* userdata) {
    auto* self = static_cast<Daemon*>(userdata);
    if (self->refresh_location(false)) self->reapply_settings();
    sd_event_source_set_time(source, next_location_check_usec(sys::realtime_usec()));
    sd_event_source_set_enabled(source, SD_EVENT_ONESHOT);
    return 0;
}

void Daemon::start_location_timer() {
    sd_event_source* source = nullptr;
    const int r = sd_event_add_time(event_.get(), &source, CLOCK_REALTIME, next_location_check_usec(sys::realtime_usec()),
                                    1'000'000, on_location_timer, this);
    if (r < 0) throw Error(fmt::format("cannot add the location timer: {}", std::strerror(-r)));
    location_timer_.reset(source);
}

void Daemon::update_disturbance_reference() {
    disturbance_.set_reference(disturbance_reference(location_, compass_.calibration));
}

void Daemon::judge_field() {
    const CompassSample& sample = state_.sample;
    state_.disturbance_percent = kNaN;
    if (disturbance_.judging()) {
        const bool changed = disturbance_.observe(sys::monotonic_usec(), sample.field_strength_ut, sample.inclination_deg);
        state_.disturbance_percent = disturbance_.departure().strength_percent;
        if (changed && disturbance_.disturbed())
            log(LogLevel::Warning, "field disturbed: {}", disturbance_.detail());
        else if (changed)
            log(LogLevel::Notice, "field back to the expected (strength {:.1f} uT, inclination {:.1f} deg)",
                sample.field_strength_ut, sample.inclination_deg);
    }
    if (disturbance_.disturbed())
        set_state(SensorState::Disturbed, disturbance_.detail());
    else
        set_state(SensorState::Running, running_detail());
}

void Daemon::forget_field() {
    disturbance_.reset();
    state_.disturbance_percent = kNaN;
}

void Daemon::update_tilt_limits() {
    TiltLimits limits;
    limits.hold_usec = static_cast<std::uint64_t>(std::llround(config_.tilt_hold_sec * 1e6));
    // An uncalibrated accelerometer reads up to about 1.1 g at rest: its reference is learnt.
    if (compass_.accel_calibration.is_identity()) limits.reference_g.reset();
    tilt_.set_limits(limits);
}

// The accelerometer's part of a calibration belongs to the accelerometer family it was made
// with: another one's is refused (its readings then used uncalibrated), saying so.
void Daemon::apply_accel_calibration(const Calibration& cal) {
    accel_calibration_problem_.clear();
    AccelCalibration applied;
    if (cal.accel) {
        const std::optional<AccelModel> made_with = cal.accel->model;
        if (made_with && state_.accel_chip && !same_accel_family(*made_with, *state_.accel_chip)) {
            accel_calibration_problem_ = fmt::format(
                "the accelerometer calibration in {} was made with an {}, but the accelerometer found is an {}: its "
                "readings are used uncalibrated (run magcald calibrate)",
                config_.calibration_path, accel_name(*made_with), accel_name(*state_.accel_chip));
            log(LogLevel::Warning, "{}", accel_calibration_problem_);
        } else {
            applied = *cal.accel;
        }
    }
    compass_.accel_calibration = applied;
    // The monitor's window holds readings through the old calibration: it starts again.
    update_tilt_limits();
    seed_gyro_bias(cal);
}

// The gyroscope's bias `calibrate` recorded (the chip's axes) starts the filter, in the body
// frame the filter is fed (through the accelerometer calibration just applied and the mount);
// the rest detector refines it from there. Once the accelerometer is known (its family must be
// the bias's, as for the accelerometer's part); once per calibration applied, not per tick.
void Daemon::seed_gyro_bias(const Calibration& cal) {
    if (gyro_bias_seeded_ || !cal.gyro_bias || !state_.accel_chip) return;
    gyro_bias_seeded_ = true;
    const GyroBias& stored = *cal.gyro_bias;
    if (!same_accel_family(stored.model, *state_.accel_chip)) {
        log(LogLevel::Warning,
            "the gyroscope bias in {} was measured on an {}, but the accelerometer found is an {}: not used (the "
            "filter learns the bias at rest)",
            config_.calibration_path, accel_name(stored.model), accel_name(*state_.accel_chip));
        return;
    }
    const Eigen::Vector3d body = body_angular_rate(stored.bias_dps, compass_);
    filter_.set_gyro_bias_dps(body);
    log(LogLevel::Info,
        "gyroscope bias from the calibration: {:.3f} {:.3f} {:.3f} deg/s ({} axes, measured at {:.1f} C), {:.3f} "
        "{:.3f} {:.3f} deg/s in the body frame: the attitude filter starts from it",
        stored.bias_dps.x(), stored.bias_dps.y(), stored.bias_dps.z(), accel_name(stored.model), stored.temperature_c,
        body.x(), body.y(), body.z());
}

void Daemon::apply_calibration(const Calibration& cal) {
    const CompassSettings before = compass_;
    compass_.calibration = cal;
    gyro_bias_seeded_ = false;  // a calibration applied: its gyroscope bias (if any) goes into the filter
    apply_accel_calibration(cal);
    // The filter's attitude is in the frames the old calibration defined; at its low gain it
    // would take tens of seconds to follow the step (the field and the vertical move at once,
    // often past its rejection angles): it starts again, as after a chip reset.
    if (fusion_in_use() && body_frames_differ(before, compass_)) restart_filter("the calibration changed");
    // Identity is the raw field: no calibration, whoever wrote the file saying so.
    const bool calibrated = cal.method != CalibrationMethod::Identity;
    state_.calibrated = calibrated;
    state_.calibration_method = calibrated ? cal.method : CalibrationMethod::Identity;
    state_.calibration_time_usec = calibrated ? parse_utc_timestamp(cal.date).value_or(0) : 0;
    // 0 is what a file without the key reads as: not estimated, never "no error".
    const double expected_error = cal.quality.expected_heading_error_deg;
    state_.calibration_expected_error_deg = calibrated && expected_error > 0.0 ? expected_error : kNaN;
    update_disturbance_reference();
}

// Throws Error with the reason when the file cannot be used; the old calibration stays.
void Daemon::load_calibration_file(bool at_startup) {
    const std::string& path = config_.calibration_path;
    if (!file_exists(path)) {
        if (at_startup) {
            log(LogLevel::Notice, "no calibration file at {}: publishing the uncalibrated field", path);
            file_calibration_.reset();
            calibration_problem_.clear();
            apply_calibration(Calibration{});
            return;
        }
        throw Error(fmt::format("no calibration file at {}", path));
    }
    Calibration cal = io::load_calibration(path);
    file_calibration_ = cal;
    apply_file_calibration();
}

std::optional<ChipModel> Daemon::chip_in_use() const {
    if (sensor_ && sensor_->chip()) return sensor_->chip();
    return config_.chip;
}

// A calibration belongs to one chip: another one's (a board swapped, Chip=auto finding the
// other part) is refused and the field published uncalibrated, saying so in StateDetail.
void Daemon::apply_file_calibration() {
    calibration_problem_.clear();
    if (!file_calibration_) return;
    const Calibration& cal = *file_calibration_;
    const std::optional<ChipModel> chip = chip_in_use();
    if (chip && cal.chip != *chip) {
        calibration_problem_ = fmt::format(
            "the calibration in {} was made on a {}, but the chip found is a {}: publishing the uncalibrated field "
            "(the units agree, the sensor does not; run magcald calibrate)",
            config_.calibration_path, chip_name(cal.chip), chip_name(*chip));
        log(LogLevel::Warning, "{}", calibration_problem_);
        apply_calibration(Calibration{});
        return;
    }
    apply_calibration(cal);
    log(LogLevel::Info, "calibration from {} applied (method {}, made {}, chip {})", config_.calibration_path,
        method_name(cal.method), cal.date.empty() ? "at an unknown time" : cal.date, chip_name(cal.chip));
}

std::string Daemon::running_detail() const {
    // The filter's words only while it is in use: a board without a gyroscope is not a fault.
    static const std::string kNothing;
    const std::string& filter = fusion_in_use() ? state_.filter_detail : kNothing;
    std::string detail;
    for (const std::string* part :
         {&heading_problem_, &calibration_problem_, &accel_calibration_problem_, &filter, &location_.warning})
        if (!part->empty()) detail += (detail.empty() ? "" : "; ") + *part;
    return detail;
}

bool Daemon::tilt_in_use() const { return accel_ && accel_->enabled() && accel_absent_.empty(); }

void Daemon::update_tilt_state() {
    if (!tilt_in_use()) {
        state_.tilt_state = "none";
        state_.tilt_detail = accel_absent_.empty() ? "[Accelerometer] Chip=none: the heading assumes a level body"
                                                   : accel_absent_;
        return;
    }
    state_.tilt_state = tilt_trust_name(tilt_.trust());
    state_.tilt_detail = tilt_.detail();
}

// The sample from the magnetometer's counts and, with an accelerometer, the tilt it holds now.
void Daemon::compute(const RawSample& raw, std::uint64_t timestamp_usec) {
    state_.sample = compute_sample(raw, compass_, timestamp_usec);
    heading_problem_.clear();
    update_tilt_state();
    if (!tilt_in_use() || raw.saturated) return;
    const std::string why = apply_tilt(state_.sample, tilt_.gravity(), compass_.declination_deg);
    if (!why.empty())
        heading_problem_ = tilt_.trust() == TiltTrust::Unknown ? "no heading: " + tilt_.detail() : "no heading: " + why;
    else if (tilt_.trust() == TiltTrust::Holding)
        heading_problem_ = "the heading uses a held tilt: " + tilt_.detail();
    // Frames waiting for this sample's field: feed_filter applies the filter's view once they
    // went in (once a tick, not again here).
    if (pending_imu_.empty()) apply_fusion();
}

// The gyroscope's frames of this tick, turned into the body frame, wait for the magnetometer's
// sample of the same tick (feed_filter): the field then rides on the newest frame, the one
// closest to it in time.
void Daemon::take_frames(const AccelEvent& event) {
    if (event.fifo_emptied) {
        state_.fifo_overflows = accel_->fifo_overflows();
        log(LogLevel::Warning, "{}; the attitude filter starts again", event.fifo_problem);
        restart_filter(event.fifo_problem);
    }
    if (event.sample_period_s > 0) imu_period_s_ = event.sample_period_s;
    for (const chip::ImuFrame& frame : event.frames) {
        if (frame.accel_saturated || frame.gyro_saturated) {
            // Beyond the range the integration is no longer true: start again from the next frames.
            restart_filter(frame.gyro_saturated ? "the gyroscope over-ranged (turned faster than its Range)"
                                                : "the accelerometer over-ranged (shaken beyond its Range)");
            continue;
        }
        ImuSample sample;
        sample.gyro_dps = body_angular_rate(frame.gyro_dps, compass_);
        sample.specific_force_g = body_specific_force(frame.accel_g, compass_);
        pending_imu_.push_back(sample);
    }
    state_.gyro_temperature_c = accel_->temperature_c();
}

void Daemon::restart_filter(std::string why) {
    filter_.restart();
    pending_imu_.clear();
    filter_restart_why_ = std::move(why);
}

// The waiting frames through the filter, the field (when this tick read a valid one) on the
// newest. The field is left out while the disturbance check sees it depart from the expected
// one: at once for a departing sample, not only after DisturbanceHoldSec.
void Daemon::feed_filter(bool with_field) {
    if (!fusion_in_use() || pending_imu_.empty()) return;
    const bool field_ok = with_field && state_.sample.valid;
    const bool disturbed = disturbance_.disturbed() || disturbance_.departing();
    for (std::size_t i = 0; i < pending_imu_.size(); ++i) {
        ImuSample& sample = pending_imu_[i];
        if (field_ok && i + 1 == pending_imu_.size()) sample.field = state_.sample.field_ut;
        filter_.update(sample, imu_period_s_, disturbed);
    }
    pending_imu_.clear();
    apply_fusion();
    // StateDetail carries the filter's words (running_detail): this update's, published with
    // FilterDetail, not the previous sample's (judge_field ran before the frames went in).
    if (state_.state == SensorState::Running) set_state(SensorState::Running, running_detail());
}

std::string Daemon::filter_words() const {
    switch (filter_.state()) {
        case FilterState::Initialising:
            if (!filter_.bias_known())
                return "the attitude filter waits for the board to rest for 2 s: the gyroscope's bias is not known yet "
                       "(magcald calibrate measures and stores it); the heading is the accelerometer's meanwhile" +
                       (filter_restart_why_.empty() ? std::string() : " (it started again after " + filter_restart_why_ + ")");
            return filter_restart_why_.empty()
                       ? "the attitude filter is settling (start-up): the heading is the accelerometer's meanwhile"
                       : "the attitude filter is settling after " + filter_restart_why_ +
                             ": the heading is the accelerometer's meanwhile";
        case FilterState::Accelerating:
            return "the body accelerates: the accelerometer disagrees with the gyroscope's attitude and is ignored, "
                   "the gyroscope carries the tilt";
        case FilterState::MagneticallyDisturbed:
            return "the field departs from the expected one and is ignored: the gyroscope carries the heading";
        case FilterState::Running: break;
    }
    return {};
}

// The filter's view published; once it has settled its heading, pitch and roll are the sample's.
void Daemon::apply_fusion() {
    if (!fusion_in_use()) {
        state_.filter_state = "none";
        state_.filter_detail = accel_ && accel_->ready() ? "the accelerometer has no gyroscope (or [Gyroscope] Enabled=no)"
                                                         : "no gyroscope";
        state_.attitude = {kNaN, kNaN, kNaN, kNaN};
        state_.rate_of_turn_dps = kNaN;
        state_.gyro_bias_dps = Eigen::Vector3d::Constant(kNaN);
        state_.gyro_temperature_c = kNaN;
        return;
    }
    const Eigen::Quaterniond q = filter_.attitude();
    state_.filter_state = std::string(filter_state_word(filter_.state()));
    state_.filter_detail = filter_words();
    state_.attitude = {q.w(), q.x(), q.y(), q.z()};
    state_.rate_of_turn_dps = filter_.rate_of_turn_dps();
    state_.gyro_bias_dps = filter_.gyro_bias_dps();
    CompassSample& sample = state_.sample;
    if (filter_.state() == FilterState::Initialising || !sample.valid) return;
    // Past the pitch limit body x has too short a horizontal part for a heading, whichever
    // sensor gives the vertical: the tilt path's words (and NaN) stand.
    // (pitch_deg() and roll_deg() each work the angles out from the attitude: read once.)
    const double pitch_deg = filter_.pitch_deg();
    if (std::abs(pitch_deg) > kMaxTiltCompensatedPitchDeg) return;
    sample.heading_deg = filter_.heading_deg();
    sample.true_heading_deg = true_heading_degrees(sample.heading_deg, compass_.declination_deg);
    sample.pitch_deg = pitch_deg;
    sample.roll_deg = filter_.roll_deg();
    sample.tilt_compensated = true;
    heading_problem_.clear();  // the accelerometer's reasons for no heading no longer hold
}

void Daemon::reload_calibration() {
    load_calibration_file(false);
    reapply_settings();
}

void Daemon::set_calibration(const Calibration& given) {
    // The daemon is the one writer of its calibration file: it records the gain and chip its
    // readings are taken with, keeps the previous file as .bak, and keeps every figure the
    // caller measured (quality, date).
    // Only what a reading came with: a configured Chip= without one would record the default
    // gain (the HMC5883L's 1090) for whatever chip it names.
    if (!read_chip_)
        throw Error("no chip has been found yet, so the calibration cannot be recorded for one: wait until State "
                    "is running");
    Calibration cal = given;
    cal.gain_lsb_per_gauss = read_gain_lsb_per_gauss_;
    cal.chip = *read_chip_;
    if (cal.date.empty()) cal.date = format_utc_timestamp(sys::realtime_usec());
    // save_calibration reads the text back first (ParseError -> InvalidArgs): what is
    // written loads again after a restart.
    const io::WriteResult written = io::save_calibration(config_.calibration_path, cal, /*keep_backup=*/true,
                                                               "the magcald daemon (SetCalibration)");
    if (!written.warning.empty()) log(LogLevel::Warning, "{}", written.warning);
    file_calibration_ = cal;
    calibration_problem_.clear();
    apply_calibration(cal);
    log(LogLevel::Notice, "calibration set over D-Bus (method {}, made {}), written to {}", method_name(cal.method),
        cal.date, config_.calibration_path);
    reapply_settings();
}

void Daemon::reapply_settings() {
    // New settings apply at once: the last sample is shown through them, not the old ones.
    // Its counts keep the gain they were taken at.
    if (state_.sample.valid) compute(state_.sample.raw, state_.sample.timestamp_usec);
    publish();
}

void Daemon::publish() {
    if (object_) object_->publish(state_);
    if (sensor_proxy_) sensor_proxy_->publish(state_);
}

void Daemon::notify_status(bool force) {
    const std::uint64_t now = sys::monotonic_usec();
    if (!force && now - last_status_usec_ < kStatusIntervalUsec) return;
    last_status_usec_ = now;
    std::string status;
    if (state_.state == SensorState::Running && !std::isnan(state_.sample.heading_deg))
        status = fmt::format("running, heading {:.1f} deg ({})", state_.sample.heading_deg,
                             state_.calibrated ? method_name(state_.calibration_method) : "uncalibrated");
    else
        status = state_.state_detail.empty() ? std::string(state_name(state_.state))
                                             : fmt::format("{}: {}", state_name(state_.state), state_.state_detail);
    sd_notifyf(0, "STATUS=%s", status.c_str());
}

void Daemon::set_state(SensorState state, std::string detail) {
    const bool changed = state != state_.state || detail != state_.state_detail;
    state_.state = state;
    state_.state_detail = std::move(detail);
    if (changed) notify_status(true);
}

void Daemon::on_failure(const SensorEvent& event) {
    // The counts stay (RawField shows what was last read); the values are gone.
    state_.sample = CompassSample{.raw = state_.sample.raw, .timestamp_usec = state_.sample.timestamp_usec};
    forget_field();
    const std::string_view state = state_name(event.state);
    if (!event.same_problem)
        log(LogLevel::Warning, "sensor {}: {} (retrying with backoff, next in {} ms)", state, event.detail,
            event.retry_in_usec / 1000);
    else
        log(LogLevel::Debug, "sensor still {}: {} (attempt {}, next in {} ms)", state, event.detail,
            sensor_->failures(), event.retry_in_usec / 1000);
    set_state(event.state, event.detail);
    publish();
}

void Daemon::on_reading(const chip::Measurement& reading) {
    read_chip_ = sensor_->chip();
    read_gain_lsb_per_gauss_ = reading.gain_lsb_per_gauss;
    const RawSample raw{.counts = reading.raw, .saturated = reading.saturated,
                        .gain_lsb_per_gauss = reading.gain_lsb_per_gauss};
    compute(raw, sys::realtime_usec());
    if (reading.saturated) {
        forget_field();
        set_state(SensorState::Saturated,
                  fmt::format("an axis over-ranged (raw {} {} {}): the field is too strong for gain {} LSB/G",
                              reading.raw[0], reading.raw[1], reading.raw[2], raw.gain_lsb_per_gauss));
    } else {
        judge_field();
    }
    feed_filter(!reading.saturated);
    if (object_) object_->on_raw_sample(reading.raw);  // no object while reconnecting
    publish();
    notify_status(false);
}

void Daemon::on_set_up(const SensorEvent& event) {
    const ChipModel chip = *sensor_->chip();
    const bool changed = state_.chip != chip || state_.address != sensor_->address();
    if (event.failures_before > 0)
        log(LogLevel::Notice, "sensor on {} is back after {} failed attempts: {} at address {:#04x}", config_.device,
            event.failures_before, chip_name(chip), sensor_->address());
    else
        log(LogLevel::Info, "found a {} at address {:#04x} on {} (Chip={})", chip_name(chip), sensor_->address(),
            config_.device, describe_choice(config_.chip_choice()));
    if (changed && state_.chip)
        log(LogLevel::Notice, "the chip changed: now a {} at address {:#04x} (was a {} at {:#04x})", chip_name(chip),
            sensor_->address(), chip_name(*state_.chip), state_.address);
    state_.chip = chip;
    state_.address = sensor_->address();
    if (changed) {
        read_chip_.reset();  // until the new chip's first reading
        apply_file_calibration();
        publish();
    }
}

void Daemon::open_bypass() {
    std::string words = accel_->open_bypass();
    if (words == bypass_words_) return;
    if (!words.empty()) log(words.starts_with("cannot") ? LogLevel::Warning : LogLevel::Info, "{}", words);
    bypass_words_ = std::move(words);
}

void Daemon::on_accel_event(std::uint64_t now_usec, const AccelEvent& event) {
    if (event.set_up) {
        accel_absent_.clear();
        state_.accel_chip = accel_->model();
        state_.accel_address = accel_->address();
        log(LogLevel::Info, "accelerometer {} found at address {:#04x}: the heading is tilt-compensated{}",
            accel_name(*accel_->model()), accel_->address(),
            accel_->gyro_active() ? " and fused with its gyroscope" : "");
        apply_accel_calibration(compass_.calibration);
        restart_filter(filter_restart_why_.empty() ? "" : "the accelerometer was set up again");
    }
    if (!event.reinitialised.empty()) {
        log(LogLevel::Warning, "accelerometer read-back: {}; configured again", event.reinitialised);
        restart_filter("the inertial chip was found reset (" + event.reinitialised + ")");
    }
    take_frames(event);
    switch (event.kind) {
        case AccelEvent::Kind::Reading:
            if (event.reading->saturated) {
                const auto& raw = event.reading->raw;
                tilt_.observe_unusable(now_usec, fmt::format("the accelerometer over-ranged (raw {} {} {}: shaken "
                                                             "beyond its +-{} g range)",
                                                             raw[0], raw[1], raw[2], config_.accel_range_g));
            } else {
                tilt_.observe(now_usec, body_specific_force(event.reading->g, compass_));
            }
            break;
        case AccelEvent::Kind::Failed:
            if (!event.same_problem) log(LogLevel::Warning, "accelerometer: {} (retrying)", event.detail);
            tilt_.observe_unusable(now_usec, "the accelerometer failed: " + event.detail);
            restart_filter("the inertial chip failed: " + event.detail);
            break;
        case AccelEvent::Kind::Absent:
            if (!event.same_problem) log(LogLevel::Notice, "{}", event.detail);
            accel_absent_ = event.detail;
            state_.accel_chip.reset();
            state_.accel_address = 0;
            break;
        case AccelEvent::Kind::Waiting: break;
    }
}

void Daemon::tick_accelerometer(std::uint64_t now_usec) {
    if (!accel_->enabled()) return;
    on_accel_event(now_usec, accel_->tick(now_usec));
}

void Daemon::tick() {
    // The accelerometer first: the magnetometer's sample then takes the newest tilt.
    tick_accelerometer(sys::monotonic_usec());
    const SensorEvent event = sensor_->tick(sys::monotonic_usec());
    if (event.set_up) on_set_up(event);
    if (!event.reinitialised.empty()) {
        state_.reinitialisations = static_cast<std::uint64_t>(sensor_->reinitialisations());
        log(LogLevel::Warning, "configuration read-back: {}; the chip was configured again ({} times so far)",
            event.reinitialised, state_.reinitialisations);
        publish();
    }
    switch (event.kind) {
        case SensorEvent::Kind::Reading: on_reading(*event.reading); break;
        case SensorEvent::Kind::Failed: on_failure(event); break;
        case SensorEvent::Kind::Waiting: break;
    }
    feed_filter(false);  // no field this tick (or none valid): the gyroscope's frames still count
}

int Daemon::on_tick(sd_event_source* source, std::uint64_t usec, void* userdata) {
    auto* self = static_cast<Daemon*>(userdata);
    guard_event("a sample", [&] { self->tick(); });  // a failure skips this sample, never the next
    // Next tick one period after this one was due (no drift); skip ticks we fell behind on.
    const std::uint64_t period = period_usec(self->config_.sample_rate_hz);
    std::uint64_t next = usec + period;
    const std::uint64_t now = sys::monotonic_usec();
    if (next <= now) next = now + period;
    sd_event_source_set_time(source, next);
    sd_event_source_set_enabled(source, SD_EVENT_ONESHOT);
    return 0;
}

void Daemon::start_timer() {
    const std::uint64_t period = period_usec(config_.sample_rate_hz);
    sd_event_source* source = nullptr;
    // Accuracy a twentieth of the period: the default (250 ms) would bunch the samples.
    const int r = sd_event_add_time(event_.get(), &source, CLOCK_MONOTONIC, sys::monotonic_usec(),
                                    std::max<std::uint64_t>(period / 20, 100), on_tick, this);
    if (r < 0) throw Error(fmt::format("cannot add the sample timer: {}", std::strerror(-r)));
    timer_.reset(source);
    // Sampling comes before answering calls: a flood of D-Bus calls delays the replies, never
    // the samples (nor the watchdog, which the loop pings whatever it runs).
    sd_event_source_set_priority(source, SD_EVENT_PRIORITY_IMPORTANT);
}

void Daemon::start_nmea() {
    nmea_.reset();  // its sockets closed first: a new one may bind the same port
    if (!config_.nmea.enabled()) return;
    try {
        nmea_ = std::make_unique<NmeaOutput>(event_.get(), config_.nmea,
                                             [this] { return nmea_reading_of(state_, config_.declination_given); });
    } catch (const Error& e) {
        log(LogLevel::Error, "no NMEA output: {}", e.what());
    }
}

void Daemon::reload() {
    log(LogLevel::Info, "SIGHUP: reloading the configuration and the calibration");
    try {
        DaemonConfig fresh = load_config_with_overrides();
        if (fresh.accel_choice != config_.accel_choice) {
            log(LogLevel::Warning, "[Accelerometer] Chip and Address are fixed while running (restart to change them)");
            fresh.accel_choice = config_.accel_choice;
        }
        if (fresh.device != config_.device || fresh.address != config_.address || fresh.chip != config_.chip) {
            log(LogLevel::Warning, "Device, Address and Chip are fixed while running (restart to change them); "
                                   "keeping {} Chip={}",
                config_.device, describe_choice(config_.chip_choice()));
            fresh.device = config_.device;
            fresh.address = config_.address;
            fresh.chip = config_.chip;
        }
        const bool nmea_changed = fresh.nmea != config_.nmea;
        apply_config(fresh);
        if (object_) object_->set_signal_rate(config_.signal_rate_hz);
        if (nmea_changed) start_nmea();
        if (sensor_proxy_) sensor_proxy_->set_signal_rate(config_.signal_rate_hz);
        // Turned on or off, or on but refused before (another program had the name): again now.
        if (bus_ && config_.sensor_proxy != (sensor_proxy_ != nullptr)) start_sensor_proxy();
        sensor_->reconfigure(config_.measurement_settings());
        accel_->reconfigure(config_.accel_settings(), config_.gyro_settings());
    } catch (const Error& e) {
        log(LogLevel::Error, "new configuration rejected, keeping the old one: {}", e.what());
    }
    try {
        load_calibration_file(false);
    } catch (const Error& e) {
        log(LogLevel::Error, "calibration not reloaded, keeping the one in use: {}", e.what());
    }
    reapply_settings();
}

int Daemon::on_signal(sd_event_source* source, const signalfd_siginfo* info, void* userdata) {
    auto* self = static_cast<Daemon*>(userdata);
    if (info->ssi_signo == SIGHUP) return guard_event("SIGHUP reload", [&] { self->reload(); });
    log(LogLevel::Info, "{}: exiting", strsignal(static_cast<int>(info->ssi_signo)));
    sd_notify(0, "STOPPING=1");
    return sd_event_exit(sd_event_source_get_event(source), 0);
}

void Daemon::add_signal(int signal_number) {
    sd_event_source* source = nullptr;
    const int r = sd_event_add_signal(event_.get(), &source, signal_number | SD_EVENT_SIGNAL_PROCMASK, on_signal, this);
    if (r < 0) throw Error(fmt::format("cannot handle signal {}: {}", signal_number, std::strerror(-r)));
    signal_sources_.emplace_back(source);
}

void Daemon::connect_bus() {
    BusPtr bus = service::connect_bus(bus_address_, BusOptions{.accept_fds = false});
    int r = sd_bus_attach_event(bus.get(), event_.get(), SD_EVENT_PRIORITY_NORMAL);
    if (r < 0) throw Error(fmt::format("cannot attach the bus to the event loop: {}", std::strerror(-r)));
    // A lost connection (dbus-daemon restarted) is a reconnect, not an exit: sd-bus delivers
    // a local Disconnected signal instead of leaving the loop.
    sd_bus_slot* slot = nullptr;
    r = sd_bus_match_signal(bus.get(), &slot, "org.freedesktop.DBus.Local", "/org/freedesktop/DBus/Local",
                            "org.freedesktop.DBus.Local", "Disconnected", on_disconnected, this);
    if (r < 0) throw Error(fmt::format("cannot watch the bus connection: {}", std::strerror(-r)));
    SlotPtr disconnect_slot(slot);
    auto object = std::make_unique<DbusObject>(bus.get(), event_.get(), *this, state_, config_.signal_rate_hz,
                                               privileged_group_id());
    r = sd_bus_request_name(bus.get(), kBusName, 0);
    if (r < 0)
        throw Error(fmt::format("cannot own {} on the {} bus: {} (another magcald running, or a bus policy that "
                                "does not let this user own the name?)",
                                kBusName, options_.bus, std::strerror(-r)),
                    -r);
    bus_ = std::move(bus);
    disconnect_slot_ = std::move(disconnect_slot);
    object_ = std::move(object);
    start_sensor_proxy();
}

void Daemon::start_sensor_proxy() {
    sensor_proxy_.reset();
    if (config_.sensor_proxy) sensor_proxy_ = SensorProxy::start(bus_.get(), event_.get(), state_, config_.signal_rate_hz);
}

int Daemon::on_disconnected(sd_bus_message*, void* userdata, sd_bus_error*) {
    auto* self = static_cast<Daemon*>(userdata);
    return guard_event("handling the lost bus", [&] {
        log(LogLevel::Warning, "lost the connection to the {}: reconnecting (sampling goes on)",
            describe_bus(self->options_.bus));
        // The bus is torn down outside its own callback.
        self->reconnect_delay_usec_ = kFirstReconnectUsec;
        self->schedule_reconnect(0);
    });
}

void Daemon::schedule_reconnect(std::uint64_t delay_usec) {
    sd_event_source* source = nullptr;
    const int r = sd_event_add_time_relative(event_.get(), &source, CLOCK_MONOTONIC, delay_usec, 1000,
                                             on_reconnect_timer, this);
    if (r < 0) {
        log(LogLevel::Error, "cannot schedule the reconnect: {}; exiting", std::strerror(-r));
        sd_event_exit(event_.get(), 1);
        return;
    }
    reconnect_timer_.reset(source);
}

int Daemon::on_reconnect_timer(sd_event_source*, std::uint64_t, void* userdata) {
    auto* self = static_cast<Daemon*>(userdata);
    return guard_event("reconnecting to the bus", [&] {
        if (self->try_reconnect()) return;
        self->reconnect_delay_usec_ = std::min(kMaxReconnectUsec, self->reconnect_delay_usec_ * 2);
        self->schedule_reconnect(self->reconnect_delay_usec_);
    });
}

// True when connected again (or when it is pointless to go on: then the loop exits).
bool Daemon::try_reconnect() {
    object_.reset();  // its pending ReadRaw callers were on the old connection
    sensor_proxy_.reset();
    disconnect_slot_.reset();
    bus_.reset();
    // A restarted bus has a new guid: one fixed in the address would refuse it.
    bus_address_ = without_guid(bus_address_);
    try {
        connect_bus();
    } catch (const Error& e) {
        if (e.error_number() == EEXIST) {
            log(LogLevel::Error, "{}; another daemon has taken over: exiting", e.what());
            sd_event_exit(event_.get(), 1);
            return true;
        }
        log(LogLevel::Debug, "reconnect failed, next in {} ms: {}", reconnect_delay_usec_ * 2 / 1000, e.what());
        return false;
    }
    log(LogLevel::Notice, "reconnected to the {} and serving {} again", describe_bus(options_.bus), kBusName);
    publish();
    return true;
}

void Daemon::run() {
    set_log_level(options_.verbose ? LogLevel::Debug : LogLevel::Info);
    // Outside systemd stderr may be a pipe whose reader went away: a failed log line must
    // not kill the compass.
    if (std::signal(SIGPIPE, SIG_IGN) == SIG_ERR) log(LogLevel::Warning, "cannot ignore SIGPIPE: {}", std::strerror(errno));
    apply_config(load_config_with_overrides());
    bus_address_ = options_.bus;
    state_.device = config_.device;
    const chip::DeviceOpener opener = [device = config_.device](std::uint8_t address) {
        return io::open_i2c_device(device, address);
    };
    sensor_.emplace(opener, config_.chip_choice(), config_.measurement_settings());
    accel_.emplace(opener, config_.accel_choice, config_.accel_settings(), config_.gyro_settings());
    pending_imu_.reserve(chip::kMaxFifoFrames * kMaxFifoBatchesPerTick);
    sensor_->set_before_set_up([this] { open_bypass(); });
    update_tilt_state();
    try {
        load_calibration_file(true);
    } catch (const Error& e) {
        // A broken file must not keep the compass off the bus: run uncalibrated and say so.
        log(LogLevel::Error, "calibration not applied, publishing the uncalibrated field: {}", e.what());
        apply_calibration(Calibration{});
    }

    sd_event* raw_event = nullptr;
    if (int r = sd_event_new(&raw_event); r < 0) throw Error(fmt::format("sd_event_new: {}", std::strerror(-r)));
    event_.reset(raw_event);
    for (int signal_number : {SIGTERM, SIGINT, SIGHUP}) add_signal(signal_number);
    sd_event_set_watchdog(event_.get(), 1);  // WATCHDOG=1 from the loop when WatchdogSec= is set
    connect_bus();
    start_timer();
    start_nmea();
    start_location_timer();

    log(LogLevel::Info, "serving {} on the {} bus: {} Chip={}, {} Hz", kBusName, options_.bus, config_.device,
        describe_choice(config_.chip_choice()), config_.sample_rate_hz);
    sd_notify(0, "READY=1\nSTATUS=starting");
    const int r = sd_event_loop(event_.get());
    if (r < 0) throw Error(fmt::format("the event loop failed: {}", std::strerror(-r)));
    if (r != 0) throw Error(fmt::format("stopped: the name {} is owned by another process", kBusName));
}

}  // namespace

void run_daemon(const RunOptions& options) {
    Daemon daemon(options);
    daemon.run();
}

}  // namespace magcald::service
