// The pure step from one raw reading to what the daemon publishes: counts -> uT ->
// calibration -> mount rotation (sensor to body, applied after the calibration) -> heading.
#pragma once

#include "magcald/core/calibration.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>

namespace magcald {

// What the chip gave: the counts as read and the gain they were taken at. The gain travels
// with the counts, so a reading is never converted with a gain it was not taken at (a gain
// changed by a config reload applies from the next reading on).
struct RawSample {
    std::array<std::int16_t, 3> counts{};  // X Y Z as read (may hold the chip's overflow value)
    bool saturated = false;                // an axis over-ranged
    double gain_lsb_per_gauss = kDefaultGainLsbPerGauss;
};

struct CompassSettings {
    Calibration calibration;                              // identity when uncalibrated
    Eigen::Matrix3d mount = Eigen::Matrix3d::Identity();  // sensor -> body
    double declination_deg = 0.0;
};

struct CompassSample {
    RawSample raw;
    bool valid = false;                  // false before the first sample and when saturated
    Eigen::Vector3d field_ut = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    double field_strength_ut = std::numeric_limits<double>::quiet_NaN();
    double heading_deg = std::numeric_limits<double>::quiet_NaN();
    double true_heading_deg = std::numeric_limits<double>::quiet_NaN();
    // Of field_ut, assuming a level body (level_inclination_degrees): degrees, down positive.
    double inclination_deg = std::numeric_limits<double>::quiet_NaN();
    std::uint64_t timestamp_usec = 0;    // CLOCK_REALTIME of the reading
};

// A saturated reading gives valid=false and NaN values, the raw counts kept.
CompassSample compute_sample(const RawSample& raw, const CompassSettings& settings, std::uint64_t timestamp_usec);

}  // namespace magcald
