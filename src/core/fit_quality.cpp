#include "magcald/core/fit_quality.hpp"

#include "magcald/core/face_centres.hpp"
#include "magcald/core/sphere_coverage.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace magcald {

using fit_quality_detail::FaceCircle;
using fit_quality_detail::FacePoint;

namespace {

// A face's corrected readings; for a face whose readings all carry turn labels (the seed's
// positions), the mean at each position, since the position is what the circle is drawn through.
std::vector<FacePoint> face_points(const Calibration& cal, const Samples& samples, Face face) {
    const bool labelled = std::none_of(samples.begin(), samples.end(),
                                       [face](const Sample& s) { return s.face == face && !s.turn_deg; });
    std::vector<FacePoint> points;
    std::vector<double> labels;
    for (const Sample& s : samples) {
        if (s.face != face || !s.raw.allFinite() || any_saturated(s.raw, cal.gain_lsb_per_gauss)) continue;
        const Eigen::Vector3d c = apply_calibration(cal, counts_to_microtesla(s.raw, cal.gain_lsb_per_gauss));
        if (!labelled) {
            points.push_back({c, 1});
            continue;
        }
        std::size_t j = 0;
        // One position as the six-face centres group them: within the tolerance, its limit
        // included, across 0/360 too.
        while (j < labels.size() && turn_distance_deg(labels[j], *s.turn_deg) > kPositionToleranceDeg) ++j;
        if (j == labels.size()) {
            labels.push_back(*s.turn_deg);
            points.push_back({Eigen::Vector3d::Zero(), 0});
        }
        points[j].ut += c;
        ++points[j].readings;
    }
    if (labelled)
        for (FacePoint& p : points) p.ut /= p.readings;
    return points;
}

}  // namespace

std::optional<FaceCircle> fit_quality_detail::face_circle(const std::vector<FacePoint>& points, Face face,
                                                          double noise_ut) {
    if (points.size() < 2) return std::nullopt;
    const int k = face_axis(face);
    const double sign = face_sign(face);
    std::vector<Eigen::Vector2d> across;
    FaceCircle circle;
    double height_sq = 0.0, noise_share = 0.0;
    for (const FacePoint& p : points) {
        across.emplace_back(p.ut[(k + 1) % 3], p.ut[(k + 2) % 3]);
        circle.height += sign * p.ut[k];
        height_sq += p.ut[k] * p.ut[k];
        noise_share += noise_ut * noise_ut / p.readings;
        circle.readings += p.readings;
    }
    const double n = static_cast<double>(points.size());
    circle.height /= n;
    // Single readings of a turn come in time order: the noise is white and a tip is slow, so half
    // the mean squared step between neighbours is the noise alone, whatever the noise estimate.
    if (points.size() >= 10 && points.front().readings == 1) {
        double step_sq = 0.0;
        for (std::size_t i = 1; i < points.size(); ++i) step_sq += std::pow(points[i].ut[k] - points[i - 1].ut[k], 2);
        noise_share = n * step_sq / (2.0 * (n - 1.0));
    }
    circle.height_tilt_sq = std::max(height_sq / n - circle.height * circle.height - noise_share / n, 0.0);
    // The share is the readings off the median height by more than three noise sigmas.
    if (points.size() >= 10 && circle.height_tilt_sq > 0.0) {
        std::vector<double> heights;
        heights.reserve(points.size());
        for (const FacePoint& p : points) heights.push_back(sign * p.ut[k]);
        std::nth_element(heights.begin(), heights.begin() + static_cast<std::ptrdiff_t>(heights.size() / 2), heights.end());
        const double median = heights[heights.size() / 2];
        const double limit = 3.0 * std::sqrt(noise_share / n);
        const double off = static_cast<double>(std::count_if(
            heights.begin(), heights.end(), [&](double h) { return std::abs(h - median) > limit; }));
        circle.tipped_share = std::max(off, 1.0) / n;
    }
    if (points.size() == 2) {
        circle.centre = (across[0] + across[1]) / 2.0;
        circle.radius = (across[0] - across[1]).norm() / 2.0;
        return circle;
    }
    // |h|^2 = 2 c . h + (r^2 - |c|^2), linear in (c, r^2 - |c|^2).
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (const Eigen::Vector2d& h : across) {
        const Eigen::Vector3d row(2.0 * h.x(), 2.0 * h.y(), 1.0);
        normal.noalias() += row * row.transpose();
        rhs += row * h.squaredNorm();
    }
    const Eigen::Vector3d solution = normal.ldlt().solve(rhs);
    circle.centre = solution.head<2>();
    const double radius_sq = solution.z() + circle.centre.squaredNorm();
    if (!std::isfinite(radius_sq) || radius_sq <= 0.0) return std::nullopt;
    circle.radius = std::sqrt(radius_sq);
    return circle;
}

