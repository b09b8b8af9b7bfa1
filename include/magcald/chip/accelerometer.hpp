// The accelerometer chip interface, beside the magnetometer's (magnetometer.hpp): what the
// daemon, `read`, `selftest` and `calibrate` need from any accelerometer, whichever driver (a
// folder per chip: mpu6050/, adxl345/) is behind it.
//
// Same schedule rules as the magnetometer: probe() writes nothing (another chip may live at
// the address); configure() says when the first data set is due and how often one follows;
// collect() is ONE bus transaction (a burst of the X Y Z registers: one sampling instant)
// that never waits.
#pragma once

#include "magcald/chip/imu.hpp"
#include "magcald/chip/magnetometer.hpp"
#include "magcald/core/accel_model.hpp"
#include "magcald/i2c/device.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace magcald::chip {

// Chip-independent settings; each driver maps them onto its registers and refuses what it
// cannot do with magcald::Error naming the values it allows.
struct AccelSettings {
    int range_g = 2;                    // full scale: MPU6050 2 4 8 16, ADXL345 2 4 8 16
    std::optional<double> filter_hz;    // low-pass bandwidth; nullopt: the driver's default for a compass
    double sample_rate_hz = 15;         // the chip delivers at least this fast
    bool operator==(const AccelSettings&) const = default;
};

struct AccelMeasurement {
    std::array<std::int16_t, 3> raw{};                     // X Y Z as read (chip order = sensor axes)
    Eigen::Vector3d g = Eigen::Vector3d::Zero();           // raw / lsb_per_g; NaN on a saturated axis
    double lsb_per_g = 0;                                  // the nominal scale these counts were taken at
    bool saturated = false;                                // an axis sits on the rail of its range
};

// A FIFO batch's newest frame's accelerometer part as a measurement, at the batch's scale;
// nullopt for an empty batch.
inline std::optional<AccelMeasurement> newest_accel_of(const FifoBatch& batch) {
    if (batch.count == 0) return std::nullopt;
    const ImuFrame& frame = batch.frames[batch.count - 1];
    return AccelMeasurement{
        .raw = frame.accel_raw, .g = frame.accel_g, .lsb_per_g = batch.accel_lsb_per_g, .saturated = frame.accel_saturated};
}

class Accelerometer {
public:
    virtual ~Accelerometer() = default;

    virtual AccelModel model() const = 0;
    virtual std::uint8_t address() const = 0;
    virtual i2c::Device& device() const = 0;

    virtual void validate(const AccelSettings& settings) const = 0;
    virtual Schedule configure(const AccelSettings& settings) = 0;
    virtual bool configured() const = 0;
    // ONE bus transaction. nullopt when the chip says nothing new has landed (where it can).
    virtual std::optional<AccelMeasurement> collect() = 0;
    // Empty when the configuration registers hold what configure() wrote, else the words.
    virtual std::string check_configuration() = 0;
    // The datasheet self-test; restores the configuration afterwards, also when it fails.
    virtual std::optional<SelfTestReport> self_test() = 0;
    // "+-2 g, 44 Hz low-pass, 100 Hz": what configure() set, for messages.
    virtual std::string describe_settings() const = 0;
    // The gyroscope on the same chip (imu.hpp), owned by this object; nullptr without one.
    virtual Imu* imu() { return nullptr; }
};

// Which accelerometer to use ([Accelerometer] Chip= Address=).
struct AccelChoice {
    enum class Mode { Auto, None, Fixed };
    Mode mode = Mode::Auto;               // Auto: probe; run without one when nothing answers
    std::optional<AccelModel> model;      // Fixed: the chip (an MPU6050 choice accepts MPU6500/9250)
    std::optional<std::uint8_t> address;  // nullopt: the chip's own addresses
    bool operator==(const AccelChoice&) const = default;
};

// (model, address) pairs probed for a choice, in order: MPU6050 at 0x68 then 0x69, ADXL345
// at 0x53 then 0x1d. Empty for Mode::None.
std::vector<std::pair<AccelModel, std::uint8_t>> accel_probe_order(const AccelChoice& choice);

// The driver for the chip at `device` when it is of `family` (Mpu6050 also takes an MPU6500 or
// MPU9250 by WHO_AM_I); nullptr (with the words in *why_not) when something else answers. A NACK
// propagates as i2c::BusError.
std::unique_ptr<Accelerometer> probe_accelerometer(AccelModel family, i2c::Device& device, std::uint8_t address,
                                                   std::string* why_not);

// GY-86/GY-87: the magnetometer sits behind the MPU6050's auxiliary bus and answers on the
// host's bus only with the MPU's bypass on. This wakes the MPU (clears SLEEP, gyro clock),
// clears I2C_MST_EN and sets I2C_BYPASS_EN, then reads both back. Throws magcald::Error naming
// the register that did not take; i2c::BusError on a NACK.
void enable_mpu_bypass(i2c::Device& mpu);

}  // namespace magcald::chip
