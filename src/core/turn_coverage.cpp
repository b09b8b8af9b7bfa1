#include "magcald/core/turn_coverage.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace magcald {

std::optional<Circle2d> fit_circle_2d(std::span<const Eigen::Vector2d> points) {
    if (points.size() < 3) return std::nullopt;
    // Shift to the mean first: the normal equations stay well conditioned far from 0.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    // x^2 + y^2 = a x + b y + c  ->  centre (a/2, b/2), r^2 = c + centre^2.
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (const auto& p : points) {
        const Eigen::Vector2d q = p - mean;
        const Eigen::Vector3d row(q.x(), q.y(), 1.0);
        normal += row * row.transpose();
        rhs += row * q.squaredNorm();
    }
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
    if (lu.rank() < 3) return std::nullopt;
    const Eigen::Vector3d abc = lu.solve(rhs);
    const Eigen::Vector2d centre(abc[0] / 2.0, abc[1] / 2.0);
    const double r2 = abc[2] + centre.squaredNorm();
    if (!(r2 > 0.0) || !std::isfinite(r2)) return std::nullopt;
    return Circle2d{centre + mean, std::sqrt(r2)};
}

TurnCoverage::TurnCoverage(int face_axis, TurnCoverageOptions options)
    : axis_(face_axis), u_((face_axis + 1) % 3), v_((face_axis + 2) % 3), options_(options) {}

Eigen::Vector2d TurnCoverage::in_plane(const Eigen::Vector3d& reading) const {
    return {reading[u_], reading[v_]};
}

void TurnCoverage::add(const Eigen::Vector3d& reading) {
    points_.push_back(in_plane(reading));
    normals_.push_back(reading[axis_]);
}

void TurnCoverage::clear() {
    points_.clear();
    normals_.clear();
}

std::optional<Circle2d> TurnCoverage::circle() const { return fit_circle_2d(points_); }

double TurnCoverage::fraction() const {
    const auto fitted = circle();
    if (!fitted || fitted->radius < options_.min_radius_counts) return 0.0;
    // A short noisy arc can fit a small circle whose angles seem to go all round: demand
    // that the points themselves span at least a chord of one radius (about 60 degrees).
    Eigen::Vector2d lo = points_.front(), hi = points_.front();
    for (const auto& p : points_) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    if ((hi - lo).norm() < fitted->radius) return 0.0;
    std::vector<bool> covered(static_cast<std::size_t>(options_.bins), false);
    for (const auto& p : points_) {
        const Eigen::Vector2d d = p - fitted->centre;
        const double distance = d.norm();
        if (distance < 0.5 * fitted->radius || distance > 1.5 * fitted->radius) continue;
        const double angle = std::atan2(d.y(), d.x()) + std::numbers::pi;  // 0..2pi
        auto bin = static_cast<int>(angle / (2.0 * std::numbers::pi) * options_.bins);
        bin = std::clamp(bin, 0, options_.bins - 1);
        covered[static_cast<std::size_t>(bin)] = true;
    }
    const auto hits = std::count(covered.begin(), covered.end(), true);
    return static_cast<double>(hits) / options_.bins;
}

double TurnCoverage::mean_normal() const {
    if (normals_.empty()) return 0.0;
    double sum = 0.0;
    for (double n : normals_) sum += n;
    return sum / static_cast<double>(normals_.size());
}

double TurnCoverage::normal_excursion() const {
    const double mean = mean_normal();
    double worst = 0.0;
    for (double n : normals_) worst = std::max(worst, std::abs(n - mean));
    return worst;
}

std::optional<Eigen::Vector3d> TurnCoverage::centre() const {
    const auto fitted = circle();
    if (!fitted) return std::nullopt;
    Eigen::Vector3d c;
    c[axis_] = mean_normal();
    c[u_] = fitted->centre.x();
    c[v_] = fitted->centre.y();
    return c;
}

}  // namespace magcald
