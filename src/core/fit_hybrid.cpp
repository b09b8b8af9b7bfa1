#include "magcald/core/fit_hybrid.hpp"

#include "magcald/core/dense_solvers.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/robust_least_squares.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <set>

#include <fmt/format.h>

namespace magcald {
namespace {

using hybrid_detail::PositionPair;

// A face counts as turned when its readings spread over at least this share of the field.
constexpr double kMinFaceSpread = 0.2;

struct Rows {
    std::vector<Eigen::Vector3d> points_ut;   // every row
    std::vector<std::optional<Face>> face;    // per row
    std::array<int, 6> face_rows{};           // rows per face
    int free_rows = 0;
};

Rows split_rows(const Samples& samples, double to_ut) {
    Rows rows;
    rows.points_ut.reserve(samples.size());  // exactly: a read past the last row is past the allocation
    rows.face.reserve(samples.size());
    for (const Sample& s : samples) {
        rows.points_ut.push_back(s.raw * to_ut);
        rows.face.push_back(s.face);
        if (s.face) ++rows.face_rows[static_cast<std::size_t>(*s.face)];
        else ++rows.free_rows;
    }
    return rows;
}

// The body axes the faces name (0 x, 1 y, 2 z), in order.
std::set<int> axes_of(const std::vector<Face>& faces) {
    std::set<int> axes;
    for (Face face : faces) axes.insert(face_axis(face));
    return axes;
}

// Each face that is present must have been turned (its rows must not all be one position),
// and the turned faces must name at least two body axes, or the rotation about the one axis
// stays free. Returns the faces used.
std::vector<Face> turned_faces(const Rows& rows, double field_ut) {
    std::vector<Face> faces;
    for (Face face : kAllFaces) {
        if (rows.face_rows[static_cast<std::size_t>(face)] == 0) continue;
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
        for (std::size_t i = 0; i < rows.points_ut.size(); ++i) {
            if (rows.face[i] != face) continue;
            lo = lo.cwiseMin(rows.points_ut[i]);
            hi = hi.cwiseMax(rows.points_ut[i]);
        }
        if ((hi - lo).norm() < kMinFaceSpread * field_ut)
            throw FitError(fmt::format("hybrid: face {} was not turned (its readings span {:.3g} uT, under {:.0f} % of "
                                       "the field): record turn 0 and turn 180, or a whole turn",
                                       face_name(face), (hi - lo).norm(), 100.0 * kMinFaceSpread));
        faces.push_back(face);
    }
    const std::set<int> axes = axes_of(faces);
    if (axes.size() < 2)
        throw FitError(fmt::format("hybrid: the face rows name {} body axis (need faces on at least two axes, better "
                                   "all six faces), so the rotation about it is not fixed",
                                   axes.size()));
    return faces;
}

Eigen::Vector3d up_axis(Face face) { return face_sign(face) * Eigen::Vector3d::Unit(face_axis(face)); }

constexpr std::array<char, 3> kAxisLetters{'x', 'y', 'z'};

// Kabsch: the rotation Q maximising trace(Q^T B), B = sum b_f a_f^T.
Eigen::Matrix3d best_rotation(const Eigen::Matrix3d& b) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Vector3d d(1.0, 1.0, (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0);
    return svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
}

// Faces on two axes only, and no dip to tell the two rotations apart: say so, and both ways out.
[[noreturn]] void refuse_two_axes(const std::set<int>& axes, std::optional<double> inclination_deg) {
    int missing = 0;
    while (axes.count(missing) > 0) ++missing;
    throw FitError(fmt::format(
        "hybrid: the faces lie on the {0} and {1} axes only, and these cannot tell the sensor turned 180 degrees "
        "about {2} from a field dipping the other way (every heading would be mirrored if it guessed wrong): record "
        "a face on the {2} axis (+{2} or -{2}), or give the place (--latitude and --longitude, or [Location] in the "
        "configuration) so that the field's dip decides{3}",
        kAxisLetters[*axes.begin()], kAxisLetters[*axes.rbegin()], kAxisLetters[missing],
        inclination_deg ? fmt::format(" (here the dip is {:.1f} degrees, too near level to decide)", *inclination_deg)
                        : std::string()));
}

// The rotation Q with face centroids m_f ~ V Q u_f. V's sign is unknown (it is negative where
// the field dips down): try both and keep the better aligned. With faces on all three axes the
// two differ (B = V Q D with D of full rank: det B has the sign of V). With faces on two axes
// only, D has rank 2 and the pair (Q, V) cannot be told from (Q turned 180 degrees about the
// third axis, -V): every centroid is the same, so the scores tie exactly and either pick may
// mirror every heading. Then only the place's dip decides; without it the fit refuses.
Eigen::Matrix3d ellipsoid_to_body_start(const Rows& rows, const std::vector<bool>& inlier, const Eigen::Matrix3d& m,
                                        const Eigen::Vector3d& o, const std::vector<Face>& faces,
                                        std::optional<double> expected_inclination_deg) {
    std::array<Eigen::Vector3d, 6> sum;
    sum.fill(Eigen::Vector3d::Zero());
    std::array<int, 6> count{};
    for (std::size_t i = 0; i < rows.points_ut.size(); ++i) {
        if (!rows.face[i] || !inlier[i]) continue;
        const auto f = static_cast<std::size_t>(*rows.face[i]);
        sum[f] += m * (rows.points_ut[i] - o);
        ++count[f];
    }
    Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
    for (Face face : kAllFaces) {
        const auto f = static_cast<std::size_t>(face);
        if (count[f] > 0) b += (sum[f] / count[f]) * up_axis(face).transpose();
    }
    const Eigen::Matrix3d q_plus = best_rotation(b), q_minus = best_rotation(-b);  // V > 0, V < 0
    const std::set<int> axes = axes_of(faces);
    if (axes.size() == 3)
        return (q_plus.transpose() * b).trace() >= (q_minus.transpose() * -b).trace() ? q_plus : q_minus;
    if (!expected_inclination_deg || std::abs(*expected_inclination_deg) < kMinInclinationForSignDeg)
        refuse_two_axes(axes, expected_inclination_deg);
    // World z up: a field dipping down (positive inclination) has a negative vertical part.
    return *expected_inclination_deg > 0.0 ? q_minus : q_plus;
}

// Parameters: M row-major (9), o (3), then V_f for each face used.
struct JointLayout {
    std::array<int, 6> v_index{-1, -1, -1, -1, -1, -1};
    int count = 12;
};

JointLayout layout_for(const std::vector<Face>& faces) {
    JointLayout layout;
    for (Face face : faces) layout.v_index[static_cast<std::size_t>(face)] = layout.count++;
    return layout;
}

Eigen::Matrix3d matrix_of(const Eigen::VectorXd& p) {
    Eigen::Matrix3d m;
    m << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
    return m;
}

struct LabelledPosition {
    Face face;
    double turn_deg;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
};

std::vector<PositionPair> position_pairs(const Samples& samples, const Rows& rows) {
    std::vector<LabelledPosition> positions;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        if (!samples[i].face || !samples[i].turn_deg) continue;
        auto it = std::find_if(positions.begin(), positions.end(), [&](const LabelledPosition& p) {
            return p.face == *samples[i].face && turn_distance_deg(p.turn_deg, *samples[i].turn_deg) <= kPositionToleranceDeg;
        });
        if (it == positions.end()) it = positions.insert(positions.end(), LabelledPosition{*samples[i].face, *samples[i].turn_deg});
        it->sum += rows.points_ut[i];
        ++it->count;
    }
    std::vector<PositionPair> pairs;
    for (std::size_t a = 0; a < positions.size(); ++a)
        for (std::size_t b = a + 1; b < positions.size(); ++b) {
            const LabelledPosition &p = positions[a], &q = positions[b];
            if (p.face != q.face || std::abs(turn_distance_deg(p.turn_deg, q.turn_deg) - 180.0) > kPositionToleranceDeg) continue;
            pairs.push_back({p.face, (p.sum / p.count + q.sum / q.count) / 2.0, p.count + q.count, 1.0});
        }
    return pairs;
}

void weigh_pairs(std::vector<PositionPair>& pairs, double sigma, double horizontal) {
    for (PositionPair& pair : pairs) pair.weight = hybrid_detail::pair_weight(sigma, pair.readings, horizontal);
}

// Residuals, each with the noise of one reading along one direction (c = M (r - o)):
//   free rows:  |c| - F                                   (the field's strength)
//   face rows:  s c_a - V_f                               (along the up axis a, sign s)
//               |c without its a part| - sqrt(F^2 - V_f^2) (across it, in the turn's plane)
//   pairs:      weight * (M (midpoint - o))_j, j != a      (the midpoint on the axis)
// Only the turn angle of a row and the orientation of a free row are left free, as they are.
struct JointProblemData {
    const Rows* rows;
    const std::vector<PositionPair>* pairs;
    JointLayout layout;
    double field_ut;
};

void add_row_residuals(const JointProblemData& data, std::size_t i, const Eigen::Matrix3d& m, const Eigen::Vector3d& o,
                       const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j, Eigen::Index& k) {
    const Rows& rows = *data.rows;
    const Eigen::Vector3d d = rows.points_ut[i] - o;
    const Eigen::Vector3d c = m * d;
    if (!rows.face[i]) {
        const double length = c.norm();
        r[k] = length - data.field_ut;
        if (j) {
            const Eigen::Vector3d u = length > 0.0 ? Eigen::Vector3d(c / length) : Eigen::Vector3d::Zero();
            for (int row = 0; row < 3; ++row) j->block<1, 3>(k, 3 * row) = u[row] * d.transpose();
            j->block<1, 3>(k, 9) = -(m.transpose() * u).transpose();
        }
        ++k;
        return;
    }
    const int axis = face_axis(*rows.face[i]);
    const double sign = face_sign(*rows.face[i]);
    const int v = data.layout.v_index[static_cast<std::size_t>(*rows.face[i])];
    r[k] = sign * c[axis] - p[v];
    if (j) {
        j->block<1, 3>(k, 3 * axis) = sign * d.transpose();
        j->block<1, 3>(k, 9) = -sign * m.row(axis);
        (*j)(k, v) = -1.0;
    }
    ++k;
    Eigen::Vector3d across = c;
    across[axis] = 0.0;
    const double length = across.norm();
    const double radius = std::sqrt(std::max(data.field_ut * data.field_ut - p[v] * p[v], 1e-12 * data.field_ut * data.field_ut));
    r[k] = length - radius;
    if (j) {
        const Eigen::Vector3d w = length > 0.0 ? Eigen::Vector3d(across / length) : Eigen::Vector3d::Zero();
        for (int row = 0; row < 3; ++row)
            if (row != axis) j->block<1, 3>(k, 3 * row) = w[row] * d.transpose();
        j->block<1, 3>(k, 9) = -(m.transpose() * w).transpose();
        (*j)(k, v) = p[v] / radius;
    }
    ++k;
}

LeastSquaresProblem joint_problem(const JointProblemData& data) {
    const Rows& rows = *data.rows;
    LeastSquaresProblem problem;
    problem.reading_count = static_cast<int>(rows.points_ut.size() + data.pairs->size());
    for (std::size_t i = 0; i < rows.points_ut.size(); ++i)
        for (int n = rows.face[i] ? 2 : 1; n > 0; --n) problem.reading_of_residual.push_back(static_cast<int>(i));
    for (std::size_t k = 0; k < data.pairs->size(); ++k)
        for (int n = 0; n < 2; ++n) problem.reading_of_residual.push_back(static_cast<int>(rows.points_ut.size() + k));
    const auto total = static_cast<Eigen::Index>(problem.reading_of_residual.size());
    problem.evaluate = [data, total](const Eigen::VectorXd& p, Eigen::VectorXd& r, Jacobian* j) {
        const Eigen::Matrix3d m = matrix_of(p);
        const Eigen::Vector3d o = p.segment<3>(9);
        r.resize(total);
        if (j) j->setZero(total, data.layout.count);
        Eigen::Index k = 0;
        for (std::size_t i = 0; i < data.rows->points_ut.size(); ++i) add_row_residuals(data, i, m, o, p, r, j, k);
        for (const PositionPair& pair : *data.pairs) hybrid_detail::add_pair_residuals(pair, m, o, r, j, k);
    };
    return problem;
}

Eigen::VectorXd joint_start(const Rows& rows, const std::vector<bool>& inlier, const Eigen::Matrix3d& m,
                            const Eigen::Vector3d& o, const JointLayout& layout) {
    Eigen::VectorXd p = Eigen::VectorXd::Zero(layout.count);
    for (int row = 0; row < 3; ++row) p.segment<3>(3 * row) = m.row(row).transpose();
    p.segment<3>(9) = o;
    std::array<int, 6> count{};
    for (std::size_t i = 0; i < rows.points_ut.size(); ++i) {
        if (!rows.face[i] || !inlier[i]) continue;
        const auto f = static_cast<std::size_t>(*rows.face[i]);
        p[layout.v_index[f]] += face_sign(*rows.face[i]) * (m * (rows.points_ut[i] - o))[face_axis(*rows.face[i])];
        ++count[f];
    }
    for (std::size_t f = 0; f < 6; ++f)
        if (layout.v_index[f] >= 0 && count[f] > 0) p[layout.v_index[f]] /= count[f];
    return p;
}

void check_rows(const Rows& rows) {
    const int face_total = static_cast<int>(rows.points_ut.size()) - rows.free_rows;
    if (rows.free_rows == 0 || face_total == 0)
        throw FitError(fmt::format("hybrid needs both kinds of rows: {} free-rotation rows (empty face) and {} face "
                                   "rows; use ellipsoid for free rows only, six-face for face rows only",
                                   rows.free_rows, face_total));
}

// A face whose every row the robust fit rejected leaves its vertical part unknown and the
// normal matrix singular: name the face (recorded, but with the field changed) rather than
// report an infinite condition and ask for faces the user did record.
void check_every_face_kept(const Rows& rows, const std::vector<bool>& inlier, const std::vector<Face>& faces) {
    std::array<int, 6> kept{};
    for (std::size_t i = 0; i < rows.points_ut.size(); ++i)
        if (rows.face[i] && inlier[i]) ++kept[static_cast<std::size_t>(*rows.face[i])];
    for (Face face : faces) {
        const auto f = static_cast<std::size_t>(face);
        if (kept[f] == 0)
            throw FitError(fmt::format("hybrid: every reading of face {} up ({} of them) was rejected as an outlier, "
                                       "off the field the other readings show: the field changed while that face "
                                       "was recorded (iron or a magnet nearby); record it again",
                                       face_name(face), rows.face_rows[f]));
    }
}

}  // namespace

