#include "magcald/core/accel_calibration.hpp"

#include "magcald/core/dense_solvers.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/samples.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace magcald {
namespace {
// Named apart from the other core files' helpers: the core is compiled as unity units, where
// every file's anonymous namespace is one.
namespace accel_internal {

// A pose's up direction must be within this of a body axis to count as that face.
constexpr double kMaxFaceOffAxisDeg = 25.0;
// Beyond this RMS residual the poses do not fit one linear calibration: a face named for the
// wrong one, or a pose read while moving. The chip's own limits leave far less: 0.5 % of
// nonlinearity, the noise of a mean of still readings under a milli-g, and a surface tilt of
// half a degree 9 mg.
constexpr double kMaxResidualG = 0.05;

// Alignment: the stacked unit gravity directions' smallest singular value over sqrt(n) (the
// RMS share of them along their least-visited direction; six faces give 1/sqrt(3)). Below
// this the poses are turned about one axis only (they leave a plane by under 8.6 degrees RMS).
constexpr double kMinGravitySpread = 0.15;
// Alignment: the spread (RMS about their mean) of the cross products u x m/|m| along their
// least-visited direction, which is how well the dips pin a turn about that direction.
constexpr double kMinRotationSpread = 0.02;
// Alignment: how many of the 24 whole-quarter starts, best first, are refined.
constexpr std::size_t kRefinedQuarters = 4;
// Alignment: two minima this far apart are two answers, not one found twice.
constexpr double kDistinctMinimumDeg = 1.0;
// Mount words: a rotation within this of a whole-quarter mount is called that mount alone.
constexpr double kQuarterToleranceDeg = 5.0;

// Three decimals, a member that rounds to zero written 0.000 (never -0.000).
std::string vector_text(const Eigen::Vector3d& v) {
    const auto member = [](double x) { return std::abs(x) < 5e-4 ? 0.0 : x; };
    return fmt::format("({:.3f}, {:.3f}, {:.3f})", member(v.x()), member(v.y()), member(v.z()));
}

Face face_of(int axis, int sign) { return kAllFaces[static_cast<std::size_t>(2 * axis + (sign < 0 ? 1 : 0))]; }

double rotation_angle_deg(const Eigen::Matrix3d& r) { return Eigen::AngleAxisd(r).angle() * kRadToDeg; }

// "x", "-y", "x+y", "x-y+z": an axis (a unit axis or a diagonal of them) by its signs.
std::string axis_text(const Eigen::Vector3d& axis) {
    static constexpr std::array<char, 3> kNames{'x', 'y', 'z'};
    const double largest = axis.cwiseAbs().maxCoeff();
    std::string text;
    int sign_of_first = 0;
    for (int k = 0; k < 3; ++k) {
        if (std::abs(axis[k]) < 0.5 * largest) continue;
        const int sign = axis[k] > 0.0 ? 1 : -1;
        if (sign_of_first == 0) sign_of_first = sign;
        // Written with the first member positive ("x-y", never "-x+y"): the caller turns the
        // angle's sign instead.
        if (!text.empty()) text += sign * sign_of_first > 0 ? "+" : "-";
        text += kNames[static_cast<std::size_t>(k)];
    }
    return text;
}

// A whole-quarter rotation in words, with where the accelerometer's axes point.
std::string quarter_words(const Eigen::Matrix3d& p) {
    const Eigen::AngleAxisd aa(p);
    const double angle = std::round(aa.angle() * kRadToDeg);
    Eigen::Vector3d axis = aa.axis();
    // The axis' first non-zero member positive, the angle signed instead.
    int first = 0;
    while (first < 2 && std::abs(axis[first]) < 0.3) ++first;
    double signed_angle = angle;
    if (axis[first] < 0.0) {
        axis = -axis;
        signed_angle = -angle;
    }
    const bool diagonal = (axis.array().abs() > 0.3).count() > 1;
    // (fmt, not "the " + text: GCC 12 warns falsely about that operator+ at -O3, -Wrestrict.)
    const std::string about = diagonal ? fmt::format("the {} diagonal", axis_text(axis)) : axis_text(axis);
    std::string words;
    if (angle > 179.0) {
        // Any half turn but the one about z puts z downward: the body (or the chip) turned over.
        words = axis_text(axis) == "z" ? std::string("rotated 180 degrees about z")
                                       : fmt::format("turned over (180 degrees) about {}", about);
    } else {
        words = fmt::format("rotated {:.0f} degrees about {}", signed_angle, about);
    }
    std::array<std::string, 3> images;
    for (int column = 0; column < 3; ++column) {
        int row = 0;
        p.col(column).cwiseAbs().maxCoeff(&row);
        images[static_cast<std::size_t>(column)] = fmt::format("{}{}", p(row, column) < 0.0 ? "-" : "", "xyz"[row]);
    }
    return words + fmt::format(" (the accelerometer's x, y, z along the magnetometer's {}, {}, {})", images[0],
                               images[1], images[2]);
}

std::string mount_words(const Eigen::Matrix3d& r, const std::vector<Eigen::Matrix3d>& quarters) {
    const Eigen::Matrix3d* nearest = &quarters.front();
    double best_off = rotation_angle_deg(nearest->transpose() * r);
    for (const auto& p : quarters) {
        const double off = rotation_angle_deg(p.transpose() * r);
        if (off < best_off) {
            best_off = off;
            nearest = &p;
        }
    }
    const bool identity = nearest->isIdentity(1e-12);
    if (identity) {
        if (best_off < kQuarterToleranceDeg) return "";
        return fmt::format("turned {:.1f} degrees from parallel axes (not a whole-quarter mount)", best_off);
    }
    std::string words = quarter_words(*nearest);
    if (best_off >= kQuarterToleranceDeg)
        words += fmt::format(", then {:.1f} degrees more (not a whole-quarter mount)", best_off);
    return words;
}

struct AlignmentState {
    Eigen::Quaterniond rotation;  // accelerometer frame -> magnetometer frame
    double sin_inclination = 0.0;
    double cost = 0.0;
};

double alignment_cost(const Eigen::Quaterniond& q, double s, const std::vector<Eigen::Vector3d>& f,
                      const std::vector<Eigen::Vector3d>& m) {
    const Eigen::Matrix3d r = q.toRotationMatrix();
    double cost = 0.0;
    for (std::size_t i = 0; i < f.size(); ++i) {
        const double residual = (r * f[i]).dot(m[i]) + s;
        cost += residual * residual;
    }
    return cost;
}

// Levenberg-Marquardt on (rotation, sin I) minimising sum ((R f_i) . m_i + sin I)^2, the
// rotation updated on the left: R <- exp([d]x) R, so d(u . m)/dd = u x m.
AlignmentState refine_alignment(const Eigen::Matrix3d& start, const std::vector<Eigen::Vector3d>& f,
                                const std::vector<Eigen::Vector3d>& m) {
    AlignmentState state{Eigen::Quaterniond(start), 0.0, 0.0};
    double mean_dot = 0.0;
    for (std::size_t i = 0; i < f.size(); ++i) mean_dot += (start * f[i]).dot(m[i]);
    state.sin_inclination = -mean_dot / static_cast<double>(f.size());
    state.cost = alignment_cost(state.rotation, state.sin_inclination, f, m);
    double lambda = 1e-3;
    for (int iteration = 0; iteration < 100; ++iteration) {
        const Eigen::Matrix3d r = state.rotation.toRotationMatrix();
        Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
        Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
        for (std::size_t i = 0; i < f.size(); ++i) {
            const Eigen::Vector3d u = r * f[i];
            Eigen::Vector4d row;
            row << u.cross(m[i]), 1.0;
            const double residual = u.dot(m[i]) + state.sin_inclination;
            jtj += row * row.transpose();
            jtr += row * residual;
        }
        bool improved = false;
        while (lambda < 1e12) {
            Eigen::Matrix4d damped = jtj;
            damped.diagonal() *= 1.0 + lambda;
            const Eigen::Vector4d step = damped.ldlt().solve(-jtr);
            const Eigen::Vector3d turn = step.head<3>();
            const double angle = turn.norm();
            Eigen::Quaterniond q = state.rotation;
            if (angle > 0.0) q = Eigen::Quaterniond(Eigen::AngleAxisd(angle, turn / angle)) * q;
            q.normalize();
            const double s = state.sin_inclination + step[3];
            const double cost = alignment_cost(q, s, f, m);
            if (cost <= state.cost) {
                const bool converged = step.norm() < 1e-13 || state.cost - cost <= 1e-15 * (1.0 + state.cost);
                state = {q, s, cost};
                lambda = std::max(lambda / 10.0, 1e-12);
                improved = !converged;
                break;
            }
            lambda *= 10.0;
        }
        if (!improved) break;
    }
    return state;
}

}  // namespace accel_internal
}  // namespace

