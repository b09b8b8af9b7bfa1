#include "magcald/service/daemon.hpp"

#include "magcald/chip/hmc5883l.hpp"
#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/device_opener.hpp"
#include "magcald/service/bus_connection.hpp"
#include "magcald/service/compass.hpp"
#include "magcald/service/config.hpp"
#include "magcald/service/dbus_object.hpp"
#include "magcald/service/log.hpp"
#include "magcald/service/sd_handles.hpp"

#include <fmt/core.h>
#include <signal.h>
#include <sys/stat.h>
#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <memory>

namespace magcald::service {
namespace {

using chip::Hmc5883l;

constexpr std::uint64_t kFirstBackoffUsec = 100'000;
constexpr std::uint64_t kMaxBackoffUsec = 3'000'000;
constexpr std::uint64_t kStatusIntervalUsec = 1'000'000;

std::uint64_t now_usec(clockid_t clock) {
    timespec ts{};
    ::clock_gettime(clock, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

bool file_exists(const std::string& path) {
    struct stat info {};
    return ::stat(path.c_str(), &info) == 0;
}

// The chip's settings for a config: continuous mode at the slowest output rate that is at
// least the sample rate, so every timer tick finds a fresh data set.
Hmc5883l::Settings chip_settings(const DaemonConfig& config) {
    Hmc5883l::Settings settings;
    settings.mode = Hmc5883l::Mode::Continuous;
    settings.gain_code = gain_code_for(config.gain_lsb_per_gauss);
    settings.averaging = config.averaging == 1   ? Hmc5883l::Averaging::X1
                         : config.averaging == 2 ? Hmc5883l::Averaging::X2
                         : config.averaging == 4 ? Hmc5883l::Averaging::X4
                                                 : Hmc5883l::Averaging::X8;
    settings.rate = Hmc5883l::OutputRate::Hz75;
    for (auto rate : {Hmc5883l::OutputRate::Hz0_75, Hmc5883l::OutputRate::Hz1_5, Hmc5883l::OutputRate::Hz3,
                      Hmc5883l::OutputRate::Hz7_5, Hmc5883l::OutputRate::Hz15, Hmc5883l::OutputRate::Hz30}) {
        if (Hmc5883l::rate_hz(rate) >= config.sample_rate_hz) {
            settings.rate = rate;
            break;
        }
    }
    return settings;
}

// A device that is absent (no node, no adapter, nothing acknowledging the address) is
// no-device; anything else that fails is device-error.
const char* state_for_errno(int error_number) {
    switch (error_number) {
        case ENOENT: case ENODEV: case ENXIO: case EREMOTEIO: return "no-device";
        default: return "device-error";
    }
}

bool needs_reopen(int error_number) {
    return error_number == ENOENT || error_number == ENODEV || error_number == EBADF;
}

class Daemon final : public CalibrationSink {
public:
    explicit Daemon(const RunOptions& options) : options_(options) {}

    void run();

    void set_calibration(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset_ut,
                         const std::string& method) override;
    void reload_calibration() override;

private:
    DaemonConfig load_config_with_overrides() const;
    void load_calibration_file(bool at_startup);
    void apply_calibration(const Calibration& cal, bool calibrated);
    void connect_bus();
    void add_signal(int signal_number);
    void start_timer();
    void publish();           // the state as it is
    void reapply_settings();  // the last sample again through new settings, then publish
    void notify_status(bool force);
    void set_state(const std::string& state, const std::string& detail);

    static int on_tick(sd_event_source* source, std::uint64_t usec, void* userdata);
    static int on_signal(sd_event_source* source, const signalfd_siginfo* info, void* userdata);
    void tick();
    bool ensure_chip();
    void read_sample();
    void device_failed(const std::string& what, int error_number, const char* state);
    void reload();

    RunOptions options_;
    DaemonConfig config_;
    CompassSettings compass_;
    PublishedState state_;

    EventPtr event_;
    BusPtr bus_;
    std::unique_ptr<DbusObject> object_;
    EventSourcePtr timer_;
    std::vector<EventSourcePtr> signal_sources_;

    std::unique_ptr<i2c::Device> device_;
    std::optional<Hmc5883l> chip_;  // set up and configured; points into device_
    int failures_ = 0;              // consecutive failed setups or reads
    std::uint64_t retry_at_usec_ = 0;
    std::uint64_t last_status_usec_ = 0;
    std::string last_logged_problem_;
};

DaemonConfig Daemon::load_config_with_overrides() const {
    const bool explicit_path = !options_.config_path.empty();
    DaemonConfig config = load_config(explicit_path ? options_.config_path : default_config_path(), !explicit_path);
    if (options_.device) config.device = *options_.device;
    return config;
}

void Daemon::apply_calibration(const Calibration& cal, bool calibrated) {
    compass_.calibration = cal;
    state_.calibrated = calibrated;
    state_.calibration_method = calibrated ? cal.method : "identity";
    state_.calibration_time_usec = calibrated ? parse_utc_timestamp(cal.date).value_or(0) : 0;
}

// Throws Error with the reason when the file cannot be used; the old calibration stays.
void Daemon::load_calibration_file(bool at_startup) {
    const std::string& path = config_.calibration_path;
    if (!file_exists(path)) {
        if (at_startup) {
            log(LogLevel::Notice, "no calibration file at {}: publishing the uncalibrated field", path);
            apply_calibration(Calibration{}, false);
            return;
        }
        throw Error(fmt::format("no calibration file at {}", path));
    }
    Calibration cal = io::load_calibration(path);
    if (cal.chip != config_.chip)
        throw Error(fmt::format("{} is a calibration for a {}, but the daemon drives a {}", path, cal.chip,
                                config_.chip));
    apply_calibration(cal, true);
    log(LogLevel::Info, "calibration from {} applied (method {}, made {})", path, cal.method,
        cal.date.empty() ? "at an unknown time" : cal.date);
}

void Daemon::reload_calibration() {
    load_calibration_file(false);
    reapply_settings();
}

void Daemon::set_calibration(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset_ut,
                             const std::string& method) {
    validate_calibration_values(matrix, offset_ut);  // ParseError -> InvalidArgs
    Calibration cal;
    cal.method = method;
    cal.matrix = matrix;
    cal.offset_ut = offset_ut;
    cal.gain_lsb_per_gauss = config_.gain_lsb_per_gauss;
    cal.chip = config_.chip;
    cal.date = format_utc_timestamp(now_usec(CLOCK_REALTIME));
    // save_calibration reads the text back first (ParseError -> InvalidArgs): what is
    // written loads again after a restart.
    io::save_calibration(config_.calibration_path, cal, /*keep_backup=*/true);
    apply_calibration(cal, true);
    log(LogLevel::Notice, "calibration set over D-Bus (method {}), written to {}", method, config_.calibration_path);
    reapply_settings();
}

void Daemon::reapply_settings() {
    // New settings apply at once: the last sample is shown through them, not the old ones.
    if (state_.sample.valid)
        state_.sample = compute_sample(state_.sample.raw, false, compass_, state_.sample.timestamp_usec);
    publish();
}

void Daemon::publish() {
    state_.declination_deg = config_.declination_deg;
    state_.sample_rate_hz = config_.sample_rate_hz;
    if (object_) object_->publish(state_);
}

void Daemon::notify_status(bool force) {
    const std::uint64_t now = now_usec(CLOCK_MONOTONIC);
    if (!force && now - last_status_usec_ < kStatusIntervalUsec) return;
    last_status_usec_ = now;
    std::string status;
    if (state_.state == "running" && !std::isnan(state_.sample.heading_deg))
        status = fmt::format("running, heading {:.1f} deg ({})", state_.sample.heading_deg,
                             state_.calibrated ? state_.calibration_method : "uncalibrated");
    else
        status = state_.state_detail.empty() ? state_.state : state_.state + ": " + state_.state_detail;
    sd_notifyf(0, "STATUS=%s", status.c_str());
}

void Daemon::set_state(const std::string& state, const std::string& detail) {
    const bool changed = state != state_.state || detail != state_.state_detail;
    state_.state = state;
    state_.state_detail = detail;
    if (changed) notify_status(true);
}

void Daemon::device_failed(const std::string& what, int error_number, const char* state) {
    chip_.reset();
    ++failures_;
    // A vanished node needs a new open; a chip that does not answer is retried on the same fd.
    if (needs_reopen(error_number)) device_.reset();
    const std::uint64_t backoff = std::min(kMaxBackoffUsec, kFirstBackoffUsec << std::min(failures_ - 1, 16));
    retry_at_usec_ = now_usec(CLOCK_MONOTONIC) + backoff;
    state_.sample = CompassSample{.raw = state_.sample.raw, .timestamp_usec = state_.sample.timestamp_usec};
    set_state(state, what);
    if (what != last_logged_problem_) {
        log(LogLevel::Warning, "sensor {}: {} (retrying with backoff, next in {} ms)", state, what, backoff / 1000);
        last_logged_problem_ = what;
    } else {
        log(LogLevel::Debug, "sensor still {}: {} (attempt {}, next in {} ms)", state, what, failures_,
            backoff / 1000);
    }
    publish();
}

bool Daemon::ensure_chip() {
    if (chip_) return true;
    if (now_usec(CLOCK_MONOTONIC) < retry_at_usec_) return false;
    try {
        if (!device_) device_ = open_i2c_device(config_.device, config_.address);
        auto probed = Hmc5883l::probe(*device_);
        if (!probed) {
            device_failed(Hmc5883l::probe_error(*device_), 0, "device-error");
            return false;
        }
        probed->configure(chip_settings(config_));
        chip_ = std::move(probed);
    } catch (const i2c::BusError& e) {
        device_failed(e.what(), e.error_number(), state_for_errno(e.error_number()));
        return false;
    } catch (const Error& e) {
        device_failed(e.what(), 0, "device-error");
        return false;
    }
    if (failures_ > 0) log(LogLevel::Notice, "sensor on {} is back after {} failed attempts", config_.device, failures_);
    else log(LogLevel::Info, "sensor {} on {} address {:#04x} set up", config_.chip, config_.device, config_.address);
    failures_ = 0;
    last_logged_problem_.clear();
    return true;
}

void Daemon::read_sample() {
    Hmc5883l::Reading reading;
    try {
        reading = chip_->read();
    } catch (const i2c::BusError& e) {
        device_failed(e.what(), e.error_number(), state_for_errno(e.error_number()));
        return;
    } catch (const Error& e) {
        device_failed(e.what(), 0, "device-error");
        return;
    }
    state_.sample = compute_sample(reading.raw, reading.saturated, compass_, now_usec(CLOCK_REALTIME));
    if (reading.saturated)
        set_state("saturated", fmt::format("an axis read -4096 (raw {} {} {}): the field is too strong for gain {}",
                                           reading.raw[0], reading.raw[1], reading.raw[2],
                                           config_.gain_lsb_per_gauss));
    else
        set_state("running", "");
    object_->on_raw_sample(reading.raw);
    publish();
    notify_status(false);
}

void Daemon::tick() {
    if (ensure_chip()) read_sample();
}

int Daemon::on_tick(sd_event_source* source, std::uint64_t usec, void* userdata) {
    auto* self = static_cast<Daemon*>(userdata);
    self->tick();
    // Next tick one period after this one was due (no drift); skip ticks we fell behind on.
    const auto period = static_cast<std::uint64_t>(1e6 / self->config_.sample_rate_hz);
    std::uint64_t next = usec + period;
    const std::uint64_t now = now_usec(CLOCK_MONOTONIC);
    if (next <= now) next = now + period;
    sd_event_source_set_time(source, next);
    sd_event_source_set_enabled(source, SD_EVENT_ONESHOT);
    return 0;
}

void Daemon::start_timer() {
    const auto period = static_cast<std::uint64_t>(1e6 / config_.sample_rate_hz);
    sd_event_source* source = nullptr;
    // Accuracy a twentieth of the period: the default (250 ms) would bunch the samples.
    const int r = sd_event_add_time(event_.get(), &source, CLOCK_MONOTONIC, now_usec(CLOCK_MONOTONIC),
                                    std::max<std::uint64_t>(period / 20, 100), on_tick, this);
    if (r < 0) throw Error(fmt::format("cannot add the sample timer: {}", std::strerror(-r)));
    timer_.reset(source);
}

void Daemon::reload() {
    log(LogLevel::Info, "SIGHUP: reloading the configuration and the calibration");
    try {
        DaemonConfig fresh = load_config_with_overrides();
        if (fresh.device != config_.device || fresh.address != config_.address || fresh.chip != config_.chip) {
            log(LogLevel::Warning, "Device, Address and Chip are fixed while running (restart to change them); "
                                   "keeping {} address {:#04x} {}", config_.device, config_.address, config_.chip);
            fresh.device = config_.device;
            fresh.address = config_.address;
            fresh.chip = config_.chip;
        }
        const bool chip_changed = !(chip_settings(fresh) == chip_settings(config_));
        config_ = fresh;
        compass_.mount = config_.mount_matrix();
        compass_.gain_lsb_per_gauss = config_.gain_lsb_per_gauss;
        compass_.declination_deg = config_.declination_deg;
        object_->set_signal_rate(config_.signal_rate_hz);
        if (chip_changed) chip_.reset();  // set up again with the new settings on the next tick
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
    if (info->ssi_signo == SIGHUP) {
        self->reload();
        return 0;
    }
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
    bus_ = service::connect_bus(options_.bus);
    int r = 0;
    r = sd_bus_attach_event(bus_.get(), event_.get(), SD_EVENT_PRIORITY_NORMAL);
    if (r >= 0) r = sd_bus_set_exit_on_disconnect(bus_.get(), 1);
    if (r < 0) throw Error(fmt::format("cannot attach the bus to the event loop: {}", std::strerror(-r)));

    object_ = std::make_unique<DbusObject>(bus_.get(), event_.get(), *this, state_, config_.signal_rate_hz,
                                           privileged_group_id());
    r = sd_bus_request_name(bus_.get(), kBusName, 0);
    if (r < 0)
        throw Error(fmt::format("cannot own {} on the {} bus: {} (another magcald running, or a bus policy that "
                                "does not let this user own the name?)",
                                kBusName, options_.bus, std::strerror(-r)));
}

void Daemon::run() {
    set_log_level(options_.verbose ? LogLevel::Debug : LogLevel::Info);
    config_ = load_config_with_overrides();
    compass_.mount = config_.mount_matrix();
    compass_.gain_lsb_per_gauss = config_.gain_lsb_per_gauss;
    compass_.declination_deg = config_.declination_deg;
    state_.chip = config_.chip;
    state_.device = config_.device;
    state_.address = config_.address;
    state_.declination_deg = config_.declination_deg;
    state_.sample_rate_hz = config_.sample_rate_hz;
    try {
        load_calibration_file(true);
    } catch (const Error& e) {
        // A broken file must not keep the compass off the bus: run uncalibrated and say so.
        log(LogLevel::Error, "calibration not applied, publishing the uncalibrated field: {}", e.what());
        apply_calibration(Calibration{}, false);
    }

    sd_event* raw_event = nullptr;
    if (int r = sd_event_new(&raw_event); r < 0) throw Error(fmt::format("sd_event_new: {}", std::strerror(-r)));
    event_.reset(raw_event);
    for (int signal_number : {SIGTERM, SIGINT, SIGHUP}) add_signal(signal_number);
    sd_event_set_watchdog(event_.get(), 1);  // WATCHDOG=1 from the loop when WatchdogSec= is set
    connect_bus();
    start_timer();

    log(LogLevel::Info, "serving {} on the {} bus: {} address {:#04x}, {} Hz", kBusName, options_.bus,
        config_.device, config_.address, config_.sample_rate_hz);
    sd_notify(0, "READY=1\nSTATUS=starting");
    const int r = sd_event_loop(event_.get());
    if (r < 0) throw Error(fmt::format("the event loop failed: {}", std::strerror(-r)));
    if (r != 0) throw Error(fmt::format("lost the connection to the {} bus", options_.bus));
}

}  // namespace

void run_daemon(const RunOptions& options) {
    Daemon daemon(options);
    daemon.run();
}

}  // namespace magcald::service
