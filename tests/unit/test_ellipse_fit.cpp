#include "magcald/core/error.hpp"
#include "magcald/core/planar_ellipse.hpp"
#include "magcald/core/units.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

using namespace magcald;
using ::testing::HasSubstr;

namespace {

// Points on an ellipse with semi-axes ra, rb, rotated in its plane by `spin`, the plane
// tilted by `tilt` (rotation), centred at `centre`, from angle start over `span` degrees.
std::vector<Eigen::Vector3d> ellipse_points(const Eigen::Vector3d& centre, const Eigen::Matrix3d& tilt, double ra,
                                            double rb, double span_deg, int count, double noise,
                                            std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0.0, 1.0);  // scaled below: a distribution of sigma 0 is not one
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < count; ++i) {
        const double t = (10.0 + span_deg * i / count) * kDegToRad;
        const Eigen::Vector3d local(ra * std::cos(t), rb * std::sin(t), 0.0);
        const Eigen::Vector3d jitter(normal(rng), normal(rng), normal(rng));
        points.push_back(centre + tilt * local + noise * jitter);
    }
    return points;
}

Eigen::Matrix3d some_tilt() {
    return Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()).toRotationMatrix();
}

}  // namespace

TEST(PlanarEllipse, RecoversCentreOfExactEllipse) {
    const Eigen::Vector3d centre(12.0, -3.5, 40.0);
    const auto points = ellipse_points(centre, some_tilt(), 18.0, 16.5, 360.0, 36, 0.0, 1);
    const PlanarEllipse e = fit_planar_ellipse(points, "face +z");
    EXPECT_LT((e.centre - centre).norm(), 1e-9);
    EXPECT_NEAR(std::abs(e.normal.dot(some_tilt().col(2))), 1.0, 1e-12);
    EXPECT_NEAR(e.coverage_deg, 350.0, 1.5);  // gaps are seen from the centre, not in the parameter
    EXPECT_LT(e.rms_in_plane, 1e-9);
    EXPECT_LT(e.rms_out_of_plane, 1e-9);
    EXPECT_EQ(e.point_count, 36);
}

// The fit has no unit of its own: the same ellipse in a unit a thousand times larger (readings
// in mT, whose scatter is far under 1) fits to the same relative precision.
TEST(PlanarEllipse, RecoversTheSameEllipseInAnyUnit) {
    for (const double unit : {1e-3, 1e3}) {
        const Eigen::Vector3d centre = unit * Eigen::Vector3d(12.0, -3.5, 40.0);
        const auto points = ellipse_points(centre, some_tilt(), unit * 18.0, unit * 16.5, 360.0, 36, 0.0, 1);
        const PlanarEllipse e = fit_planar_ellipse(points, "face +z");
        EXPECT_LT((e.centre - centre).norm(), 1e-9 * centre.norm()) << "unit " << unit;
        EXPECT_NEAR(e.mean_radius / unit, fit_planar_ellipse(ellipse_points(centre / unit, some_tilt(), 18.0, 16.5, 360.0,
                                                                           36, 0.0, 1), "face +z").mean_radius, 1e-9)
            << "unit " << unit;
    }
}

// On a circle the mean radius is the circle's, exactly.
TEST(PlanarEllipse, TheMeanRadiusOfACircleIsItsRadius) {
    const auto points = ellipse_points(Eigen::Vector3d(12.0, -3.5, 40.0), some_tilt(), 18.0, 18.0, 360.0, 36, 0.0, 1);
    EXPECT_NEAR(fit_planar_ellipse(points, "face +z").mean_radius, 18.0, 1e-9);
}

TEST(PlanarEllipse, CentreWithNoiseIsWithinStatisticalError) {
    // 72 points, noise 0.2 per axis: centre error about 0.2 * sqrt(2 / 72) = 0.033 per axis.
    const Eigen::Vector3d centre(-5.0, 7.0, -44.0);
    double worst = 0.0, noise_sum = 0.0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
        const auto points = ellipse_points(centre, some_tilt(), 17.0, 15.0, 360.0, 72, 0.2, seed);
        const PlanarEllipse e = fit_planar_ellipse(points, "face -y");
        worst = std::max(worst, (e.centre - centre).norm());
        noise_sum += std::sqrt((e.rms_in_plane * e.rms_in_plane + e.rms_out_of_plane * e.rms_out_of_plane) / 2.0);
    }
    EXPECT_LT(worst, 0.15);
    EXPECT_NEAR(noise_sum / 20.0, 0.2, 0.03);  // residuals tell the noise
}

TEST(PlanarEllipse, CoverageOfPartialTurnIsReported) {
    const auto points = ellipse_points(Eigen::Vector3d::Zero(), some_tilt(), 10.0, 9.0, 180.0, 40, 0.0, 1);
    const PlanarEllipse e = fit_planar_ellipse(points, "face +x");
    EXPECT_NEAR(e.coverage_deg, 180.0 - 180.0 / 40.0, 1.0);
}

