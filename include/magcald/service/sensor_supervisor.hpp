// Keeps the daemon's sensor working: opens the device, probes and configures the chip, reads
// it, and when anything fails, says what (State and words), drops what must be set up again
// and retries with exponential backoff. Time is given to it (monotonic microseconds), so the
// backoff is tested with a made-up clock and a simulated chip, without waiting.
#pragma once

#include "magcald/chip/hmc5883l.hpp"
#include "magcald/chip/sensor.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/service/published_state.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace magcald::service {

inline constexpr std::uint64_t kFirstBackoffUsec = 100'000;
inline constexpr std::uint64_t kMaxBackoffUsec = 3'000'000;

// The wait before attempt `failures` + 1: 100 ms, doubled per failure, at most 3 s.
std::uint64_t backoff_usec(int failures);

// What one tick did.
struct SensorEvent {
    enum class Kind {
        Reading,  // `reading` holds a new reading
        Failed,   // setting up or reading failed: `state`, `detail`, `retry_in_usec`
        Waiting,  // backing off: nothing was tried
    };
    Kind kind = Kind::Waiting;
    std::optional<chip::Hmc5883l::Reading> reading;
    SensorState state = SensorState::Running;
    std::string detail;
    std::uint64_t retry_in_usec = 0;
    bool same_problem = false;     // Failed: the same words as the failure before
    bool set_up = false;           // the sensor was set up (again) on this tick
    int failures_before = 0;       // set_up: the failures it recovered from
};

class SensorSupervisor {
public:
    // Opens the I2C device; throws i2c::BusError (or magcald::Error) when it cannot.
    using DeviceOpener = std::function<std::unique_ptr<i2c::Device>()>;

    SensorSupervisor(DeviceOpener open_device, chip::Hmc5883l::Settings settings,
                     chip::Hmc5883l::Sleeper sleeper = {});

    // One sampling tick at `now_usec` (monotonic): sets the sensor up when it is not and the
    // backoff allows, then reads it.
    SensorEvent tick(std::uint64_t now_usec);

    // New chip settings apply from the next tick on (the chip is set up again).
    void reconfigure(const chip::Hmc5883l::Settings& settings);
    const chip::Hmc5883l::Settings& settings() const { return settings_; }
    bool ready() const { return sensor_.has_value(); }
    int failures() const { return failures_; }

private:
    SensorEvent set_up(std::uint64_t now_usec);
    SensorEvent read(std::uint64_t now_usec);
    SensorEvent fail(std::uint64_t now_usec, SensorState state, std::string what, int error_number);

    DeviceOpener open_device_;
    chip::Hmc5883l::Settings settings_;
    chip::Hmc5883l::Sleeper sleeper_;
    std::unique_ptr<i2c::Device> device_;  // kept across failures the same node can recover from
    std::optional<chip::Sensor> sensor_;   // probed and configured; owns the device while set
    int failures_ = 0;
    std::uint64_t retry_at_usec_ = 0;
    std::string last_problem_;
};

}  // namespace magcald::service
