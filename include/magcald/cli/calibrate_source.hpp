// Where `magcald calibrate` gets its readings: straight from the chip (a real bus or the
// "sim" device), or through the running daemon's ReadRaw when the daemon owns the sensor.
#pragma once

#include "magcald/chip/accel_sensor.hpp"
#include "magcald/chip/sensor.hpp"
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/i2c/device.hpp"

#include <deque>
#include <memory>
#include <string>

namespace magcald::cli {

class DaemonClient;

class SampleSource {
public:
    virtual ~SampleSource() = default;
    // Blocks until the next reading; at most about one output period of the sensor.
    virtual RawReading next() = 0;
    virtual double gain_lsb_per_gauss() const = 0;
    // "simulated HMC5883L (direct)", "magcald daemon on the system bus", for the screen.
    virtual std::string description() const = 0;
    // After the sensor stopped answering (a loose wire, a chip that reset): make it read again,
    // or throw magcald::Error with the reason. The steps done are the caller's and stay.
    virtual void recover() {}
};

// The chip driver over an I2C device this process opened itself.
class DirectSource final : public SampleSource {
public:
    // Configures the chip found (its default gain, as fast as it goes up to 75 Hz, 8x
    // averaging on an HMC5883L): the noise the stillness test expects.
    // `sleeper` waits for the next reading (empty: a real sleep; on a faster simulator, shorter).
    // With an accelerometer, each reading carries its reading too (one more transaction); with
    // one that has a gyroscope (Imu), its FIFO's frames since the reading before as well (two
    // more), the gyroscope configured at chip::GyroSettings{} (the daemon's defaults).
    explicit DirectSource(chip::Sensor sensor, chip::Magnetometer::Sleeper sleeper = {},
                          std::optional<chip::AccelSensor> accel = std::nullopt);
    RawReading next() override;
    double gain_lsb_per_gauss() const override;
    std::string description() const override;
    // Configures the chip again: one that lost power came back with its reset defaults.
    void recover() override;

    std::optional<AccelModel> accel_model() const;
    // The inertial chip whose gyroscope's frames the readings carry; nullopt without one (no
    // accelerometer, an ADXL345) or when it could not be configured (gyroscope_problem()).
    std::optional<AccelModel> gyroscope_model() const;
    const std::string& gyroscope_problem() const { return gyro_problem_; }

private:
    chip::Sensor sensor_;
    chip::Magnetometer::Sleeper sleeper_;
    std::optional<chip::AccelSensor> accel_;
    std::optional<Eigen::Vector3d> last_accel_;  // the latest reading, for a collect with nothing new
    chip::Imu* gyro_ = nullptr;  // the accelerometer's gyroscope, once configured
    std::string gyro_problem_;   // why there is none although the chip has one
};

// Readings through the daemon's ReadRaw, in small batches.
class DbusSource final : public SampleSource {
public:
    DbusSource(DaemonClient& daemon, double gain_lsb_per_gauss, ChipModel chip);
    RawReading next() override;
    double gain_lsb_per_gauss() const override { return gain_; }
    std::string description() const override;

private:
    DaemonClient* daemon_;
    double gain_;
    ChipModel chip_;
    std::deque<RawReading> queue_;
};

// -4096 (HMC5883L) or a rail -32768 / +32767 (QMC5883L) on any axis marks a saturated reading.
RawReading raw_reading_from_counts(const std::array<std::int16_t, 3>& raw, ChipModel chip);

}  // namespace magcald::cli