std::vector<Eigen::Matrix3d> accel_detail::quarter_rotations() {
    std::vector<Eigen::Matrix3d> rotations;
    std::array<int, 3> perm{0, 1, 2};
    do {
        for (int signs = 0; signs < 8; ++signs) {  // a sign per column: bit c set flips column c
            Eigen::Matrix3d p = Eigen::Matrix3d::Zero();
            for (int column = 0; column < 3; ++column)
                p(perm[static_cast<std::size_t>(column)], column) = (signs >> column) & 1 ? -1.0 : 1.0;
            if (p.determinant() > 0.0) rotations.push_back(p);
        }
    } while (std::next_permutation(perm.begin(), perm.end()));
    return rotations;
}

bool AccelCalibration::is_identity() const {
    return matrix == Eigen::Matrix3d::Identity() && offset_g == Eigen::Vector3d::Zero();
}

Eigen::Vector3d apply_accel_calibration(const AccelCalibration& calibration, const Eigen::Vector3d& raw_g) {
    return calibration.matrix * (raw_g - calibration.offset_g);
}

std::string accel_mount_in_words(const Eigen::Matrix3d& accel_to_magnetometer) {
    // The rotation nearest the matrix (its scale and cross-axis parts set aside).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(accel_to_magnetometer, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
    if (r.determinant() < 0.0) return "";  // a mirror: the fit refuses those, nothing to name
    return accel_detail::rotation_in_words(r);
}