// The coverage is 360 degrees less the largest gap seen from the centre, wherever the gap lies
// and however wide it is: a turn of 36 readings, 10 degrees apart on an ellipse of 30 by 20 (its
// long axis, not the gap, sets the plane's axes), with one to nine readings in a row left out,
// the gap moved all round the turn and the ellipse spun in its plane. The gaps are worked out
// from the ellipse itself; a fit's plane axes may turn or mirror the angles, never their gaps.
// Some of these put the gap between the two smallest of the plane's sorted angles (69 of the
// 3888 here), where a scan that skipped the first pair would miss it.
TEST(PlanarEllipse, TheCoverageLeavesOutTheLargestGapWhereverItLies) {
    const double ra = 30.0, rb = 20.0;
    for (int spin_deg = 0; spin_deg < 180; spin_deg += 15) {
        const Eigen::Matrix3d frame = some_tilt() * Eigen::AngleAxisd(spin_deg * kDegToRad, Eigen::Vector3d::UnitZ());
        for (int missing = 1; missing <= 9; ++missing) {
            for (int first_missing = 0; first_missing < 36; ++first_missing) {
                std::vector<Eigen::Vector3d> points;
                std::vector<double> seen_from_centre_deg;
                for (int i = 0; i < 36; ++i) {
                    if ((i - first_missing + 36) % 36 < missing) continue;
                    const Eigen::Vector3d local(ra * std::cos(10.0 * i * kDegToRad), rb * std::sin(10.0 * i * kDegToRad), 0.0);
                    points.push_back(Eigen::Vector3d(12.0, -3.5, 40.0) + frame * local);
                    seen_from_centre_deg.push_back(std::atan2(local.y(), local.x()) / kDegToRad);
                }
                std::sort(seen_from_centre_deg.begin(), seen_from_centre_deg.end());
                double gap = 360.0 + seen_from_centre_deg.front() - seen_from_centre_deg.back();
                for (std::size_t k = 1; k < seen_from_centre_deg.size(); ++k)
                    gap = std::max(gap, seen_from_centre_deg[k] - seen_from_centre_deg[k - 1]);
                EXPECT_NEAR(fit_planar_ellipse(points, "face +z").coverage_deg, 360.0 - gap, 1e-6)
                    << "spun " << spin_deg << " degrees, readings " << first_missing << " to "
                    << first_missing + missing - 1 << " left out";
            }
        }
    }
}

TEST(PlanarEllipse, RefusesTooFewPoints) {
    const auto points = ellipse_points(Eigen::Vector3d::Zero(), some_tilt(), 10.0, 9.0, 360.0, 5, 0.0, 1);
    try {
        fit_planar_ellipse(points, "face +x");
        FAIL() << "expected FitError";
    } catch (const FitError& e) {
        EXPECT_THAT(e.what(), HasSubstr("face +x"));
        EXPECT_THAT(e.what(), HasSubstr("too few"));
    }
}

TEST(PlanarEllipse, RefusesPointsOnALine) {
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 20; ++i) points.emplace_back(i * 1.0, 2.0 * i, 3.0);
    try {
        fit_planar_ellipse(points, "face -z");
        FAIL() << "expected FitError";
    } catch (const FitError& e) {
        EXPECT_THAT(e.what(), HasSubstr("face -z"));
        EXPECT_THAT(e.what(), HasSubstr("plane"));
    }
}

// Points on a hyperbola (arcs of 1.25 p^2 - 0.25 q^2 = 1, q from 0.3 to 1.6 on one branch and
// its mirror through the centre on the other, so the points spread along its diagonal, not its
// axes) in a tilted plane, turned in it to any angle, are no ellipse: refused whatever the fit's
// own axes in the plane (there the conic's a and c are both about 1/2).
TEST(PlanarEllipse, RefusesAHyperbolaAtAnyTurnInItsPlane) {
    const Eigen::Matrix3d tilt = some_tilt();
    for (int step = 0; step < 12; ++step) {
        const double turn = step * 15.0 * kDegToRad;
        std::vector<Eigen::Vector3d> points;
        for (int i = 0; i < 20; ++i) {
            const double q = 0.3 + 1.3 * i / 19.0, p = std::sqrt((1.0 + 0.25 * q * q) / 1.25);
            for (const double branch : {1.0, -1.0}) {
                const double x = branch * (p * std::cos(turn) - q * std::sin(turn));
                const double y = branch * (p * std::sin(turn) + q * std::cos(turn));
                points.push_back(Eigen::Vector3d(10.0, -20.0, 30.0) + tilt * Eigen::Vector3d(x, y, 0.0));
            }
        }
        EXPECT_THAT([&] { fit_planar_ellipse(points, "face +z"); },
                    ::testing::ThrowsMessage<FitError>(HasSubstr("face +z: the samples do not trace an ellipse")))
            << "turned " << step * 15 << " degrees";
    }
}