std::optional<Quality::EstimateParts::FaceFinding> fit_quality_detail::worst_face(
    const std::array<double, 6>& face_sq, std::array<Quality::EstimateParts::FaceFinding, 6> finding, double total) {
    const auto worst = static_cast<std::size_t>(std::max_element(face_sq.begin(), face_sq.end()) - face_sq.begin());
    if (!(face_sq[worst] > 0.0) || !(total > 0.0)) return std::nullopt;
    const std::size_t opposite = worst ^ 1U;  // kAllFaces pairs +k and -k
    Quality::EstimateParts::FaceFinding f = finding[worst];
    f.share = face_sq[worst] / total;
    if (face_sq[opposite] >= 0.5 * face_sq[worst]) {
        f.with_opposite = true;
        f.share += face_sq[opposite] / total;
        f.centre_off_ut = (f.centre_off_ut + finding[opposite].centre_off_ut) / 2.0;
        f.radius_off_percent = (f.radius_off_percent + finding[opposite].radius_off_percent) / 2.0;
        f.tip_deg = std::max(f.tip_deg, finding[opposite].tip_deg);
    }
    return f;
}

double faces_heading_error_deg(const Calibration& cal, const Samples& samples, double noise_ut,
                               std::optional<Quality::EstimateParts::FaceFinding>* worst) {
    std::vector<std::pair<Face, FaceCircle>> circles;
    for (Face face : kAllFaces)
        if (auto circle = fit_quality_detail::face_circle(face_points(cal, samples, face), face, noise_ut))
            circles.emplace_back(face, *circle);
    if (circles.size() < 2) return 0.0;
    const double count = static_cast<double>(circles.size());
    double height = 0.0, radius = 0.0;
    for (const auto& [face, c] : circles) {
        height += c.height / count;
        radius += c.radius / count;
    }
    if (!(radius > 0.0) || height == 0.0) return std::numeric_limits<double>::infinity();
    // A shift across a face's up axis (its circle off centre, or a tip: the in-plane shift is
    // V / H times the height's) errs the heading by shift / H.
    double shift_sq = 0.0;
    std::array<double, 6> face_sq_of{};
    std::array<Quality::EstimateParts::FaceFinding, 6> finding_of{};
    for (const auto& [face, c] : circles) {
        // A tip moves the circle's centre by the mean of its readings' shifts, not their RMS: for
        // a share f of the turn tipped the RMS is sqrt(f) times the tip, the mean f times it.
        const double tip_shift_sq = (height / radius) * (height / radius) * c.height_tilt_sq * c.tipped_share;
        // What the noise alone puts in: about 2 sigma^2 / n on each of the centre's two
        // coordinates and sigma^2 / n on the radius (an algebraic fit over a whole turn).
        const double noise_sq = 5.0 * noise_ut * noise_ut / c.readings;
        const double radius_off_sq = (c.radius - radius) * (c.radius - radius);
        const double face_sq =
            std::max(c.centre.squaredNorm() + radius_off_sq + tip_shift_sq - noise_sq, 0.0) / (radius * radius) / count;
        shift_sq += face_sq;
        const auto f = static_cast<std::size_t>(face);
        face_sq_of[f] = face_sq;
        // The tipped readings' own tilt: the scatter over the share it lasted.
        finding_of[f] = {face, false, c.centre.norm(), 100.0 * (c.radius - radius) / radius,
                         kRadToDeg * std::sqrt(c.height_tilt_sq / c.tipped_share) / radius, 0.0};
    }
    // The heights of an axis's faces off the mean V by a share e are that axis's scale off by e
    // (a gain the fit left, or the field changed while on those faces); x and y scales apart by
    // e err a level heading by e / 2 sin 2 psi, e / sqrt 8 RMS.
    std::array<double, 3> axis_height{}, axis_faces{};
    for (const auto& [face, c] : circles) {
        axis_height[static_cast<std::size_t>(face_axis(face))] += c.height;
        ++axis_faces[static_cast<std::size_t>(face_axis(face))];
    }
    double scale_sq = 0.0;
    if (axis_faces[0] > 0 && axis_faces[1] > 0)
        scale_sq = std::pow((axis_height[0] / axis_faces[0] - axis_height[1] / axis_faces[1]) / height, 2) / 8.0;
    if (worst != nullptr) *worst = fit_quality_detail::worst_face(face_sq_of, finding_of, shift_sq + scale_sq);
    return kRadToDeg * std::sqrt(shift_sq + scale_sq);
}

