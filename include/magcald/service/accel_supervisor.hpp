// Keeps the daemon's accelerometer working, beside the magnetometer's SensorSupervisor and by
// the same rules: nothing waits, one bus transaction per data set, failures retried with
// backoff, the configuration read back every kConfigurationCheckInterval data sets.
//
// Chip=auto probes the MPU6050 family (0x68, 0x69) then the ADXL345 (0x53, 0x1d); when nothing
// answers the daemon runs without one (the heading then assumes a level body, and TiltDetail
// says so) and looks again every kAccelAbsentRetryUsec. A fixed chip that does not answer, and
// one that was found and then stops answering, are faults, retried like the magnetometer's.
//
// With a gyroscope (an MPU and [Gyroscope] Enabled=auto) the chip samples into its FIFO and each
// tick takes the frames waiting (chip::Imu::collect_fifo: the count, then one read); a FIFO that
// overflowed or lost its alignment is emptied by the driver and reported in the event, counted
// here, never a failure. The newest frame's accelerometer reading is the event's reading too, so
// the tilt path sees the same data either way.
//
// It also opens the MPU's I2C bypass (GY-86/GY-87: the magnetometer sits behind the MPU's
// auxiliary bus), which the daemon asks for before every magnetometer set-up.
#pragma once

#include "magcald/chip/accel_sensor.hpp"
#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/imu.hpp"
#include "magcald/chip/probe.hpp"
#include "magcald/i2c/device.hpp"

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>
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
    // With the gyroscope: the frames of this tick, oldest first, sample_period_s apart (valid
    // until the next tick), and what the FIFO reported.
    std::span<const chip::ImuFrame> frames;
    double sample_period_s = 0;
    bool fifo_emptied = false;   // an overflow or a misaligned count: the FIFO was emptied, frames were lost
    std::string fifo_problem;    // that, in words
};

// How many FIFO batches one tick takes at most when the chip is ahead (a SampleRate below the
// FIFO's rate / kMaxFifoFrames): bounded, so a tick never reads for long; the FIFO's overflow is
// the backstop.
inline constexpr int kMaxFifoBatchesPerTick = 4;

class AccelSupervisor {
public:
    AccelSupervisor(chip::DeviceOpener open_device, chip::AccelChoice choice, chip::AccelSettings settings,
                    std::optional<chip::GyroSettings> gyro = std::nullopt);

    AccelEvent tick(std::uint64_t now_usec);
    void reconfigure(const chip::AccelSettings& settings, const std::optional<chip::GyroSettings>& gyro);

    bool enabled() const { return choice_.mode != chip::AccelChoice::Mode::None; }
    bool ready() const { return sensor_.has_value(); }
    std::optional<AccelModel> model() const { return found_model_; }
    std::uint8_t address() const { return found_address_; }
    int reinitialisations() const { return reinitialisations_; }
    // The gyroscope is configured and its FIFO read (an MPU, with gyro settings given).
    bool gyro_active() const { return gyro_active_; }
    std::uint64_t fifo_overflows() const { return fifo_overflows_; }
    std::uint64_t fifo_frames_lost() const { return fifo_frames_lost_; }
    double temperature_c() const { return temperature_c_; }
    const chip::AccelChoice& choice() const { return choice_; }

    // Opens the bypass of an MPU (chip::open_mpu_bypass), also with Chip=none. Returns the words
    // of what it did ("the I2C bypass of the MPU6050 at 0x68 is on") or of why it could not;
    // empty when no MPU answered (nothing to do).
    std::string open_bypass() const { return chip::open_mpu_bypass(open_device_, choice_); }

private:
    AccelEvent set_up(std::uint64_t now_usec);
    AccelEvent collect(std::uint64_t now_usec);
    chip::Schedule configure_sensor();
    void collect_fifo(AccelEvent& event);
    AccelEvent fail(std::uint64_t now_usec, AccelEvent::Kind kind, std::string what, std::uint64_t retry_usec);

    chip::DeviceOpener open_device_;
    chip::AccelChoice choice_;
    chip::AccelSettings settings_;
    std::optional<chip::GyroSettings> gyro_;
    bool gyro_active_ = false;
    std::vector<chip::ImuFrame> frames_;  // this tick's (its capacity kept: no allocation once warm)
    std::uint64_t fifo_overflows_ = 0;
    std::uint64_t fifo_frames_lost_ = 0;
    double temperature_c_ = std::numeric_limits<double>::quiet_NaN();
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
