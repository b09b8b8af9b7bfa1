// The chip interface: what the daemon, `read`, `selftest` and `calibrate` need from any
// magnetometer, whichever driver (a folder per chip: hmc5883l/, qmc5883l/) is behind it.
//
// The schedule is the caller's (PX4's Run() model): configure() says when the first data set
// worth reading is due and how often one follows; collect() is ONE bus transaction that never
// waits. read() is the blocking convenience for the command line (it sleeps); the daemon never
// calls it, so nothing in its event loop sleeps.
#pragma once

#include "magcald/core/chip_model.hpp"
#include "magcald/i2c/device.hpp"

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace magcald::chip {

// Chip-independent settings. Each driver maps them onto its registers and refuses what it
// cannot do with magcald::Error naming the values it allows.
struct MeasurementSettings {
    std::optional<double> gain_lsb_per_gauss;  // nullopt: the chip's default for the Earth's field
    std::optional<int> averaging;              // HMC5883L on-chip averaging 1 2 4 8 (default 8)
    std::optional<int> oversampling;           // QMC5883L over-sample ratio 64..512 (default 512)
    double sample_rate_hz = 15;                // the chip runs at least this fast
    bool operator==(const MeasurementSettings&) const = default;
};

// One data set.
struct Measurement {
    std::array<std::int16_t, 3> raw{};                         // X Y Z as read (sensor order)
    Eigen::Vector3d counts = Eigen::Vector3d::Zero();          // NaN on a saturated axis
    double gain_lsb_per_gauss = 0;                             // what these counts were taken at
    bool saturated = false;                                    // an axis over-ranged
    bool data_skipped = false;                                 // the chip says a data set was lost
};

// When the caller should collect: the first data set taken with the new settings is due
// `first_data` after configure(), then one every `period`.
struct Schedule {
    std::chrono::microseconds first_data{0};
    std::chrono::microseconds period{0};
};

struct Temperature {
    double relative_c = 0;  // degrees C up to an uncalibrated offset (differences are exact)
};

struct SelfTestReport {
    bool passed = false;
    std::string details;  // the figures, a few lines each ending in a newline
    std::string summary;  // one line in words
};

class Magnetometer {
public:
    using Sleeper = std::function<void(std::chrono::microseconds)>;

    virtual ~Magnetometer() = default;

    virtual ChipModel model() const = 0;
    virtual std::uint8_t address() const = 0;
    virtual i2c::Device& device() const = 0;

    // Throws magcald::Error naming the allowed values for this chip; touches nothing.
    virtual void validate(const MeasurementSettings& settings) const = 0;
    // Validates, writes the configuration registers, and says when data will be there.
    virtual Schedule configure(const MeasurementSettings& settings) = 0;
    virtual bool configured() const = 0;
    // The gain configure() set, LSB per gauss.
    virtual double gain_lsb_per_gauss() const = 0;
    // ONE bus transaction. nullopt when the chip says nothing new has landed since the last
    // collect (where it can say so). Throws i2c::BusError / magcald::Error.
    virtual std::optional<Measurement> collect() = 0;
    // The die temperature, where the chip has a sensor for it.
    virtual std::optional<Temperature> read_temperature() = 0;
    // Reads the configuration registers back: empty when they hold what configure() wrote,
    // else the words (which register, what it reads, what was written).
    virtual std::string check_configuration() = 0;
    // The datasheet self-test where the chip has one (nullopt: it has none). Restores the
    // configuration afterwards, also when it fails halfway.
    virtual std::optional<SelfTestReport> self_test() = 0;
    // "gain 1090 LSB/G, 8x averaging, 15 Hz": what configure() set, for messages.
    virtual std::string describe_settings() const = 0;

    // The command line's blocking read: waits out the schedule through `sleeper`, then
    // collects, retrying for a few periods when the chip has nothing new.
    Measurement read(const Sleeper& sleeper = {});

protected:
    // Drivers record the schedule configure() returned, for read().
    Schedule schedule_{};
    bool waited_first_ = false;
};

}  // namespace magcald::chip