void hybrid_detail::add_pair_residuals(const PositionPair& pair, const Eigen::Matrix3d& m, const Eigen::Vector3d& o,
                                       Eigen::VectorXd& r, Jacobian* j, Eigen::Index& k) {
    const Eigen::Vector3d d = pair.midpoint_ut - o;
    const Eigen::Vector3d c = m * d;
    const int axis = face_axis(pair.face);
    for (int row = 0; row < 3; ++row) {
        if (row == axis) continue;
        r[k] = pair.weight * c[row];
        if (j) {
            j->block<1, 3>(k, 3 * row) = pair.weight * d.transpose();
            j->block<1, 3>(k, 9) = -pair.weight * m.row(row);
        }
        ++k;
    }
}

LeastSquaresProblem hybrid_detail::joint_problem_of(const Samples& samples, double gain_lsb_per_gauss, double field_ut,
                                                    double pair_weight) {
    const auto rows = std::make_shared<const Rows>(split_rows(samples, 100.0 / gain_lsb_per_gauss));
    auto pairs = std::make_shared<std::vector<PositionPair>>(position_pairs(samples, *rows));
    for (PositionPair& pair : *pairs) pair.weight = pair_weight;
    std::vector<Face> faces;
    for (Face face : kAllFaces)
        if (rows->face_rows[static_cast<std::size_t>(face)] > 0) faces.push_back(face);
    LeastSquaresProblem problem = joint_problem({rows.get(), pairs.get(), layout_for(faces), field_ut});
    problem.evaluate = [inner = std::move(problem.evaluate), rows, pairs](const Eigen::VectorXd& p, Eigen::VectorXd& r,
                                                                          Jacobian* j) { inner(p, r, j); };
    return problem;
}

