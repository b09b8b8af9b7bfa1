// Keeps the daemon's sensor working: finds the chip (Chip=auto probes 0x1e then 0x0d),
// configures it, collects its data sets on a schedule, and when anything fails, says what
// (State and words), drops the sensor and retries with exponential backoff. A chip that is
// swapped while running (the device vanishes, another answers) is found by the next set-up.
//
// Nothing here waits: tick() does at most the few transactions its step needs (PX4's Run()
// state machine: set up -> wait for the first data set -> collect once per tick), so the
// event loop that calls it keeps answering D-Bus whatever the chip does. Time is given to it
// (monotonic microseconds), so tests use a made-up clock and a simulated chip.
#pragma once

#include "magcald/chip/magnetometer.hpp"
#include "magcald/chip/probe.hpp"
#include "magcald/chip/sensor.hpp"
#include "magcald/service/published_state.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace magcald::service {

inline constexpr std::uint64_t kFirstBackoffUsec = 100'000;
inline constexpr std::uint64_t kMaxBackoffUsec = 3'000'000;
// Every this many data sets the configuration registers are read back (PX4's check_conf), and
// whenever the chip stops delivering.
inline constexpr int kConfigurationCheckInterval = 300;

// The wait before attempt `failures` + 1: 100 ms, doubled per failure, at most 3 s.
std::uint64_t backoff_usec(int failures);

// What one tick did.
struct SensorEvent {
    enum class Kind {
        Reading,  // `reading` holds a new data set
        Failed,   // setting up or reading failed: `state`, `detail`, `retry_in_usec`
        Waiting,  // backing off, or no data set due yet
    };
    Kind kind = Kind::Waiting;
    std::optional<chip::Measurement> reading;
    SensorState state = SensorState::Running;
    std::string detail;
    std::uint64_t retry_in_usec = 0;
    bool same_problem = false;     // Failed: the same words as the failure before
    bool set_up = false;           // the sensor was set up (again) on this tick
    int failures_before = 0;       // set_up: the failures it recovered from
    std::string reinitialised;     // the read-back found this and the chip was configured again
};

class SensorSupervisor {
public:
    SensorSupervisor(chip::DeviceOpener open_device, chip::ChipChoice choice, chip::MeasurementSettings settings);

    // One tick at `now_usec` (monotonic).
    SensorEvent tick(std::uint64_t now_usec);

    // Runs before every attempt to find the chip: the daemon opens an MPU's I2C bypass there
    // (GY-86/GY-87), which a power glitch of the MPU closes again.
    void set_before_set_up(std::function<void()> hook) { before_set_up_ = std::move(hook); }

    // New settings apply from the next tick on (the chip is found and set up again).
    void reconfigure(const chip::MeasurementSettings& settings);
    const chip::MeasurementSettings& settings() const { return settings_; }
    bool ready() const { return sensor_.has_value(); }
    int failures() const { return failures_; }
    int reinitialisations() const { return reinitialisations_; }
    // The chip found by the last set-up (also after it failed since).
    std::optional<ChipModel> chip() const { return found_chip_; }
    std::uint8_t address() const { return found_address_; }

private:
    SensorEvent set_up(std::uint64_t now_usec);
    SensorEvent collect(std::uint64_t now_usec);
    bool reinitialise_if_changed(std::uint64_t now_usec, SensorEvent& event);
    SensorEvent fail(std::uint64_t now_usec, SensorState state, std::string what);
    SensorEvent guarded(std::uint64_t now_usec, const std::function<SensorEvent()>& step);
    std::uint64_t stall_limit_usec() const;

    chip::DeviceOpener open_device_;
    chip::ChipChoice choice_;
    chip::MeasurementSettings settings_;
    std::optional<chip::Sensor> sensor_;  // found and configured
    chip::Schedule schedule_;
    std::uint64_t first_data_at_usec_ = 0;
    std::uint64_t last_data_usec_ = 0;
    int since_check_ = 0;
    int failures_ = 0;
    int reinitialisations_ = 0;
    std::uint64_t retry_at_usec_ = 0;
    std::string last_problem_;
    std::optional<ChipModel> found_chip_;
    std::uint8_t found_address_ = 0;
    std::function<void()> before_set_up_;
};

}  // namespace magcald::service