void finish_heading_error_estimate(Calibration& cal, const Samples& samples, std::optional<double> inclination_deg) {
    Quality& q = cal.quality;
    Quality::EstimateParts& parts = q.estimate_parts;
    parts.known = true;
    parts.uncertainty_deg = q.expected_heading_error_deg;
    const double field = q.mean_field_ut;
    const double spread = q.field_spread_percent / 100.0;
    const double noise_part = field > 0.0 ? q.noise_ut / field : 0.0;
    const double beyond_noise = std::sqrt(std::max(spread * spread - noise_part * noise_part, 0.0));
    parts.distortion_deg = kRadToDeg * beyond_noise;
    parts.worst_face.reset();
    parts.faces_deg = knows_the_vertical(cal) ? faces_heading_error_deg(cal, samples, q.noise_ut, &parts.worst_face) : 0.0;
    parts.vertical_sign = Quality::EstimateParts::VerticalSign::Unknown;
    if (knows_the_vertical(cal) && inclination_deg && std::abs(*inclination_deg) >= kMinInclinationForSignDeg) {
        // World z up: a field dipping down (positive inclination) has a negative vertical part.
        const bool agrees = (q.vertical_field_ut < 0.0) == (*inclination_deg > 0.0);
        parts.vertical_sign = agrees ? Quality::EstimateParts::VerticalSign::Agrees
                                     : Quality::EstimateParts::VerticalSign::Mirrored;
    }
    q.expected_heading_error_deg =
        std::hypot(parts.uncertainty_deg, parts.distortion_deg, parts.faces_deg);
    if (parts.vertical_sign == Quality::EstimateParts::VerticalSign::Mirrored)
        q.expected_heading_error_deg = std::max(q.expected_heading_error_deg, kMirroredHeadingErrorDeg);
}

double expected_heading_error_deg(std::span<const Eigen::Vector3d> field_vectors, double sigma, double horizontal,
                                  double vertical) {
    // Scaled by the field so the 4x4 normal matrix is well conditioned whatever the unit.
    const double scale = std::hypot(horizontal, vertical);
    if (!(scale > 0.0) || !(horizontal > 0.0) || field_vectors.size() < 4) return std::numeric_limits<double>::infinity();
    Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
    for (const Eigen::Vector3d& b : field_vectors) {
        Eigen::Vector4d x;
        x << b / scale, 1.0;
        normal.noalias() += x * x.transpose();
    }
    const Eigen::LDLT<Eigen::Matrix4d> solver(normal);
    if (solver.info() != Eigen::Success || !(solver.vectorD().array() > 1e-12 * normal.trace()).all())
        return std::numeric_limits<double>::infinity();
    double sum_q = 0.0;
    int count = 0;
    for (int step = 0; step < 72; ++step) {
        const double psi = step * 5.0 / kRadToDeg;
        Eigen::Vector4d x;
        x << horizontal * std::cos(psi) / scale, horizontal * std::sin(psi) / scale, vertical / scale, 1.0;
        sum_q += x.dot(solver.solve(x));
        ++count;
    }
    return kRadToDeg * sigma / horizontal * std::sqrt(sum_q / count);
}

Eigen::Vector3d mount_rotation_deg(const Eigen::Matrix3d& calibration_matrix) {
    // A ~ M^-1 up to scale; A = U S V^T gives R = U V^T (det A > 0 for a right-handed sensor).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(calibration_matrix.inverse(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
    if (r.determinant() < 0.0) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    // The sim builds A = ... mount^T ..., so the package's turn is R^T.
    const Eigen::AngleAxisd turn(Eigen::Matrix3d(r.transpose()));
    return turn.axis() * turn.angle() * kRadToDeg;
}

double face_rows_heading_error_deg(const Calibration& cal, const Samples& samples, double noise_ut) {
    std::vector<Eigen::Vector3d> corrected;
    double vertical_sum = 0.0, strength_sum = 0.0, strength_sq = 0.0;
    for (const Sample& s : samples) {
        if (!s.face || !s.raw.allFinite()) continue;
        const Eigen::Vector3d c = apply_calibration(cal, counts_to_microtesla(s.raw, cal.gain_lsb_per_gauss));
        corrected.push_back(c);
        vertical_sum += face_sign(*s.face) * c[face_axis(*s.face)];
        strength_sum += c.norm();
        strength_sq += c.squaredNorm();
    }
    const double n = static_cast<double>(corrected.size());
    if (n < 4) return std::numeric_limits<double>::infinity();
    const double strength = strength_sum / n, vertical = vertical_sum / n;
    const double residual = std::sqrt(std::max(strength_sq / n - strength * strength, 0.0));
    const double horizontal = std::sqrt(std::max(strength * strength - vertical * vertical, 0.0));
    return expected_heading_error_deg(corrected, std::max(noise_ut, residual), horizontal, vertical);
}

double corrected_coverage_percent(const Calibration& cal, const Samples& samples) {
    std::vector<Eigen::Vector3d> directions;
    directions.reserve(samples.size());
    for (const Sample& s : samples) {
        if (!s.raw.allFinite() || any_saturated(s.raw, cal.gain_lsb_per_gauss)) continue;
        directions.push_back(apply_calibration(cal, counts_to_microtesla(s.raw, cal.gain_lsb_per_gauss)));
    }
    return 100.0 * sphere_coverage(directions);
}

}  // namespace magcald