// The midpoint's uncertainty across the axis: noise sigma^2 (1/n1 + 1/n2) / 4 (taken as
// sigma^2 / n for n readings in both), and H t / 2 for a turn t off 180 degrees.
double hybrid_detail::pair_weight(double sigma_ut, int readings, double horizontal_ut) {
    const double turn_rad = kAssumedTurnImprecisionDeg * std::numbers::pi / 180.0;
    const double noise_sq = sigma_ut * sigma_ut / readings;
    const double turn = horizontal_ut * turn_rad / 2.0;
    return sigma_ut / std::sqrt(noise_sq + turn * turn);
}

double hybrid_detail::covariance_heading_error_deg(const Eigen::MatrixXd& normal, double sigma,
                                                  const Eigen::Matrix3d& m, double horizontal, double vertical) {
    if (!(horizontal > 0.0)) return std::numeric_limits<double>::infinity();
    const Eigen::MatrixXd covariance = sigma * sigma * dense::symmetric_inverse(normal);
    const Eigen::Matrix3d m_inverse = m.inverse();
    const double h_sq = horizontal * horizontal;
    double sum = 0.0;
    for (int step = 0; step < 72; ++step) {
        const double psi = step * 5.0 * std::numbers::pi / 180.0;
        const Eigen::Vector3d b(horizontal * std::cos(psi), horizontal * std::sin(psi), vertical);
        const Eigen::Vector3d d = m_inverse * b;
        Eigen::VectorXd g = Eigen::VectorXd::Zero(normal.rows());
        g.segment<3>(3) = b.x() * d / h_sq;   // row y of M
        g.segment<3>(0) = -b.y() * d / h_sq;  // row x of M
        g.segment<3>(9) = -(b.x() * m.row(1) - b.y() * m.row(0)).transpose() / h_sq;
        sum += g.dot(covariance * g);
    }
    return std::sqrt(sum / 72.0) * 180.0 / std::numbers::pi;
}

