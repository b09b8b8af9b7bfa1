// The accelerometer's calibration and its alignment to the magnetometer, pure logic.
//
//   corrected_g = Matrix * (raw_g - Offset)
//
// raw_g is the chip's counts divided by its nominal LSB per g. Matrix takes scale, cross-axis
// and the misalignment to the BODY frame (the magnetometer's body frame: x forward, y left,
// z up), so a corrected reading is the specific force in the frame the heading is taken in.
#pragma once

#include "magcald/core/accel_model.hpp"
#include "magcald/core/samples.hpp"

#include <Eigen/Core>

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace magcald {

// Limits both accelerometer fits (the six faces, the gravity method's poses) refuse beyond.
// A still accelerometer reads 1 g: a pose's mean outside this band is not a still reading in g.
inline constexpr double kMinStillAccelG = 0.7;
inline constexpr double kMaxStillAccelG = 1.3;
// The fitted axis scales (g read per g): a healthy chip is within a few percent of 1.
inline constexpr double kMinAccelAxisScale = 0.5;
inline constexpr double kMaxAccelAxisScale = 1.5;

struct AccelCalibration {
    Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
    Eigen::Vector3d offset_g = Eigen::Vector3d::Zero();
    std::optional<AccelModel> model;        // the accelerometer it was made with
    // What the fit expects the corrected tilt to be off by (degrees, RMS over directions);
    // 0 when not estimated (an identity calibration).
    double expected_tilt_error_deg = 0.0;
    bool is_identity() const;
};

Eigen::Vector3d apply_accel_calibration(const AccelCalibration& calibration, const Eigen::Vector3d& raw_g);

// The six-position calibration (PX4's, in least squares): the accelerometer's mean reading
// (raw g, averaged while still) with each body axis up in turn. `up` is the body direction
// that pointed up (a unit axis such as (0, 0, -1) for -z up); at least the six faces.
struct AccelPose {
    Eigen::Vector3d up_body = Eigen::Vector3d::UnitZ();
    Eigen::Vector3d mean_raw_g = Eigen::Vector3d::Zero();
};
struct AccelFit {
    AccelCalibration calibration;
    double rms_residual_g = 0.0;           // |corrected - up| over the poses, RMS
};
// A face may be recorded more than once: every pose is one more row of the least squares
// raw = S up + o (S 3x3, o 3: twelve unknowns, three equations a pose); Matrix = S^-1,
// Offset = o. Throws FitError naming what is missing (a face) or wrong (an up direction far
// from every body axis, a mean far from 1 g: the body moved, or the poses' names do not fit
// the readings; a mirror-image fit: two faces named for each other).
AccelFit fit_six_position(std::span<const AccelPose> poses);

// The six-position data in samples: one pose per face whose samples carry accelerometer readings,
// the mean of those readings with that face's axis up, in the order +x -x +y -y +z -z. Samples
// with no face (free rotation) or no (or a non-finite) reading add nothing. What `calibrate`
// fits and what `fit` fits again from its --record file, so the two agree.
std::vector<AccelPose> accel_poses_of(const Samples& samples);

// How an accelerometer whose readings `accel_to_magnetometer` turns into the magnetometer's
// frame (a six-position calibration's matrix) is mounted, in words, when that is 5 degrees or
// more off parallel axes ("rotated 90 degrees about z (the accelerometer's x, y, z along the
// magnetometer's y, -x, z)"); empty when the axes are parallel.
std::string accel_mount_in_words(const Eigen::Matrix3d& accel_to_magnetometer);

// The rotation between the accelerometer's frame and the magnetometer's, from still poses in
// different directions: after both calibrations the angle between gravity and the field is the
// same in every pose (90 + inclination), with no heading needed (MAG.I.CAL; tilt.md 5.3).
struct AlignmentFit {
    Eigen::Matrix3d accel_to_mag = Eigen::Matrix3d::Identity();
    double inclination_deg = 0.0;          // the field's dip the poses agree on
    double inclination_scatter_deg = 0.0;  // RMS of each pose's dip about it: the quality
    double angle_from_identity_deg = 0.0;  // how far the mount is from parallel axes
    // "rotated 90 degrees about z", "turned over about x": a whole-quarter mount, in words;
    // empty when the axes are parallel to within a few degrees.
    std::string mount_in_words;
};
// field_ut: calibrated fields; specific_force_g: calibrated accelerometer readings (its own
// frame), one per pose. Throws FitError for fewer than six poses or poses that do not span
// enough directions.
AlignmentFit fit_alignment(std::span<const Eigen::Vector3d> field_ut, std::span<const Eigen::Vector3d> specific_force_g);

namespace accel_detail {

// The 24 proper rotations that map the axes onto the axes (signed permutations of determinant
// +1), each once: the whole-quarter mounts the alignment search starts from and names.
std::vector<Eigen::Matrix3d> quarter_rotations();

// accel_mount_in_words for a proper rotation, without the nearest-rotation step (whose SVD
// rounds differently from one machine to the next): the nearest whole-quarter mount in words
// and how far from it, "" for parallel axes.
std::string rotation_in_words(const Eigen::Matrix3d& rotation);

}  // namespace accel_detail

}  // namespace magcald