std::string accel_detail::rotation_in_words(const Eigen::Matrix3d& rotation) {
    return accel_internal::mount_words(rotation, quarter_rotations());
}

std::vector<AccelPose> accel_poses_of(const Samples& samples) {
    std::array<Eigen::Vector3d, 6> sum;
    sum.fill(Eigen::Vector3d::Zero());
    std::array<int, 6> count{};
    for (const Sample& sample : samples) {
        if (!sample.face || !sample.accel_g || !sample.accel_g->allFinite()) continue;
        const auto f = static_cast<std::size_t>(std::find(kAllFaces.begin(), kAllFaces.end(), *sample.face) -
                                                kAllFaces.begin());
        sum[f] += *sample.accel_g;
        ++count[f];
    }
    std::vector<AccelPose> poses;
    for (std::size_t f = 0; f < kAllFaces.size(); ++f) {
        if (count[f] == 0) continue;
        Eigen::Vector3d up = Eigen::Vector3d::Zero();
        up[face_axis(kAllFaces[f])] = face_sign(kAllFaces[f]);
        poses.push_back({up, sum[f] / count[f]});
    }
    return poses;
}

AccelFit fit_six_position(std::span<const AccelPose> poses) {
    const std::size_t n = poses.size();
    std::vector<Eigen::Vector3d> up(n);
    std::array<int, 6> per_face{};
    for (std::size_t i = 0; i < n; ++i) {
        const AccelPose& pose = poses[i];
        if (!pose.up_body.allFinite() || pose.up_body.norm() == 0.0)
            throw FitError(fmt::format("accelerometer pose {}: its up direction {} is not a direction", i + 1,
                                       accel_internal::vector_text(pose.up_body)));
        up[i] = pose.up_body.normalized();
        int axis = 0;
        up[i].cwiseAbs().maxCoeff(&axis);
        const int sign = up[i][axis] > 0.0 ? 1 : -1;
        const Face face = accel_internal::face_of(axis, sign);
        const double off_axis = std::acos(std::min(std::abs(up[i][axis]), 1.0)) * kRadToDeg;
        if (off_axis > accel_internal::kMaxFaceOffAxisDeg)
            throw FitError(
                fmt::format("accelerometer pose {}: its up direction {} is {:.0f} degrees from the nearest body "
                            "axis ({}), more than {:.0f}: the six-position calibration needs a face up",
                            i + 1, accel_internal::vector_text(up[i]), off_axis, face_name(face),
                            accel_internal::kMaxFaceOffAxisDeg));
        const double g = pose.mean_raw_g.norm();
        if (!pose.mean_raw_g.allFinite() || g < kMinStillAccelG || g > kMaxStillAccelG)
            throw FitError(fmt::format(
                "accelerometer pose {} ({} up): the mean reading is {}, not about 1 g ({:.1f}..{:.1f}): the body "
                "moved, or this is not an accelerometer in g",
                i + 1, face_name(face), pose.mean_raw_g.allFinite() ? fmt::format("{:.3f} g", g) : "not a number",
                kMinStillAccelG, kMaxStillAccelG));
        ++per_face[static_cast<std::size_t>(2 * axis + (sign < 0 ? 1 : 0))];
    }
    std::string missing;
    int missing_count = 0;
    for (std::size_t f = 0; f < 6; ++f) {
        if (per_face[f] > 0) continue;
        missing += fmt::format("{}{}", missing.empty() ? "" : ", ", face_name(kAllFaces[f]));
        ++missing_count;
    }
    if (missing_count > 0)
        throw FitError(
            fmt::format("the six-position calibration needs each face up at least once (+x, -x, +y, -y, +z, "
                        "-z): no pose with {} up",
                        missing_count == 1 ? missing : fmt::format("any of {}", missing)));

    // raw_i = S up_i + o, row by row: [up_i^T 1] [S^T; o^T] = raw_i^T, all three axes at once.
    Eigen::MatrixXd a(n, 4);
    Eigen::MatrixXd b(n, 3);
    for (std::size_t i = 0; i < n; ++i) {
        const auto row = static_cast<Eigen::Index>(i);
        a.row(row) << up[i].transpose(), 1.0;
        b.row(row) = poses[i].mean_raw_g.transpose();
    }
    const Eigen::MatrixXd x = dense::least_squares(a, b);
    const Eigen::Matrix3d s = x.topRows<3>().transpose();
    const Eigen::Vector3d o = x.row(3).transpose();

    if (s.determinant() <= 0.0)
        throw FitError(
            "the accelerometer poses give a mirror image (the fitted axes are left-handed): two faces were "
            "named for each other, such as +x for -x or +x for +y");
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(s);
    const double smallest = svd.singularValues().minCoeff();
    const double largest = svd.singularValues().maxCoeff();
    if (smallest < kMinAccelAxisScale || largest > kMaxAccelAxisScale)
        throw FitError(
            fmt::format("the accelerometer's fitted axis scales are {:.3f}..{:.3f} g per g, not about 1: the "
                        "poses' names do not fit the readings (a face named for another), or the body moved",
                        smallest, largest));

    AccelFit result;
    result.calibration.matrix = s.inverse();
    result.calibration.offset_g = o;
    double sum_sq = 0.0;
    double worst = -1.0;
    std::size_t worst_pose = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double off = (apply_accel_calibration(result.calibration, poses[i].mean_raw_g) - up[i]).norm();
        sum_sq += off * off;
        if (off > worst) {
            worst = off;
            worst_pose = i;
        }
    }
    result.rms_residual_g = std::sqrt(sum_sq / static_cast<double>(n));
    if (result.rms_residual_g > accel_internal::kMaxResidualG) {
        int axis = 0;
        up[worst_pose].cwiseAbs().maxCoeff(&axis);
        throw FitError(
            fmt::format("the accelerometer poses do not fit one calibration (residual {:.3f} g RMS; pose {}, "
                        "named {} up, is {:.3f} g off): a pose named for the wrong face, or the body moved "
                        "while it was read",
                        result.rms_residual_g, worst_pose + 1,
                        face_name(accel_internal::face_of(axis, up[worst_pose][axis] > 0.0 ? 1 : -1)), worst));
    }

    // The expected tilt error, RMS over directions. Not atan(residual) alone: the residual is
    // what the 12 parameters could not absorb, so it holds only 3n - 12 of the 3n equations'
    // noise (6 of 18 for one pose a face), while the parameters carry the rest into every
    // corrected reading. Per axis, sigma^2 = |residuals|^2 / (3n - 12); a corrected reading in
    // direction u is off by sigma^2 [u 1] (A^T A)^-1 [u 1]^T per axis, tr(P)/3 + r on average
    // over directions (P, r: the up block and the offset corner of (A^T A)^-1); the tilt is the
    // two axes across u. For one pose a face that is sqrt(4/3) = 1.15 times the residual RMS.
    // It sees only what the model cannot absorb: the surface tilted under each face shows in it
    // (bench/tilt_benchmark.cpp: 0.33 degrees expected against 0.22 true, surfaces tilted 0.5
    // degrees); an error the model absorbs (every face's up turned by one rotation, as by a
    // brick that holds the sensor askew) does not.
    const double raw_sum_sq = (b - a * x).squaredNorm();
    const double sigma_sq = raw_sum_sq / static_cast<double>(3 * n - 12);
    const Eigen::Matrix4d covariance = (a.transpose() * a).inverse();
    const double per_axis = sigma_sq * (covariance.topLeftCorner<3, 3>().trace() / 3.0 + covariance(3, 3));
    result.calibration.expected_tilt_error_deg = std::atan(std::sqrt(2.0 * per_axis)) * kRadToDeg;
    return result;
}

