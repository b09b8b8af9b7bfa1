// Keeps the daemon's accelerometer working, beside the magnetometer's SensorSupervisor and by
// the same rules: nothing waits, one bus transaction per data set, failures retried with
// backoff, the configuration read back every kConfigurationCheckInterval data sets.
//
// Chip=auto probes the MPU6050 family (0x68, 0x69) then the ADXL345 (0x53, 0x1d); when nothing
// answers the daemon runs without one (the heading then assumes a level body, and TiltDetail
// says so) and looks again every kAccelAbsentRetryUsec. A fixed chip that does not answer, and
// one that was found and then stops answering, are faults, retried like the magnetometer's.
//
// It also opens the MPU's I2C bypass (GY-86/GY-87: the magnetometer sits behind the MPU's
// auxiliary bus), which the daemon asks for before every magnetometer set-up.
#pragma once

#include "magcald/chip/accel_sensor.hpp"
#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/probe.hpp"
#include "magcald/i2c/device.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace magcald::service {

inline constexpr std::uint64_t kAccelAbsentRetryUsec = 30'000'000;

struct AccelEvent {
    enum class Kind {
        Reading,  // `reading` holds a new data set
        Failed,   // setting up or reading failed: `detail`
        Absent,   // Chip=auto and nothing answered: `detail`
        Waiting,  // backing off, or none due yet
    };
    Kind kind = Kind::Waiting;
    std::optional<chip::AccelMeasurement> reading;
    std::string detail;
    bool same_problem = false;   // Failed / Absent: the same words as the time before
    bool set_up = false;         // the accelerometer was found and configured on this tick
    std::string reinitialised;   // the read-back found this and the chip was configured again
};

class AccelSupervisor {
public:
    AccelSupervisor(chip::DeviceOpener open_device, chip::AccelChoice choice, chip::AccelSettings settings);

    AccelEvent tick(std::uint64_t now_usec);
    void reconfigure(const chip::AccelSettings& settings);

    bool enabled() const { return choice_.mode != chip::AccelChoice::Mode::None; }
    bool ready() const { return sensor_.has_value(); }
    std::optional<AccelModel> model() const { return found_model_; }
    std::uint8_t address() const { return found_address_; }
    int reinitialisations() const { return reinitialisations_; }
    const chip::AccelChoice& choice() const { return choice_; }

    // Opens the bypass of an MPU (chip::open_mpu_bypass), also with Chip=none. Returns the words
    // of what it did ("the I2C bypass of the MPU6050 at 0x68 is on") or of why it could not;
    // empty when no MPU answered (nothing to do).
    std::string open_bypass() const { return chip::open_mpu_bypass(open_device_, choice_); }

private:
    AccelEvent set_up(std::uint64_t now_usec);
    AccelEvent collect(std::uint64_t now_usec);
    AccelEvent fail(std::uint64_t now_usec, AccelEvent::Kind kind, std::string what, std::uint64_t retry_usec);

    chip::DeviceOpener open_device_;
    chip::AccelChoice choice_;
    chip::AccelSettings settings_;
    std::optional<chip::AccelSensor> sensor_;
    std::uint64_t first_data_at_usec_ = 0;
    std::uint64_t retry_at_usec_ = 0;
    int since_check_ = 0;
    int failures_ = 0;
    int reinitialisations_ = 0;
    std::string last_problem_;
    std::optional<AccelModel> found_model_;
    std::uint8_t found_address_ = 0;
};

}  // namespace magcald::service
