#include "magcald/service/sensor_supervisor.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>

namespace magcald::service {
namespace {

// A device that is absent (no node, no adapter, nothing acknowledging the address) is
// no-device; anything else that fails is device-error.
SensorState state_for_errno(int error_number) {
    switch (error_number) {
        case ENOENT: case ENODEV: case ENXIO: case EREMOTEIO: return SensorState::NoDevice;
        default: return SensorState::DeviceError;
    }
}

std::uint64_t usec_of(std::chrono::microseconds d) { return static_cast<std::uint64_t>(std::max<long long>(0, d.count())); }

}  // namespace

std::uint64_t backoff_usec(int failures) {
    return std::min(kMaxBackoffUsec, kFirstBackoffUsec << std::clamp(failures - 1, 0, 16));
}

SensorSupervisor::SensorSupervisor(chip::DeviceOpener open_device, chip::ChipChoice choice,
                                   chip::MeasurementSettings settings)
    : open_device_(std::move(open_device)), choice_(choice), settings_(settings) {}

void SensorSupervisor::reconfigure(const chip::MeasurementSettings& settings) {
    if (settings == settings_) return;
    settings_ = settings;
    // Found and set up again on the next tick, through the same path (and the same failure
    // handling) as at start-up.
    sensor_.reset();
}

SensorEvent SensorSupervisor::tick(std::uint64_t now_usec) {
    if (!sensor_) {
        if (now_usec < retry_at_usec_) return {};
        return set_up(now_usec);
    }
    if (now_usec < first_data_at_usec_) return {};  // the first data set is not there yet
    return collect(now_usec);
}

SensorEvent SensorSupervisor::guarded(std::uint64_t now_usec, const std::function<SensorEvent()>& step) {
    try {
        return step();
    } catch (const i2c::BusError& e) {
        return fail(now_usec, state_for_errno(e.error_number()), e.what());
    } catch (const Error& e) {
        return fail(now_usec, SensorState::DeviceError, e.what());
    }
}

SensorEvent SensorSupervisor::set_up(std::uint64_t now_usec) {
    if (before_set_up_) before_set_up_();
    return guarded(now_usec, [&] {
        chip::Sensor sensor = chip::Sensor::find(open_device_, choice_);
        found_chip_ = sensor.model();
        found_address_ = sensor.address();
        schedule_ = sensor.chip().configure(settings_);
        sensor_ = std::move(sensor);
        first_data_at_usec_ = now_usec + usec_of(schedule_.first_data);
        last_data_usec_ = first_data_at_usec_;
        since_check_ = 0;
        SensorEvent event;
        event.set_up = true;
        event.failures_before = failures_;
        failures_ = 0;
        last_problem_.clear();
        return event;
    });
}

// A chip that has had nothing new for this long has stopped (reset, stalled, DRDY stuck).
std::uint64_t SensorSupervisor::stall_limit_usec() const { return 4 * usec_of(schedule_.period) + 250'000; }

// Reads the configuration registers back; when they changed (a brown-out or a glitch reset
// the chip), configures it again, counted, and waits for its first data set as after any
// configure (PX4's check_conf). True when it did.
bool SensorSupervisor::reinitialise_if_changed(std::uint64_t now_usec, SensorEvent& event) {
    since_check_ = 0;
    std::string mismatch = sensor_->chip().check_configuration();
    if (mismatch.empty()) return false;
    ++reinitialisations_;
    schedule_ = sensor_->chip().configure(settings_);
    first_data_at_usec_ = now_usec + usec_of(schedule_.first_data);
    last_data_usec_ = first_data_at_usec_;
    event.reinitialised = std::move(mismatch);
    return true;
}

SensorEvent SensorSupervisor::collect(std::uint64_t now_usec) {
    return guarded(now_usec, [&] {
        SensorEvent event;
        if (since_check_ >= kConfigurationCheckInterval && reinitialise_if_changed(now_usec, event)) return event;
        std::optional<chip::Measurement> measurement = sensor_->chip().collect();
        if (!measurement) {
            if (now_usec <= last_data_usec_ + stall_limit_usec()) return event;  // Waiting: nothing new yet
            // Stopped: a chip reset to standby looks like this; the read-back tells.
            if (reinitialise_if_changed(now_usec, event)) return event;
            throw Error(fmt::format("the {} on {} has had no new data set for {} ms (data ready never set; {})",
                                    chip_name(sensor_->model()), sensor_->description(),
                                    (now_usec - last_data_usec_) / 1000, sensor_->chip().describe_settings()));
        }
        ++since_check_;
        last_data_usec_ = now_usec;
        event.kind = SensorEvent::Kind::Reading;
        event.reading = std::move(measurement);
        return event;
    });
}

SensorEvent SensorSupervisor::fail(std::uint64_t now_usec, SensorState state, std::string what) {
    sensor_.reset();  // found again on the next attempt: the chip may have changed
    ++failures_;
    SensorEvent event;
    event.kind = SensorEvent::Kind::Failed;
    event.state = state;
    event.retry_in_usec = backoff_usec(failures_);
    event.same_problem = what == last_problem_;
    retry_at_usec_ = now_usec + event.retry_in_usec;
    last_problem_ = what;
    event.detail = std::move(what);
    return event;
}

}  // namespace magcald::service
