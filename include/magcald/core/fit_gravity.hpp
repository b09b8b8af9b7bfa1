// The `gravity` method: a full calibration without a square brick, for a body that carries an
// accelerometer: a free rotation and at least six still poses in different directions. Pure.
//
// 1. The accelerometer, from the poses alone (each reads 1 g of gravity, whatever the side up):
//    the ellipsoid |S (a - o)| = 1 g by Levenberg-Marquardt. An ellipsoid fixes S only up to a
//    rotation; S is taken lower-triangular, so the corrected frame is the accelerometer's own:
//    x along its x axis' sensitivity, y in the plane of its x and y axes. That frame is the body
//    frame of the whole calibration: without a brick nothing else names the body's axes.
// 2. The magnetometer's ellipsoid (fit_ellipsoid.hpp) over the free-rotation rows and the poses'
//    means: offset and shape, the field up to a rotation.
// 3. The rotation between the two (fit_alignment, MAG.I.CAL): after both fits the angle between
//    gravity and the field is the same in every pose.
// The calibration is corrected = R^T M_e (raw - o), the field in the accelerometer's frame, and
// the accelerometer's own calibration goes with it. A heading is then the accelerometer's x
// axis' heading: an accelerometer soldered askew on its board turns every heading by the same
// angle (a yaw trim, [Sensor] MountRotation, removes it; the brick's methods measure it).
#pragma once

#include "magcald/core/accel_calibration.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/robust_least_squares.hpp"
#include "magcald/core/samples.hpp"

#include <Eigen/Core>

#include <array>
#include <span>
#include <string>
#include <vector>

namespace magcald {

inline constexpr int kMinGravityPoses = 6;
// From this many poses the accelerometer's cross-axis terms are fitted too (nine unknowns, and
// some poses over to show the noise); with fewer, offset and scale only.
inline constexpr int kMinPosesForCrossAxis = 10;
// What `calibrate` asks for: the six sides and six more between them.
inline constexpr int kRecommendedGravityPoses = 12;
// A pose whose gravity direction is this close to an earlier pose's adds almost nothing.
inline constexpr double kMinPoseSeparationDeg = 20.0;

// One still pose: the mean of its readings.
struct StillPose {
    int number = 0;  // as in the samples' pose column
    int readings = 0;
    Eigen::Vector3d mean_raw_ut = Eigen::Vector3d::Zero();
    Eigen::Vector3d mean_raw_g = Eigen::Vector3d::Zero();
};

// The poses in `samples` (rows with a pose number and a finite accelerometer reading, no face),
// in the order their numbers first appear; saturated or non-finite magnetometer rows left out.
std::vector<StillPose> still_poses_of(const Samples& samples, double gain_lsb_per_gauss);

// Which gravity directions the poses have shown: the six sides up (+x .. -z, a pose within
// 35 degrees of one) and the eight corners between them (within 30 degrees of a diagonal), seen
// in the raw readings. The six sides pin offset and scale; edges or corners the cross-axis.
struct GravityCoverage {
    std::array<bool, 6> sides{};  // in kAllFaces order
    int corners = 0;              // of 8
    bool complete() const;        // every side and at least two corners
    // "+x up, -y up and 2 corners" (what is still missing), or empty when complete.
    std::string missing_words() const;
};
GravityCoverage gravity_coverage(std::span<const Eigen::Vector3d> raw_g);

// The accelerometer from still poses (raw g, averaged), step 1 above. rms_residual_g is the
// RMS of | |corrected| - 1 g |. Throws FitError naming what is wrong: too few poses, a mean far
// from 1 g (the body moved), directions that leave the fit free (naming the sides still
// missing), scales far from 1, a residual too large for a still body.
AccelFit fit_accel_poses(std::span<const Eigen::Vector3d> mean_raw_g);

namespace gravity_detail {
// That fit's problem: | S (a_i - o) | - 1 for each pose mean a_i, over the offset o then S's
// entries (lower triangular with the cross axis, else its diagonal), with its Jacobian.
LeastSquaresProblem pose_magnitude_problem(std::span<const Eigen::Vector3d> mean_raw_g, bool cross_axis);
// The tilt error (degrees, RMS over the cube's 26 side, edge and corner directions) that the
// fit's parameters p leave with covariance sigma^2 normal^-1: the fit's expected_tilt_error_deg.
double expected_tilt_error_deg(const Eigen::VectorXd& p, bool cross_axis, const Eigen::MatrixXd& normal, double sigma);
}  // namespace gravity_detail

// The whole method. Face rows are ignored (they are the brick's). Quality: as for the ellipsoid
// over the free rows, plus vertical_field_ut (the mean of the poses' field along their
// vertical), mount_rotation_deg (the magnetometer's rotation against the accelerometer) and an
// expected heading error that adds the alignment's and the tilt's uncertainty. The result's
// accel holds the accelerometer's calibration without its model (the caller names the chip).
// Throws FitError prefixed with the stage that refused.
Calibration fit_gravity(const Samples& samples, const FitOptions& options = {});

}  // namespace magcald
