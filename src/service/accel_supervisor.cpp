#include "magcald/service/accel_supervisor.hpp"

#include "magcald/core/error.hpp"
#include "magcald/service/sensor_supervisor.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace magcald::service {
namespace {

std::uint64_t usec_of(std::chrono::microseconds d) { return static_cast<std::uint64_t>(std::max<long long>(0, d.count())); }

}  // namespace

AccelSupervisor::AccelSupervisor(chip::DeviceOpener open_device, chip::AccelChoice choice, chip::AccelSettings settings)
    : open_device_(std::move(open_device)), choice_(choice), settings_(settings) {}

void AccelSupervisor::reconfigure(const chip::AccelSettings& settings) {
    if (settings == settings_) return;
    settings_ = settings;
    sensor_.reset();
    retry_at_usec_ = 0;
}

AccelEvent AccelSupervisor::tick(std::uint64_t now_usec) {
    if (!enabled()) return {};
    if (!sensor_) {
        if (now_usec < retry_at_usec_) return {};
        return set_up(now_usec);
    }
    if (now_usec < first_data_at_usec_) return {};
    return collect(now_usec);
}

AccelEvent AccelSupervisor::set_up(std::uint64_t now_usec) {
    chip::AccelSearch search;
    try {
        std::optional<chip::AccelSensor> sensor = chip::AccelSensor::find(open_device_, choice_, &search);
        if (sensor) {
            const chip::Schedule schedule = sensor->chip().configure(settings_);
            found_model_ = sensor->model();
            found_address_ = sensor->address();
            sensor_ = std::move(sensor);
            first_data_at_usec_ = now_usec + usec_of(schedule.first_data);
            since_check_ = 0;
            failures_ = 0;
            last_problem_.clear();
            AccelEvent event;
            event.set_up = true;
            return event;
        }
    } catch (const Error& e) {
        ++failures_;
        return fail(now_usec, AccelEvent::Kind::Failed, fmt::format("the accelerometer: {}", e.what()),
                    backoff_usec(failures_));
    }
    // Once one was found, silence is a fault (a loose wire), not "this board has none".
    if (choice_.mode == chip::AccelChoice::Mode::Auto && search.all_silent && !found_model_)
        return fail(now_usec, AccelEvent::Kind::Absent,
                    fmt::format("no accelerometer answered ({}): the heading assumes a level body. Set [Accelerometer] "
                                "Chip=none to stop looking, or check the wiring of an MPU6050 or ADXL345",
                                search.tried),
                    kAccelAbsentRetryUsec);
    ++failures_;
    return fail(now_usec, AccelEvent::Kind::Failed,
                fmt::format("no usable accelerometer (Chip={}): {}", chip::describe_accel_choice(choice_), search.tried),
                backoff_usec(failures_));
}

AccelEvent AccelSupervisor::collect(std::uint64_t now_usec) {
    AccelEvent event;
    try {
        if (since_check_ >= kConfigurationCheckInterval) {
            since_check_ = 0;
            if (std::string mismatch = sensor_->chip().check_configuration(); !mismatch.empty()) {
                ++reinitialisations_;
                const chip::Schedule schedule = sensor_->chip().configure(settings_);
                first_data_at_usec_ = now_usec + usec_of(schedule.first_data);
                event.reinitialised = std::move(mismatch);
                return event;
            }
        }
        std::optional<chip::AccelMeasurement> measurement = sensor_->chip().collect();
        if (!measurement) return event;
        ++since_check_;
        event.kind = AccelEvent::Kind::Reading;
        event.reading = std::move(measurement);
        return event;
    } catch (const Error& e) {
        ++failures_;
        const std::string what = fmt::format("the {} at {:#04x}: {}", accel_name(sensor_->model()), found_address_, e.what());
        return fail(now_usec, AccelEvent::Kind::Failed, what, backoff_usec(failures_));
    }
}

AccelEvent AccelSupervisor::fail(std::uint64_t now_usec, AccelEvent::Kind kind, std::string what,
                                 std::uint64_t retry_usec) {
    sensor_.reset();
    AccelEvent event;
    event.kind = kind;
    event.same_problem = what == last_problem_;
    last_problem_ = what;
    event.detail = std::move(what);
    retry_at_usec_ = now_usec + retry_usec;
    return event;
}

}  // namespace magcald::service
