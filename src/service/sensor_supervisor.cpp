#include "magcald/service/sensor_supervisor.hpp"

#include "magcald/core/error.hpp"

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

// A vanished node needs a new open; a chip that does not answer is retried on the same fd.
bool needs_reopen(int error_number) {
    return error_number == ENOENT || error_number == ENODEV || error_number == EBADF;
}

}  // namespace

std::uint64_t backoff_usec(int failures) {
    return std::min(kMaxBackoffUsec, kFirstBackoffUsec << std::clamp(failures - 1, 0, 16));
}

SensorSupervisor::SensorSupervisor(DeviceOpener open_device, chip::Hmc5883l::Settings settings,
                                   chip::Hmc5883l::Sleeper sleeper)
    : open_device_(std::move(open_device)), settings_(settings), sleeper_(std::move(sleeper)) {}

void SensorSupervisor::reconfigure(const chip::Hmc5883l::Settings& settings) {
    if (settings == settings_) return;
    settings_ = settings;
    // Set the chip up again on the next tick, on the same open device: probe and configure
    // go through the same path (and the same failure handling) as at start-up.
    if (sensor_) {
        device_ = chip::Sensor::into_device(std::move(*sensor_));
        sensor_.reset();
    }
}

SensorEvent SensorSupervisor::tick(std::uint64_t now_usec) {
    if (!sensor_) {
        if (now_usec < retry_at_usec_) return {};
        SensorEvent event = set_up(now_usec);
        if (event.kind == SensorEvent::Kind::Failed) return event;
        SensorEvent reading = read(now_usec);
        reading.set_up = reading.kind == SensorEvent::Kind::Reading;
        reading.failures_before = event.failures_before;
        return reading;
    }
    return read(now_usec);
}

SensorEvent SensorSupervisor::set_up(std::uint64_t now_usec) {
    try {
        if (!device_) device_ = open_device_();
        std::string why_not;
        std::optional<chip::Sensor> probed = chip::Sensor::probe(device_, &why_not, sleeper_);
        if (!probed) return fail(now_usec, SensorState::DeviceError, why_not, 0);
        probed->driver().configure(settings_);
        sensor_ = std::move(probed);
    } catch (const i2c::BusError& e) {
        return fail(now_usec, state_for_errno(e.error_number()), e.what(), e.error_number());
    } catch (const Error& e) {
        return fail(now_usec, SensorState::DeviceError, e.what(), 0);
    }
    SensorEvent event;
    event.failures_before = failures_;
    failures_ = 0;
    last_problem_.clear();
    return event;
}

SensorEvent SensorSupervisor::read(std::uint64_t now_usec) {
    try {
        SensorEvent event;
        event.kind = SensorEvent::Kind::Reading;
        event.reading = sensor_->driver().read();
        return event;
    } catch (const i2c::BusError& e) {
        return fail(now_usec, state_for_errno(e.error_number()), e.what(), e.error_number());
    } catch (const Error& e) {
        return fail(now_usec, SensorState::DeviceError, e.what(), 0);
    }
}

SensorEvent SensorSupervisor::fail(std::uint64_t now_usec, SensorState state, std::string what, int error_number) {
    // The sensor (and with it the device) is dropped unless the same node can recover: then
    // the device is kept and only the chip is probed and configured again.
    if (sensor_) {
        if (!needs_reopen(error_number)) device_ = chip::Sensor::into_device(std::move(*sensor_));
        sensor_.reset();
    } else if (needs_reopen(error_number)) {
        device_.reset();
    }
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
