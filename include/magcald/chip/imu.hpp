// The gyroscope capability of an accelerometer chip that has one (the MPU6050 family; the
// ADXL345 has none: Accelerometer::imu() is nullptr there). Chip-independent, as
// accelerometer.hpp is: what the fusion needs from any inertial unit.
//
// The samples come through the chip's FIFO, so they are evenly spaced by the chip's own clock
// however late the daemon's tick runs: collect_fifo() takes the whole frames waiting, in two
// transactions (the byte count, then ONE read of the frames), and never waits. A FIFO that
// overflowed, or whose count is not whole frames, is emptied and reported in the batch (an
// event the caller counts), never thrown.
//
// Units and conventions: the chip's own axes (as AccelMeasurement), specific force in g,
// angular rate in degrees per second, right-handed (positive counter-clockwise about the axis
// seen from its tip), temperature in degrees C.
#pragma once

#include "magcald/chip/magnetometer.hpp"

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace magcald::chip {

// Chip-independent gyroscope settings. Not in the configuration file yet: a [Gyroscope]
// Range= Rate= section would belong to the service's config and map onto this.
// The FIFO rates a gyroscope may be set to (the MPU6050 family's 1 kHz / (1 + SMPLRT_DIV) in the
// range a 100 Hz filter wants: below 50 Hz a turn's rate is aliased, above 200 Hz the FIFO fills
// faster than a slow tick drains it).
inline constexpr double kMinGyroRateHz = 50, kMaxGyroRateHz = 200;

struct GyroSettings {
    int range_dps = 500;           // full scale: 250 500 1000 2000 deg/s
    double sample_rate_hz = 100;   // the FIFO's rate, 50..200 Hz: shared with the accelerometer
    std::optional<double> filter_hz;  // the low-pass (shared too); nullopt: widest at or below rate / 2
    bool operator==(const GyroSettings&) const = default;
};

// One sampling instant: accelerometer, temperature and gyroscope of the same sample.
struct ImuFrame {
    std::array<std::int16_t, 3> accel_raw{};             // X Y Z counts as read
    std::array<std::int16_t, 3> gyro_raw{};
    Eigen::Vector3d accel_g = Eigen::Vector3d::Zero();    // NaN on a saturated axis
    Eigen::Vector3d gyro_dps = Eigen::Vector3d::Zero();   // NaN on a saturated axis
    double temperature_c = 0;
    bool accel_saturated = false;  // an axis at -32768 or +32767: the true value lies beyond
    bool gyro_saturated = false;
};

// The largest batch one collect_fifo() takes (the frames beyond it wait for the next call):
// 16 frames are 160 ms at 100 Hz, 224 bytes in one read.
inline constexpr std::size_t kMaxFifoFrames = 16;

// What one collect_fifo() found. Fixed capacity: nothing is allocated per tick.
struct FifoBatch {
    std::array<ImuFrame, kMaxFifoFrames> frames{};
    std::size_t count = 0;        // frames[0..count): oldest first, sample_period_s apart
    bool overflowed = false;      // the FIFO had no room for another frame: data was (or was about to be) lost; emptied
    bool misaligned = false;      // the byte count was not whole frames: the stream lost its alignment; emptied
    int frames_lost = 0;          // whole frames the emptying threw away: at least what was lost
    int frames_waiting = 0;       // whole frames left in the FIFO after this batch (the caller is behind)
    double sample_period_s = 0;   // the chip's sample period
    double accel_lsb_per_g = 0;   // the accelerometer's nominal scale at its configured range
    std::span<const ImuFrame> view() const { return {frames.data(), count}; }
    bool emptied() const { return overflowed || misaligned; }
};

class Imu {
public:
    virtual ~Imu() = default;

    // Throws magcald::Error naming the allowed values.
    virtual void validate(const GyroSettings& settings) const = 0;
    // The gyroscope's range, the shared rate and filter, and the FIFO started empty (the
    // accelerometer's own settings kept). first_data: the first frame due; period: one sample.
    virtual Schedule configure_gyroscope(const GyroSettings& settings) = 0;
    virtual bool gyroscope_configured() const = 0;
    // The frames waiting (at most kMaxFifoFrames); see FifoBatch. Needs configure_gyroscope().
    virtual FifoBatch collect_fifo() = 0;
    // One read of the temperature registers.
    virtual double read_temperature_c() = 0;
    // "+-500 deg/s, 42 Hz low-pass, 100 Hz FIFO": what configure_gyroscope() set.
    virtual std::string describe_gyroscope() const = 0;
};

// The frames waiting, in up to `max_batches` collect_fifo() calls while the chip is ahead of the
// caller (a batch holds at most kMaxFifoFrames): each batch goes to take(batch), oldest first;
// it stops after a batch that emptied the FIFO or left nothing waiting. Bounded, so a caller
// never reads for long; the FIFO's overflow is the backstop.
template <typename Take>
void drain_fifo(Imu& imu, int max_batches, Take&& take) {
    for (int read = 0; read < max_batches; ++read) {
        const FifoBatch batch = imu.collect_fifo();
        take(batch);
        if (batch.emptied() || batch.frames_waiting == 0) return;
    }
}

}  // namespace magcald::chip
