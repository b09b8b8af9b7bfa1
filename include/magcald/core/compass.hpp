// The pure step from one raw reading to what the daemon publishes: counts -> uT ->
// calibration -> mount rotation (sensor to body, applied after the calibration) -> heading.
#pragma once

#include "magcald/core/accel_calibration.hpp"
#include "magcald/core/calibration.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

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
    // The accelerometer's (body_specific_force): its calibration maps it into the frame the
    // magnetometer's calibration maps the field into (the brick's); accel_mount (accelerometer
    // to magnetometer frame) is used instead while it is uncalibrated.
    AccelCalibration accel_calibration;
    Eigen::Matrix3d accel_mount = Eigen::Matrix3d::Identity();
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
    // With an accelerometer (apply_tilt): the specific force the tilt was taken from (g, body
    // frame), pitch and roll (tilt.hpp's signs), and whether the heading is tilt-compensated.
    Eigen::Vector3d gravity_g = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    double pitch_deg = std::numeric_limits<double>::quiet_NaN();
    double roll_deg = std::numeric_limits<double>::quiet_NaN();
    bool tilt_compensated = false;
};

// A saturated reading gives valid=false and NaN values, the raw counts kept.
CompassSample compute_sample(const RawSample& raw, const CompassSettings& settings, std::uint64_t timestamp_usec);

// The rotation a MountRotation= (of [Sensor] or [Accelerometer]) describes: ROLL PITCH YAW in
// degrees, right-handed, body = Rz(yaw) Ry(pitch) Rx(roll) sensor.
Eigen::Matrix3d mount_rotation_matrix(const Eigen::Vector3d& roll_pitch_yaw_deg);

// An accelerometer reading (raw g) in the body frame: mount * calibration(raw_g), or
// mount * accel_mount * raw_g while uncalibrated.
Eigen::Vector3d body_specific_force(const Eigen::Vector3d& raw_g, const CompassSettings& settings);

// A gyroscope reading (deg/s, the accelerometer chip's axes: the two share one die) in the body
// frame: the rotation part of what body_specific_force applies (the nearest rotation to the
// accelerometer calibration's matrix: its scale and cross-axis terms are the accelerometer's,
// not the gyroscope's), then the mount.
Eigen::Vector3d body_angular_rate(const Eigen::Vector3d& raw_dps, const CompassSettings& settings);

// The accelerometer's verdict on a valid sample: with a trusted specific force (body frame, g)
// the heading, true heading and inclination are taken in the plane normal to it (tilt.hpp) and
// pitch and roll are set; without one (nullopt: the tilt is not known) the heading is NaN, never
// the level formula's silently. Returns why there is no heading, or "" when there is one.
std::string apply_tilt(CompassSample& sample, const std::optional<Eigen::Vector3d>& gravity_g,
                       double declination_deg);

}  // namespace magcald
