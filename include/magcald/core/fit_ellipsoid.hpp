// The free-rotation calibration (`ellipsoid`): offset plus a full symmetric soft-iron matrix
// from readings taken in all directions, with no face and no gravity reference. Pure math.
//
// The readings r = A h + o + n lie on an ellipsoid; with M symmetric positive definite and
// |M (r - o)| = const, M A is a rotation, so corrected = M (r - o) is the field up to that
// rotation: gains, non-orthogonality, soft iron and offset are removed, the sensor's rotation
// against the body is not. A residual tilt of e degrees then costs about e tan(inclination)
// degrees of heading; only a gravity reference (the hybrid's face rows) removes it.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/robust_least_squares.hpp"
#include "magcald/core/samples.hpp"

#include <Eigen/Core>
#include <vector>

namespace magcald {

// The limits the ellipsoid refuses beyond (FitError names the limit and the figure).
inline constexpr int kMinEllipsoidReadings = 60;          // nine unknowns and outlier rejection
// Thinnest against widest spread of the raw readings: a full sphere is 100 %, a hemisphere
// 50 %, a sphere squashed 4 : 1 (kMaxShapeCondition) 25 %; a turn about one axis is a flat
// circle, thickened only by drift (the real wind-vane recording: 11 %).
inline constexpr double kMinThicknessPercent = 15.0;
inline constexpr double kMinCoveragePercent = 60.0;        // of the direction sphere's cells
inline constexpr double kMaxEllipsoidSpreadPercent = 5.0;  // field-strength spread after the fit
inline constexpr double kMaxShapeCondition = 4.0;          // largest / smallest axis of the soft-iron matrix
inline constexpr double kMaxEllipsoidCondition = 1e5;      // of the fit's scaled normal matrix

// An ellipsoid found in a set of readings: corrected = matrix (raw_ut - offset_ut).
struct EllipsoidShape {
    Eigen::Vector3d offset_ut = Eigen::Vector3d::Zero();
    Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();  // symmetric positive definite
    double field_ut = 0.0;           // |corrected| the matrix is scaled to (expected field or data mean)
    std::vector<bool> inlier;        // per point given
    int rejected = 0;
    double sigma_ut = 0.0;           // robust scale of the field-strength residuals, corrected units
    double coverage_percent = 0.0;   // of the corrected inliers' directions
    double spread_percent = 0.0;     // of the corrected inliers' field strength
    double condition = 0.0;          // scaled normal-matrix condition number at the solution
};

// Algebraic quadric start, then Levenberg-Marquardt on the field-strength residual
// |M (r - o)| - R under a Huber loss, rejecting readings beyond RobustFitOptions::reject_sigmas.
// Points in uT; `noise_floor_ut` is the smallest noise believed (rounding). Throws FitError
// when the limits above say the points cannot support the fit.
EllipsoidShape fit_ellipsoid_shape(const std::vector<Eigen::Vector3d>& points_ut, double noise_floor_ut,
                                   const FitOptions& options);

// The same fit without the limits on coverage, conditioning and spread: what a live view
// needs while the readings are still coming (calibrate's map shows the directions as this
// shape sees them, so its coverage is the figure a refusal names). Throws FitError only where
// no shape can be had at all: too few readings, readings in one plane, no convergence.
EllipsoidShape estimate_ellipsoid_shape(const std::vector<Eigen::Vector3d>& points_ut, double noise_floor_ut,
                                        const FitOptions& options);
// The limits fit_ellipsoid_shape applies to an estimate: throws FitError naming the first
// one it fails (coverage first).
void check_ellipsoid_shape(const EllipsoidShape& shape);
// Its two halves. Pinned: the conditioning and the spread, every limit but coverage; a shape
// that passes gives the readings' own directions even before it has seen the whole sphere.
void check_ellipsoid_shape_pinned(const EllipsoidShape& shape);
void check_ellipsoid_coverage(const EllipsoidShape& shape);
// The smallest noise the ellipsoid believes (rounding to counts), uT.
double ellipsoid_noise_floor_ut(const FitOptions& options);

namespace ellipsoid_detail {

// An ellipsoid as a quadric: (r - centre)^T shape (r - centre) = 1.
struct Quadric {
    Eigen::Vector3d centre;
    Eigen::Matrix3d shape;
};

// The fit's start, in the readings' own units: the general quadric through the points (the
// smallest eigenvector of its scatter), exact for readings on an ellipsoid; a sphere where the
// quadric is no ellipsoid (too little of it seen). The refinement then corrects a poor start,
// so only this states that the start is right.
Quadric algebraic_start(const std::vector<Eigen::Vector3d>& points);

// The refinement's nine parameters: the offset, then the symmetric matrix's m00 m11 m22 m01
// m02 m12; each is the other's inverse on a symmetric matrix.
Eigen::VectorXd parameters_from(const Eigen::Vector3d& offset, const Eigen::Matrix3d& m);
Eigen::Matrix3d symmetric_from(const Eigen::VectorXd& parameters);

// The refinement's residuals over those parameters: |M (r_i - o)| - radius for each point, and
// their analytic Jacobian. The problem refers to `points`, which must outlive it.
LeastSquaresProblem field_strength_problem(const std::vector<Eigen::Vector3d>& points, double radius);

}  // namespace ellipsoid_detail

// The free-rotation rows (empty face) of `samples` and their readings in uT: what the
// ellipsoid is fitted to (the `ellipsoid` and `gravity` methods alike).
struct FreeRows {
    Samples rows;
    std::vector<Eigen::Vector3d> points_ut;
};
FreeRows free_rows_of(const Samples& samples, double gain_lsb_per_gauss);

// The shape's inliers among `free` and their readings through `cal` (corrected, uT); sets
// cal.quality from them: evaluate_quality, then the shape's noise, rejected count and coverage.
struct ShapeInliers {
    Samples rows;
    std::vector<Eigen::Vector3d> corrected_ut;
};
ShapeInliers set_shape_quality(Calibration& cal, const EllipsoidShape& shape, const FreeRows& free);

// The `ellipsoid` calibration of a shape fitted to `free`'s readings (checked or not):
// matrix, offset and its quality (set_shape_quality and the expected heading error).
Calibration ellipsoid_calibration(const EllipsoidShape& shape, const FreeRows& free, const FitOptions& options);

// The `ellipsoid` method over the free-rotation rows (empty face) of `samples`; face rows are
// ignored. Quality: spread, coverage, rejected count and expected heading error over the
// inliers; sample_count counts the inliers; vertical field and mount rotation stay 0.
Calibration fit_ellipsoid(const Samples& samples, const FitOptions& options = {});

}  // namespace magcald
