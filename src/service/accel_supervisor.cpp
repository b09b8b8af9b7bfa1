#include "magcald/service/accel_supervisor.hpp"

#include "magcald/core/error.hpp"
#include "magcald/service/sensor_supervisor.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace magcald::service {
namespace {

std::uint64_t usec_of(std::chrono::microseconds d) { return static_cast<std::uint64_t>(std::max<long long>(0, d.count())); }

}  // namespace

AccelSupervisor::AccelSupervisor(chip::DeviceOpener open_device, chip::AccelChoice choice, chip::AccelSettings settings,
                                 std::optional<chip::GyroSettings> gyro)
    : open_device_(std::move(open_device)), choice_(choice), settings_(settings), gyro_(gyro) {}

// The accelerometer's settings, then the gyroscope's and its FIFO when it has one: the later
// of the two schedules is when the first data is due.
chip::Schedule AccelSupervisor::configure_sensor() {
    chip::Imu* imu = sensor_->imu();
    gyro_active_ = gyro_ && imu;
    // With the FIFO the accelerometer is sampled at the gyroscope's rate whatever SampleRate
    // asks (the chip has one sample clock): never ask it for more.
    chip::AccelSettings accel = settings_;
    if (gyro_active_) accel.sample_rate_hz = std::min(accel.sample_rate_hz, gyro_->sample_rate_hz);
    chip::Schedule schedule = sensor_->chip().configure(accel);
    if (gyro_active_) {
        const chip::Schedule gyro = imu->configure_gyroscope(*gyro_);
        schedule.first_data = std::max(schedule.first_data, gyro.first_data);
    }
    return schedule;
}

void AccelSupervisor::reconfigure(const chip::AccelSettings& settings, const std::optional<chip::GyroSettings>& gyro) {
    if (settings == settings_ && gyro == gyro_) return;
    settings_ = settings;
    gyro_ = gyro;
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
            sensor_ = std::move(sensor);
            const chip::Schedule schedule = configure_sensor();
            found_model_ = sensor_->model();
            found_address_ = sensor_->address();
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
                const chip::Schedule schedule = configure_sensor();
                first_data_at_usec_ = now_usec + usec_of(schedule.first_data);
                event.reinitialised = std::move(mismatch);
                return event;
            }
        }
        if (gyro_active_) {
            collect_fifo(event);
            return event;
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

// The frames waiting, in up to kMaxFifoBatchesPerTick reads while the chip is ahead; the
// event's reading is the newest frame's accelerometer.
void AccelSupervisor::collect_fifo(AccelEvent& event) {
    frames_.clear();
    chip::drain_fifo(*sensor_->imu(), kMaxFifoBatchesPerTick, [&](const chip::FifoBatch& batch) {
        event.sample_period_s = batch.sample_period_s;
        frames_.insert(frames_.end(), batch.view().begin(), batch.view().end());
        if (auto accel = chip::newest_accel_of(batch)) event.reading = accel;
        if (!batch.emptied()) return;
        ++fifo_overflows_;
        fifo_frames_lost_ += static_cast<std::uint64_t>(std::max(0, batch.frames_lost));
        event.fifo_emptied = true;
        event.fifo_problem = fmt::format("the {} FIFO {}: emptied, at least {} frames lost ({} times so far)",
                                         accel_name(sensor_->model()),
                                         batch.overflowed ? "overflowed" : "lost its frame alignment",
                                         batch.frames_lost, fifo_overflows_);
    });
    if (frames_.empty()) return;
    ++since_check_;
    temperature_c_ = frames_.back().temperature_c;
    event.kind = AccelEvent::Kind::Reading;
    event.frames = frames_;
}

AccelEvent AccelSupervisor::fail(std::uint64_t now_usec, AccelEvent::Kind kind, std::string what,
                                 std::uint64_t retry_usec) {
    sensor_.reset();
    gyro_active_ = false;
    AccelEvent event;
    event.kind = kind;
    event.same_problem = what == last_problem_;
    last_problem_ = what;
    event.detail = std::move(what);
    retry_at_usec_ = now_usec + retry_usec;
    return event;
}

}  // namespace magcald::service