AlignmentFit fit_alignment(std::span<const Eigen::Vector3d> field_ut,
                           std::span<const Eigen::Vector3d> specific_force_g) {
    if (field_ut.size() != specific_force_g.size())
        throw FitError(
            fmt::format("the alignment needs one field and one accelerometer reading per pose: {} fields, {} "
                        "accelerometer readings",
                        field_ut.size(), specific_force_g.size()));
    const std::size_t n = field_ut.size();
    if (n < 6)
        throw FitError(
            fmt::format("{} poses are too few to align the accelerometer with the magnetometer: at least 6, "
                        "with the body on different sides",
                        n));
    std::vector<Eigen::Vector3d> f(n), m(n);
    Eigen::Matrix3d gravity_scatter = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
        const double field = field_ut[i].norm(), force = specific_force_g[i].norm();
        if (!field_ut[i].allFinite() || field == 0.0)
            throw FitError(fmt::format("alignment pose {}: the field {} is zero or not a number", i + 1,
                                       accel_internal::vector_text(field_ut[i])));
        if (!specific_force_g[i].allFinite() || force == 0.0)
            throw FitError(fmt::format("alignment pose {}: the specific force {} is zero or not a number", i + 1,
                                       accel_internal::vector_text(specific_force_g[i])));
        m[i] = field_ut[i] / field;
        f[i] = specific_force_g[i] / force;
        gravity_scatter += f[i] * f[i].transpose();
    }
    // The smallest singular value of the directions stacked as rows, over sqrt(n): the RMS of
    // their components along the axis they lean on least.
    const double least_eigenvalue =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(gravity_scatter, Eigen::EigenvaluesOnly).eigenvalues()[0];
    const double spread = std::sqrt(std::max(least_eigenvalue, 0.0) / static_cast<double>(n));
    if (spread < accel_internal::kMinGravitySpread)
        throw FitError(fmt::format(
            "the poses are all about one axis; tip the body onto other sides (their gravity "
            "directions leave one plane by {:.1f} degrees RMS, at least {:.1f} needed)",
            std::asin(std::min(spread, 1.0)) * kRadToDeg, std::asin(accel_internal::kMinGravitySpread) * kRadToDeg));

    // (a) The whole-quarter mounts ranked by how well their dips agree (the variance of
    // u . m over the poses); (b) the best few refined by Levenberg-Marquardt, the lowest cost
    // kept. More than the best one: a mount halfway between two quarters ranks them alike, and
    // noise may swap them.
    const std::vector<Eigen::Matrix3d> quarters = accel_detail::quarter_rotations();
    std::vector<std::pair<double, std::size_t>> ranked;
    for (std::size_t c = 0; c < quarters.size(); ++c) {
        double sum = 0.0, sum_sq = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            const double dot = (quarters[c] * f[i]).dot(m[i]);
            sum += dot;
            sum_sq += dot * dot;
        }
        const double mean = sum / static_cast<double>(n);
        ranked.emplace_back(sum_sq / static_cast<double>(n) - mean * mean, c);
    }
    std::sort(ranked.begin(), ranked.end());
    std::vector<accel_internal::AlignmentState> minima;
    for (std::size_t k = 0; k < std::min(accel_internal::kRefinedQuarters, ranked.size()); ++k)
        minima.push_back(accel_internal::refine_alignment(quarters[ranked[k].second], f, m));
    std::sort(minima.begin(), minima.end(), [](const auto& a, const auto& b) { return a.cost < b.cost; });
    const accel_internal::AlignmentState& best = minima.front();
    // Few poses in a symmetric arrangement can fit a second mount as well as the true one (six
    // poses, one a face, with the world's west along a different body axis in each: a mount half
    // a turn away fits them exactly, at another dip). The best is kept only if it fits at least
    // twice as well as any other minimum found (PX4's and ArduPilot's rule for their rotation
    // searches, tilt.md 5.3); the floor keeps two exact fits of noise-free poses, which differ
    // by rounding only, alike.
    for (const auto& other : minima) {
        const double apart = best.rotation.angularDistance(other.rotation) * kRadToDeg;
        if (apart < accel_internal::kDistinctMinimumDeg) continue;
        if (other.cost > 2.0 * best.cost + 1e-20 * static_cast<double>(n)) break;
        throw FitError(fmt::format(
            "the poses fit two mounts alike, {:.0f} degrees apart (dips of {:.1f} and {:.1f} degrees): add poses "
            "in other directions, such as a whole turn on each face",
            apart, std::asin(std::clamp(best.sin_inclination, -1.0, 1.0)) * kRadToDeg,
            std::asin(std::clamp(other.sin_inclination, -1.0, 1.0)) * kRadToDeg));
    }
    const Eigen::Matrix3d r = best.rotation.toRotationMatrix();

    // Whether the dips pin every turn: the cross products u x m (how a small turn moves each
    // dip) must spread along every direction, else a turn about the least-visited one is free
    // (all poses with one face up: a turn about the vertical changes no dip).
    Eigen::Vector3d mean_cross = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> crosses(n);
    for (std::size_t i = 0; i < n; ++i) {
        crosses[i] = (r * f[i]).cross(m[i]);
        mean_cross += crosses[i];
    }
    mean_cross /= static_cast<double>(n);
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const auto& c : crosses) scatter += (c - mean_cross) * (c - mean_cross).transpose();
    scatter /= static_cast<double>(n);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
    // The direction's sign is arbitrary: written with its largest member positive.
    Eigen::Vector3d free_direction = eigen.eigenvectors().col(0);
    Eigen::Index largest = 0;
    free_direction.cwiseAbs().maxCoeff(&largest);
    if (free_direction[largest] < 0.0) free_direction = -free_direction;
    if (std::sqrt(std::max(eigen.eigenvalues()[0], 0.0)) < accel_internal::kMinRotationSpread)
        throw FitError(
            fmt::format("the poses leave a turn about the magnetometer's direction {} free (no dip changes "
                        "with it): tip the body onto other sides, and turn it to other headings on each",
                        accel_internal::vector_text(free_direction)));

    AlignmentFit result;
    result.accel_to_mag = r;
    result.inclination_deg = std::asin(std::clamp(best.sin_inclination, -1.0, 1.0)) * kRadToDeg;
    double sum_sq = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double dip = std::asin(std::clamp(-(r * f[i]).dot(m[i]), -1.0, 1.0)) * kRadToDeg;
        sum_sq += (dip - result.inclination_deg) * (dip - result.inclination_deg);
    }
    result.inclination_scatter_deg = std::sqrt(sum_sq / static_cast<double>(n));
    result.angle_from_identity_deg = accel_internal::rotation_angle_deg(r);
    result.mount_in_words = accel_internal::mount_words(r, quarters);
    return result;
}

}  // namespace magcald
