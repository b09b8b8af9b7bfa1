// The verdict at the end of `magcald calibrate`: what the quality figures mean for the
// heading, in words a maker understands (pure, no I/O).
#pragma once

#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/core/calibration.hpp"

#include <span>
#include <string>
#include <vector>

namespace magcald::cli {

struct Verdict {
    enum class Level { Good, Acceptable, Redo };
    Level level = Level::Redo;
    // Heading error (RMS, degrees) from the distortion the calibration leaves: the spread of
    // the corrected field strength, less the part the noise explains.
    double distortion_heading_rms_deg = 0.0;
    // What the verdict follows: that distortion and the fit's own uncertainty (the file's
    // ExpectedHeadingErrorDeg: what the spread cannot show), added as independent errors.
    double predicted_heading_rms_deg = 0.0;
    // Heading jitter of one reading (RMS, degrees): noise over the horizontal field.
    double jitter_deg = 0.0;
    double horizontal_field_ut = 0.0;
    std::vector<std::string> reasons;  // why, one sentence each
    // The faces the reasons name to redo (one, or one and its opposite); empty when none is to
    // blame more than the others.
    std::vector<Face> faces_to_redo;
};

inline constexpr double kGoodHeadingDeg = 1.0;
inline constexpr double kAcceptableHeadingDeg = 3.0;

Verdict judge_calibration(const Calibration& cal);

// How far the fit found the sensor turned in the body: the length of its mounting rotation
// vector (Quality::mount_rotation_deg), degrees.
double mount_angle_deg(const Quality& quality);

std::string_view level_name(Verdict::Level level);  // "good" / "acceptable" / "redo"

// Degrees of heading error for a message: "0.42", or "under 0.01" (never "about 0.00": no
// calibration is exact, and a rounded zero reads as if it were).
std::string format_heading_error(double deg);
// The same with "about " before a figure: "about 0.42", "under 0.01".
std::string about_heading_error(double deg);

// The matrix, offset, quality figures and the verdict, as lines for the screen.
std::string format_report(const Calibration& cal, const Verdict& verdict);

// The accelerometer's six-position calibration from the faces' mean readings (accel_poses_of),
// into `cal`; the words for the report (residual, expected tilt error, a mount a quarter turn
// or more off). A refusal leaves `cal` without an accelerometer part, says why, and leaves the
// magnetometer's calibration as it is. `calibrate` and `fit` both report through it.
std::string calibrate_accelerometer(std::span<const AccelPose> poses, AccelModel model, Calibration& cal);

// The gyroscope's bias recorded, for the report: "Gyroscope bias 0.512 -1.234 0.056 deg/s at
// 25.3 C (...)", with how long it was held still and how little it moved.
std::string describe_gyro_bias(const GyroBias& bias, const GyroBiasMeasurement& measured);

}  // namespace magcald::cli
