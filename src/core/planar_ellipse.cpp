#include "magcald/core/planar_ellipse.hpp"

#include "magcald/core/dense_solvers.hpp"
#include "magcald/core/error.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace magcald {
namespace {

constexpr int kMinPoints = 6;  // five conic unknowns, one to spare

struct Plane {
    Eigen::Vector3d centroid;
    Eigen::Vector3d u, v, normal;  // orthonormal; u, v span the plane
    double spread = 0.0;           // RMS in-plane extent, used to scale coordinates
};

Plane fit_plane(const std::vector<Eigen::Vector3d>& points, const std::string& what) {
    Plane plane;
    plane.centroid = Eigen::Vector3d::Zero();
    for (const auto& p : points) plane.centroid += p;
    plane.centroid /= static_cast<double>(points.size());
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const auto& p : points) scatter += (p - plane.centroid) * (p - plane.centroid).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
    const Eigen::Vector3d& values = eigen.eigenvalues();  // ascending
    // The two in-plane directions must both be spread out, or there is no ellipse to fit.
    // (A ratio of 25 is an in-plane spread of 5 noise widths: below that the plane, and the
    // ellipse in it, are noise.)
    if (!(values[1] > 25.0 * std::max(values[0], 0.0)) || values[1] <= 0.0)
        throw FitError(what + ": the samples hardly spread across a plane (all in one spot or on a line, "
                              "or the horizontal field is weak against the noise), so no ellipse can be fitted; "
                              "turn the brick through a whole turn");
    plane.normal = eigen.eigenvectors().col(0);
    plane.u = eigen.eigenvectors().col(2);
    plane.v = plane.normal.cross(plane.u);
    plane.spread = std::sqrt((values[1] + values[2]) / static_cast<double>(points.size()));
    return plane;
}

// Largest angular gap between the points seen from the centre, in degrees.
double largest_gap_deg(std::vector<double> angles) {
    std::sort(angles.begin(), angles.end());
    double gap = 360.0 - (angles.back() - angles.front());
    for (std::size_t i = 1; i < angles.size(); ++i) gap = std::max(gap, angles[i] - angles[i - 1]);
    return gap;
}

}  // namespace

PlanarEllipse fit_planar_ellipse(const std::vector<Eigen::Vector3d>& points, std::string_view what_view) {
    const std::string what(what_view);
    if (points.size() < static_cast<std::size_t>(kMinPoints))
        throw FitError(what + ": " + std::to_string(points.size()) + " samples are too few for an ellipse fit (need at least " +
                       std::to_string(kMinPoints) + ", better dozens over a whole turn)");
    const Plane plane = fit_plane(points, what);

    // Plane coordinates scaled to about 1 so the normal equations are well conditioned.
    const int n = static_cast<int>(points.size());
    Eigen::MatrixXd design(n, 5);
    Eigen::VectorXd rhs(n);
    std::vector<Eigen::Vector2d> flat(points.size());
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d rel = (points[i] - plane.centroid) / plane.spread;
        const double u = rel.dot(plane.u), v = rel.dot(plane.v);
        flat[i] = {u, v};
        // a u^2 + b uv + (1 - a) v^2 + d u + e v + f = 0  ->  linear in (a, b, d, e, f).
        design.row(i) << u * u - v * v, u * v, u, v, 1.0;
        rhs[i] = -v * v;
    }
    const Eigen::VectorXd x = dense::least_squares(design, rhs);
    const double a = x[0], b = x[1], c = 1.0 - x[0], d = x[2], e = x[3], f = x[4];
    if (!(4.0 * a * c - b * b > 0.0))
        throw FitError(what + ": the samples do not trace an ellipse (the fitted conic is a hyperbola or parabola); "
                              "turn the brick through a whole turn on a level surface");

    Eigen::Matrix2d quadratic;
    quadratic << a, b / 2.0, b / 2.0, c;
    const Eigen::Vector2d centre2 = quadratic.ldlt().solve(Eigen::Vector2d(-d / 2.0, -e / 2.0));
    // With the centre at the origin the conic reads q(p) = level, level > 0 for a real ellipse.
    const double level = centre2.dot(quadratic * centre2) - f;
    if (!(level > 0.0))
        throw FitError(what + ": the fitted ellipse is imaginary; the samples are not a turn of the brick");

    PlanarEllipse result;
    result.point_count = n;
    result.centre = plane.centroid + plane.spread * (centre2.x() * plane.u + centre2.y() * plane.v);
    result.normal = plane.normal;
    std::vector<double> angles;
    angles.reserve(points.size());
    double radius_sum = 0.0, in_plane_sq = 0.0, out_of_plane_sq = 0.0;
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d rel = flat[i] - centre2;
        const double r = rel.norm();
        radius_sum += r;
        // Near-circular ellipses: the radial miss is (sqrt(q/level) - 1) * r.
        const double miss = (std::sqrt(std::max(rel.dot(quadratic * rel), 0.0) / level) - 1.0) * r;
        in_plane_sq += miss * miss;
        const double off = (points[i] - plane.centroid).dot(plane.normal);
        out_of_plane_sq += off * off;
        angles.push_back(std::atan2(rel.y(), rel.x()) * 180.0 / std::numbers::pi);
    }
    result.mean_radius = radius_sum / n * plane.spread;
    result.rms_in_plane = std::sqrt(in_plane_sq / n) * plane.spread;
    result.rms_out_of_plane = std::sqrt(out_of_plane_sq / n);
    result.coverage_deg = 360.0 - largest_gap_deg(angles);
    return result;
}

}  // namespace magcald
