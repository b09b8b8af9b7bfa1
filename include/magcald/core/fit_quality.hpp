// The figures every fit reports in the same terms (field-strength spread, coverage, rejected
// readings, expected heading error, mounting rotation). Pure math.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/samples.hpp"

#include <Eigen/Core>
#include <array>
#include <optional>
#include <span>
#include <vector>

namespace magcald {

// Inclination assumed for the expected heading error where the data hold no gravity reference
// (the ellipsoid) and FitOptions::expected_inclination_deg is not given: mid-latitudes, where
// most users are (London 66, New York 66, Tokyo 50 degrees).
inline constexpr double kAssumedInclinationDeg = 60.0;

// The RMS heading error over level headings that the uncertainty of a calibration fitted to
// these readings leaves, from the linear model r = A b + o + n with noise sigma per axis:
// fitting [A o] row by row from readings at field vectors b_i gives each row the covariance
// sigma^2 (X^T X)^-1 with X = [b_i^T 1]; a level reading at b then errs across the horizontal
// by sigma^2 q(b), q(b) = [b; 1]^T (X^T X)^-1 [b; 1], which is sigma^2 q / H^2 in heading. The
// result is (sigma / H) sqrt(mean q) over level headings every 5 degrees, in degrees. With the
// true field vectors and noise this is the noise-limited bound of a protocol (the best any fit
// can do knowing every orientation); with the corrected readings and the residual scale it is
// the estimate a fit reports. `field_vectors` and sigma share a unit with horizontal/vertical
// (vertical signed, negative where the field dips down). Infinite when the readings do not
// span the model.
double expected_heading_error_deg(std::span<const Eigen::Vector3d> field_vectors, double sigma,
                                  double horizontal, double vertical);

// The rotation part R of the sensor's distortion A = R P (P symmetric positive definite: gains,
// soft iron, the symmetric part of non-orthogonality), from a body-frame calibration matrix
// M = k A^-1: how the sensor package is turned against the body, as a rotation vector in
// degrees (the sim's ErrorBudget::mount_rotation_deg when that is its only error).
Eigen::Vector3d mount_rotation_deg(const Eigen::Matrix3d& calibration_matrix);

// The expected heading error of a gravity-referenced calibration (seed, six-face, hybrid) over
// its face rows: the field's vertical part is the mean of the corrected readings along each
// face's up axis, sigma the larger of `noise_ut` and the RMS field-strength residual (which
// holds what the model leaves unexplained, not only noise).
double face_rows_heading_error_deg(const Calibration& cal, const Samples& samples, double noise_ut);

// The ellipsoid has no gravity reference: it cannot know the vertical (nor which way is up).
inline bool knows_the_vertical(const Calibration& cal) { return cal.method != CalibrationMethod::Ellipsoid; }

// The RMS heading error of a mirror image (headings psi read as c - psi): the wrapped 2 psi
// over every heading, 360 / sqrt(12) degrees.
inline constexpr double kMirroredHeadingErrorDeg = 103.923;
// Inclinations this close to zero do not tell which way the vertical field points.
inline constexpr double kMinInclinationForSignDeg = 5.0;

// How far the faces' circles disagree, as heading error (degrees). In the corrected frame each
// face's readings (position means for labelled turns) should lie on one circle about the up
// axis: centred on it, at the common radius H and height V, every reading at that height. Per
// face, the circle's centre off the axis, its radius off the faces' mean, and the scatter of
// its height (a tip, as the in-plane shift V / H times it, counted for the share of the turn it
// lasted) are summed in quadrature less what the noise explains and taken over H; added to that,
// the x and y faces' heights apart, as the scale error they are. What a half-turn made short, a
// tip during a turn, or a brick moved near steel leave, which the field strength alone hides.
// Zero without face rows. `worst`, when given, is set to the face that adds most, if any adds.
double faces_heading_error_deg(const Calibration& cal, const Samples& samples, double noise_ut,
                               std::optional<Quality::EstimateParts::FaceFinding>* worst = nullptr);

// Every fit's last step: the honest estimate. The fit has set expected_heading_error_deg to
// its own uncertainty; this adds, as independent errors, the field strength's spread beyond the
// noise (a share e of the field, e radians) and the faces' disagreement, and checks the vertical
// field's sign against `inclination_deg` (the place's, positive down) when known: a mirrored
// calibration is expected to err by kMirroredHeadingErrorDeg. Fills estimate_parts.
void finish_heading_error_estimate(Calibration& cal, const Samples& samples, std::optional<double> inclination_deg);

// Direction coverage (0..100) of the corrected readings, over the sphere_coverage cells.
double corrected_coverage_percent(const Calibration& cal, const Samples& samples);

namespace fit_quality_detail {

// A point of a face's turn in the corrected frame: one reading, or a position's mean of several.
struct FacePoint {
    Eigen::Vector3d ut;
    int readings = 0;
};

struct FaceCircle {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // across the up axis
    double radius = 0.0;
    double height = 0.0;              // mean reading along the up axis, signed as the face
    double height_tilt_sq = 0.0;      // its variance beyond the noise
    double tipped_share = 1.0;        // of the readings, those off the level (a tip's share of the turn)
    int readings = 0;
};

// The circle through a face's points about its up axis: the midpoint of two positions, else an
// algebraic (Kasa) circle fit, which is exact for points on a circle and needs no start. The
// height's variance beyond the noise (the noise from the steps between neighbours for ten or
// more single readings in time order, else `noise_ut`) and the share of points off the median
// height by more than three noise sigmas are a tip's. None for fewer than two points.
std::optional<FaceCircle> face_circle(const std::vector<FacePoint>& points, Face face, double noise_ut);

// faces_heading_error_deg's `worst`: of the faces' squares `face_sq` (kAllFaces order, their
// sum with the scale term `total`), the face that adds most, with its opposite when that adds at
// least half as much (the two told together: their shares summed, their centre and radius
// figures averaged, the larger tip); none when no face adds.
std::optional<Quality::EstimateParts::FaceFinding> worst_face(
    const std::array<double, 6>& face_sq, std::array<Quality::EstimateParts::FaceFinding, 6> finding, double total);

}  // namespace fit_quality_detail

}  // namespace magcald
