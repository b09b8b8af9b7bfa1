// The `hybrid` method: a full calibration (gains, non-orthogonality, soft iron, offset and the
// sensor's mounting rotation) without an accelerometer, from one sample set holding both
// free-rotation rows (empty face) and face rows (the paper's positions or whole turns). Pure.
//
// 1. The ellipsoid (fit_ellipsoid.hpp) over all rows gives offset and shape: c = M_e (r - o)
//    is the field up to an unknown rotation Q, c = k Q h.
// 2. The face rows are the gravity reference: on face f (up axis u_f in the body) the brick
//    turns about the surface normal, which is u_f, so u_f . h is the same on every row of the
//    face even on a tilted surface and whatever the turn angles. The face centroids, about
//    V_f Q u_f, give Q by Procrustes (the sign of V decided by the better alignment).
// 3. One joint Levenberg-Marquardt over all rows with a Huber loss: parameters M (full 3x3),
//    o and one vertical component V_f per face. Each reading's error is split into the
//    directions the model pins: |c| - F on free rows; u_f . c - V_f and the radius across
//    u_f, |c_perp| - sqrt(F^2 - V_f^2), on face rows (only the turn angle stays free). Pairs
//    of labelled positions 180 degrees apart add their midpoint's distance from the axis,
//    weighted by its uncertainty (noise and kAssumedTurnImprecisionDeg): with two positions a
//    face the rows alone leave the rotation about each chord free. Outliers are rejected and
//    counted (a pair with a bad turn too, though only readings count in rejected_count).
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/robust_least_squares.hpp"
#include "magcald/core/samples.hpp"

namespace magcald {

// Of the joint fit's scaled normal matrix: beyond this the face rows do not pin the rotation.
inline constexpr double kMaxHybridCondition = 1e7;
// How far (1 sigma) a person's "turn 180 degrees" is taken to miss, for the weight of a
// position pair's midpoint.
inline constexpr double kAssumedTurnImprecisionDeg = 2.0;

// Throws FitError when a kind of row is missing, fewer than two body axes have a turned face,
// or the ellipsoid stage refuses (its message, prefixed). Quality as for the ellipsoid, plus
// vertical_field_ut (mean V_f) and mount_rotation_deg.
Calibration fit_hybrid(const Samples& samples, const FitOptions& options = {});

namespace hybrid_detail {

// Two labelled positions 180 degrees apart on one face. With the ellipsoid's offset their
// midpoint lies on the face's axis, off it only by H sin(t/2) for a turn t off 180: the one
// thing that pins the rotation about the chord between them (the rows alone allow any turn).
struct PositionPair {
    Face face = Face::PlusZ;
    Eigen::Vector3d midpoint_ut = Eigen::Vector3d::Zero();  // raw space
    int readings = 0;                                        // in both positions
    double weight = 1.0;  // row noise / midpoint uncertainty, so its residuals weigh like rows
};

// A pair's two residuals, from r[k] on (k moves past them): weight * (M (midpoint - o))_j for
// the two axes j across the face's up axis, in order; and, given a Jacobian, their rows over
// the joint parameters (M's rows 0..8, then o 9..11).
void add_pair_residuals(const PositionPair& pair, const Eigen::Matrix3d& m, const Eigen::Vector3d& o,
                        Eigen::VectorXd& r, Jacobian* j, Eigen::Index& k);

// The joint fit's problem over `samples` (counts at `gain_lsb_per_gauss`) for a field of
// `field_ut`: the residuals above for every row and every labelled position pair (each pair of
// weight `pair_weight`), with their Jacobian. Its parameters are M row-major (9), o (3), then
// one V per face that has rows, in kAllFaces order. The problem owns what it refers to.
LeastSquaresProblem joint_problem_of(const Samples& samples, double gain_lsb_per_gauss, double field_ut,
                                     double pair_weight);

// The weight of a position pair's midpoint rows: one reading's noise sigma over the midpoint's
// uncertainty across the axis, sqrt(sigma^2 / n + (H t / 2)^2), for n readings in both
// positions, the horizontal field H and a turn that misses 180 degrees by
// t = kAssumedTurnImprecisionDeg. So its residuals weigh like a reading's.
double pair_weight(double sigma_ut, int readings, double horizontal_ut);

// The RMS heading error over level headings (every 5 degrees) that the fit's covariance
// sigma^2 N^-1 implies, in degrees. A level reading of body field b = (H cos psi, H sin psi, V)
// is r - o = M^-1 b; errors dM, do move the corrected field by dh = dM (r - o) - M do, and the
// heading by (b_x dh_y - b_y dh_x) / H^2, a linear form g in the twelve parameters (M's rows,
// then o): variance g^T C g. Unlike the linear-model estimate this sees how weakly the face
// rows pin the rotation (two positions a face lean on their midpoints, weighted by the assumed
// turn imprecision). Infinite without a horizontal field.
double covariance_heading_error_deg(const Eigen::MatrixXd& normal, double sigma, const Eigen::Matrix3d& m,
                                    double horizontal, double vertical);

}  // namespace hybrid_detail

}  // namespace magcald