Calibration fit_hybrid(const Samples& samples, const FitOptions& options) {
    check_fit_samples(samples, options.gain_lsb_per_gauss);
    if (!(options.gain_lsb_per_gauss > 0.0) || !std::isfinite(options.gain_lsb_per_gauss))
        throw FitError(fmt::format("gain {} LSB/gauss is not a positive number", options.gain_lsb_per_gauss));
    const double to_ut = 100.0 / options.gain_lsb_per_gauss;
    const Rows rows = split_rows(samples, to_ut);
    check_rows(rows);
    EllipsoidShape shape;
    try {
        shape = fit_ellipsoid_shape(rows.points_ut, kQuantisationNoiseCounts * to_ut, options);
    } catch (const FitError& e) {
        throw FitError(std::string("hybrid, ellipsoid stage: ") + e.what());
    }
    const std::vector<Face> faces = turned_faces(rows, shape.field_ut);
    const Eigen::Matrix3d q = ellipsoid_to_body_start(rows, shape.inlier, shape.matrix, shape.offset_ut, faces,
                                                      options.expected_inclination_deg);
    const JointLayout layout = layout_for(faces);
    const Eigen::VectorXd start = joint_start(rows, shape.inlier, q.transpose() * shape.matrix, shape.offset_ut, layout);
    std::vector<PositionPair> pairs = position_pairs(samples, rows);
    double start_vertical = 0.0;
    for (Face face : faces) start_vertical += start[layout.v_index[static_cast<std::size_t>(face)]] / faces.size();
    weigh_pairs(pairs, shape.sigma_ut,
                std::sqrt(std::max(shape.field_ut * shape.field_ut - start_vertical * start_vertical, 0.0)));
    const LeastSquaresProblem problem = joint_problem({&rows, &pairs, layout, shape.field_ut});
    RobustFitOptions robust;
    robust.sigma_floor = std::max(kQuantisationNoiseCounts * to_ut, 1e-9 * shape.field_ut);
    const RobustFitResult joint = robust_fit(problem, start, robust);
    check_every_face_kept(rows, joint.inlier, faces);
    const double condition = scaled_condition_number(joint.normal);
    if (!(condition <= kMaxHybridCondition) || !joint.parameters.allFinite())
        throw FitError(fmt::format("hybrid: the face rows do not pin the rotation (normal-matrix condition {:.3g}, need "
                                   "at most {:.3g}); record all six faces",
                                   condition, kMaxHybridCondition));

    Calibration cal;
    cal.method = CalibrationMethod::Hybrid;
    cal.matrix = matrix_of(joint.parameters);
    cal.offset_ut = joint.parameters.segment<3>(9);
    cal.gain_lsb_per_gauss = options.gain_lsb_per_gauss;
    Samples inliers;
    for (std::size_t i = 0; i < samples.size(); ++i)
        if (joint.inlier[i]) inliers.push_back(samples[i]);
    cal.quality = evaluate_quality(cal, inliers);
    double vertical = 0.0;
    for (Face face : faces) vertical += joint.parameters[layout.v_index[static_cast<std::size_t>(face)]];
    vertical /= static_cast<double>(faces.size());
    cal.quality.vertical_field_ut = vertical;
    cal.quality.noise_ut = joint.sigma;
    cal.quality.rejected_count =
        static_cast<int>(std::count(joint.inlier.begin(), joint.inlier.begin() + static_cast<std::ptrdiff_t>(samples.size()), false));
    const double horizontal = std::sqrt(std::max(shape.field_ut * shape.field_ut - vertical * vertical, 0.0));
    cal.quality.expected_heading_error_deg =
        hybrid_detail::covariance_heading_error_deg(joint.normal, joint.sigma, cal.matrix, horizontal, vertical);
    const Eigen::Vector3d mount = mount_rotation_deg(cal.matrix);
    cal.quality.mount_rotation_deg = {mount.x(), mount.y(), mount.z()};
    finish_heading_error_estimate(cal, inliers, options.expected_inclination_deg);
    return cal;
}

}  // namespace magcald
