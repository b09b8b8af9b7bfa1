#include "magcald/service/accel_supervisor.hpp"

#include "magcald/core/error.hpp"
#include "magcald/service/sensor_supervisor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>

namespace magcald::service {
namespace {

bool nothing_there(int error_number) {
    return error_number == ENXIO || error_number == EREMOTEIO || error_number == ENODEV;
}

std::uint64_t usec_of(std::chrono::microseconds d) { return static_cast<std::uint64_t>(std::max<long long>(0, d.count())); }

}  // namespace

AccelSupervisor::AccelSupervisor(chip::DeviceOpener open_device, chip::AccelChoice choice, chip::AccelSettings settings)
    : open_device_(std::move(open_device)), choice_(choice), settings_(settings) {}

void AccelSupervisor::reconfigure(const chip::AccelSettings& settings) {
    if (settings == settings_) return;
    settings_ = settings;
    drop();
    retry_at_usec_ = 0;
}

void AccelSupervisor::drop() {
    chip_.reset();
    device_.reset();
}

AccelEvent AccelSupervisor::tick(std::uint64_t now_usec) {
    if (!enabled()) return {};
    if (!chip_) {
        if (now_usec < retry_at_usec_) return {};
        return set_up(now_usec);
    }
    if (now_usec < first_data_at_usec_) return {};
    return collect(now_usec);
}

AccelEvent AccelSupervisor::set_up(std::uint64_t now_usec) {
    std::string tried;
    bool all_silent = true;
    for (const auto& [model, address] : chip::accel_probe_order(choice_)) {
        try {
            std::unique_ptr<i2c::Device> device = open_device_(address);
            std::string why_not;
            std::unique_ptr<chip::Accelerometer> chip = chip::probe_accelerometer(model, *device, address, &why_not);
            if (!chip) {
                all_silent = false;
                tried += fmt::format("{}{:#04x}: {}", tried.empty() ? "" : "; ", address, why_not);
                continue;
            }
            const chip::Schedule schedule = chip->configure(settings_);
            found_model_ = chip->model();
            found_address_ = address;
            device_ = std::move(device);
            chip_ = std::move(chip);
            first_data_at_usec_ = now_usec + usec_of(schedule.first_data);
            since_check_ = 0;
            failures_ = 0;
            last_problem_.clear();
            AccelEvent event;
            event.set_up = true;
            return event;
        } catch (const i2c::BusError& e) {
            if (!nothing_there(e.error_number())) all_silent = false;
            tried += fmt::format("{}{:#04x}: {}", tried.empty() ? "" : "; ", address,
                                 nothing_there(e.error_number()) ? std::string("nothing answered") : std::string(e.what()));
        } catch (const Error& e) {
            all_silent = false;
            tried += fmt::format("{}{:#04x}: {}", tried.empty() ? "" : "; ", address, e.what());
        }
    }
    if (choice_.mode == chip::AccelChoice::Mode::Auto && all_silent)
        return fail(now_usec, AccelEvent::Kind::Absent,
                    fmt::format("no accelerometer answered ({}): the heading assumes a level body. Set [Accelerometer] "
                                "Chip=none to stop looking, or check the wiring of an MPU6050 or ADXL345",
                                tried),
                    kAccelAbsentRetryUsec);
    ++failures_;
    return fail(now_usec, AccelEvent::Kind::Failed, fmt::format("no usable accelerometer: {}", tried),
                backoff_usec(failures_));
}

AccelEvent AccelSupervisor::collect(std::uint64_t now_usec) {
    AccelEvent event;
    try {
        if (since_check_ >= kConfigurationCheckInterval) {
            since_check_ = 0;
            if (std::string mismatch = chip_->check_configuration(); !mismatch.empty()) {
                ++reinitialisations_;
                const chip::Schedule schedule = chip_->configure(settings_);
                first_data_at_usec_ = now_usec + usec_of(schedule.first_data);
                event.reinitialised = std::move(mismatch);
                return event;
            }
        }
        std::optional<chip::AccelMeasurement> measurement = chip_->collect();
        if (!measurement) return event;
        ++since_check_;
        event.kind = AccelEvent::Kind::Reading;
        event.reading = std::move(measurement);
        return event;
    } catch (const Error& e) {
        ++failures_;
        const std::string what = fmt::format("the {} at {:#04x}: {}", accel_name(chip_->model()), found_address_, e.what());
        drop();
        return fail(now_usec, AccelEvent::Kind::Failed, what, backoff_usec(failures_));
    }
}

AccelEvent AccelSupervisor::fail(std::uint64_t now_usec, AccelEvent::Kind kind, std::string what,
                                 std::uint64_t retry_usec) {
    drop();
    AccelEvent event;
    event.kind = kind;
    event.same_problem = what == last_problem_;
    last_problem_ = what;
    event.detail = std::move(what);
    retry_at_usec_ = now_usec + retry_usec;
    return event;
}

std::string AccelSupervisor::open_bypass() {
    if (!enabled()) return {};
    for (const auto& [model, address] : chip::accel_probe_order(choice_)) {
        if (model == AccelModel::Adxl345) continue;
        try {
            // The driver's own device, when it is the MPU: a second open of the same address
            // would be a second file descriptor on a real bus, for nothing.
            std::unique_ptr<i2c::Device> opened;
            i2c::Device* device = chip_ && found_address_ == address ? device_.get() : nullptr;
            if (!device) {
                opened = open_device_(address);
                std::string why_not;
                if (!chip::probe_accelerometer(model, *opened, address, &why_not)) continue;
                device = opened.get();
            }
            chip::enable_mpu_bypass(*device);
            return fmt::format("the I2C bypass of the MPU at {:#04x} is on (on GY-86 and GY-87 boards the "
                               "magnetometer answers only then)",
                               address);
        } catch (const i2c::BusError& e) {
            if (nothing_there(e.error_number())) continue;
            return fmt::format("cannot open the I2C bypass of the MPU at {:#04x}: {}", address, e.what());
        } catch (const Error& e) {
            return fmt::format("cannot open the I2C bypass of the MPU at {:#04x}: {}", address, e.what());
        }
    }
    return {};
}

}  // namespace magcald::service
