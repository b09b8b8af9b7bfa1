#include "magcald/core/stillness.hpp"
#include "magcald/core/turn_coverage.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

namespace magcald {
namespace {

TEST(WindowSpread, MeanAndSampleStdDevPerAxis) {
    const std::vector<Eigen::Vector3d> readings{{1, 10, 0}, {3, 10, 0}, {5, 10, 0}};
    const auto spread = window_spread(readings);
    EXPECT_DOUBLE_EQ(spread.mean.x(), 3.0);
    EXPECT_DOUBLE_EQ(spread.std_dev.x(), 2.0);
    EXPECT_DOUBLE_EQ(spread.std_dev.y(), 0.0);
}

// Two readings are the fewest with a spread (one degree of freedom); one has none.
TEST(WindowSpread, TwoReadingsHaveASpreadOneHasNone) {
    const std::vector<Eigen::Vector3d> two{{0, 0, 0}, {2, 0, 0}};
    EXPECT_DOUBLE_EQ(window_spread(two).std_dev.x(), std::sqrt(2.0));
    const std::vector<Eigen::Vector3d> one{{2, 0, 0}};
    EXPECT_EQ(window_spread(one).std_dev, Eigen::Vector3d::Zero());
    EXPECT_EQ(window_spread(one).mean, Eigen::Vector3d(2, 0, 0));
}

TEST(StillnessMonitor, NoiseOfTheExpectedSizeIsStill) {
    std::mt19937_64 rng(1);
    std::normal_distribution<double> noise(0.0, 2.0);
    StillnessMonitor monitor({20, 2.0, 3.0});
    for (int i = 0; i < 19; ++i) monitor.add({100 + noise(rng), -50 + noise(rng), 30 + noise(rng)});
    EXPECT_FALSE(monitor.still()) << "a window that is not full yet is not still";
    monitor.add({100, -50, 30});
    EXPECT_TRUE(monitor.still());
    EXPECT_LT(monitor.ratio(), 1.0);
}

TEST(StillnessMonitor, ATurningBrickIsNotStill) {
    StillnessMonitor monitor({20, 2.0, 3.0});
    // 200-count horizontal field turning at 30 degrees per reading window of 20 readings.
    for (int i = 0; i < 20; ++i) {
        const double a = i * 1.5 * std::numbers::pi / 180.0;
        monitor.add({200 * std::cos(a), 200 * std::sin(a), -470});
    }
    EXPECT_FALSE(monitor.still());
    EXPECT_GT(monitor.ratio(), 1.0);
}

TEST(StillnessMonitor, SlidesOverTheLatestReadings) {
    StillnessMonitor monitor({5, 2.0, 3.0});
    for (int i = 0; i < 5; ++i) monitor.add({i % 2 == 0 ? 0.0 : 100.0, 0, 0});
    EXPECT_FALSE(monitor.still());
    for (int i = 0; i < 5; ++i) monitor.add({7, 7, 7});
    EXPECT_TRUE(monitor.still());
    EXPECT_DOUBLE_EQ(monitor.spread().mean.x(), 7.0);
}

// 218 counts of horizontal field (20 uT at 1090 LSB/G) turning 0.04 degrees a reading (3 deg/s
// at 75 Hz): each 20-reading window moves 3 counts (its spread passes), its mean 15 counts
// over a 100-reading measurement (3 noise sigmas allow 6).
Eigen::Vector3d slowly_turned(int reading) {
    const double a = reading * 0.04 * std::numbers::pi / 180.0;
    return {218 * std::cos(a), 218 * std::sin(a), -470};
}

TEST(StillnessMonitor, ASlowTurnPassesTheWindowButNotTheDriftOverAMeasurement) {
    StillnessMonitor window_only({20, 2.0, 3.0});
    StillnessMonitor with_drift({20, 2.0, 3.0, 100, 3.0});
    for (int i = 0; i < 300; ++i) {
        window_only.add(slowly_turned(i));
        with_drift.add(slowly_turned(i));
    }
    EXPECT_TRUE(window_only.still()) << "the window alone cannot see a slow turn: ratio " << window_only.ratio();
    EXPECT_LT(with_drift.ratio(), 1.0);
    EXPECT_NEAR(with_drift.drift(), 218 * 4.0 * std::numbers::pi / 180.0, 0.5) << "100 readings of 0.04 degrees";
    EXPECT_DOUBLE_EQ(with_drift.allowed_drift(), 6.0);
    EXPECT_FALSE(with_drift.still());
}

// The spread allowed likewise takes the noise as at least one count: a window with a standard
// deviation of 1.5 counts against 0.5 counts of noise (factor 3) is half of the 3 counts allowed.
TEST(StillnessMonitor, TheSpreadAllowedTakesTheNoiseAsAtLeastOneCount) {
    WindowSpread spread;
    spread.std_dev = Eigen::Vector3d(0.5, 1.5, 1.0);
    EXPECT_DOUBLE_EQ(spread_ratio(spread, {20, 0.5, 3.0}), 0.5);
    EXPECT_DOUBLE_EQ(spread_ratio(spread, {20, 1.5, 3.0}), 1.0 / 3.0);
}

// The drift allowed is drift_factor times the noise, the noise taken as at least one count
// (a quieter chip still rounds to counts).
TEST(StillnessMonitor, TheAllowedDriftTakesTheNoiseAsAtLeastOneCount) {
    EXPECT_DOUBLE_EQ(StillnessMonitor({20, 0.5, 3.0, 100, 3.0}).allowed_drift(), 3.0);
    EXPECT_DOUBLE_EQ(StillnessMonitor({20, 1.5, 3.0, 100, 3.0}).allowed_drift(), 4.5);
    EXPECT_DOUBLE_EQ(StillnessMonitor({20, 0.5, 3.0, 100, 2.0}).allowed_drift(), 2.0);
}

// No drift is measured before the window has readings before it, nor without a drift span.
TEST(StillnessMonitor, NoDriftBeforeTheSpanHasReadingsOrWithoutASpan) {
    StillnessMonitor with_span({4, 2.0, 3.0, 100, 3.0});
    StillnessMonitor without({4, 2.0, 3.0});
    for (int i = 0; i < 4; ++i) {
        with_span.add(Eigen::Vector3d(10.0 * i, 0.0, 0.0));
        without.add(Eigen::Vector3d(10.0 * i, 0.0, 0.0));
    }
    EXPECT_EQ(with_span.drift(), 0.0) << "the window alone: nothing before it to drift from";
    for (int i = 4; i < 10; ++i) without.add(Eigen::Vector3d(10.0 * i, 0.0, 0.0));
    EXPECT_EQ(without.drift(), 0.0);
}

// The shortest drift span, one reading: the window's mean against the reading before it.
TEST(StillnessMonitor, ADriftSpanOfOneComparesTheWindowWithTheReadingBeforeIt) {
    StillnessMonitor monitor({4, 2.0, 3.0, 1, 3.0});
    for (int i = 0; i < 5; ++i) monitor.add(Eigen::Vector3d(i, 0.0, 0.0));
    EXPECT_TRUE(monitor.full());
    EXPECT_DOUBLE_EQ(monitor.drift(), 2.5) << "mean of 1..4 against 0";
}

TEST(StillnessMonitor, WithADriftSpanAStillBrickIsStillOnceTheSpanIsSeen) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 2.0);
    StillnessMonitor monitor({20, 2.0, 3.0, 100, 3.0});
    for (int i = 0; i < 119; ++i) monitor.add({100 + noise(rng), -50 + noise(rng), 30 + noise(rng)});
    EXPECT_FALSE(monitor.still()) << "119 readings: the window and the span before it are 120";
    monitor.add({100, -50, 30});
    EXPECT_TRUE(monitor.still()) << "ratio " << monitor.ratio() << ", drift " << monitor.drift();
    // A step of 8 counts (a bump) stays in the span until it has slid out of it.
    for (int i = 0; i < 20; ++i) monitor.add({108, -50, 30});
    EXPECT_FALSE(monitor.still()) << "drift " << monitor.drift();
    for (int i = 0; i < 100; ++i) monitor.add({108, -50, 30});
    EXPECT_TRUE(monitor.still());
}

TEST(FitCircle2d, RecoversCentreAndRadiusFromAnArc) {
    std::vector<Eigen::Vector2d> points;
    for (int deg = 0; deg <= 90; deg += 5) {
        const double a = deg * std::numbers::pi / 180.0;
        points.emplace_back(100 + 200 * std::cos(a), -50 + 200 * std::sin(a));
    }
    const auto circle = fit_circle_2d(points);
    ASSERT_TRUE(circle);
    EXPECT_NEAR(circle->centre.x(), 100, 1e-6);
    EXPECT_NEAR(circle->centre.y(), -50, 1e-6);
    EXPECT_NEAR(circle->radius, 200, 1e-6);
}

// Three points fix a circle: the fewest it takes.
TEST(FitCircle2d, ThreePointsAreEnoughAndTwoAreNot) {
    const std::vector<Eigen::Vector2d> three{{3.0, 0.0}, {-3.0, 0.0}, {0.0, 3.0}};
    const auto circle = fit_circle_2d(three);
    ASSERT_TRUE(circle);
    EXPECT_NEAR(circle->centre.norm(), 0.0, 1e-12);
    EXPECT_NEAR(circle->radius, 3.0, 1e-12);
    EXPECT_FALSE(fit_circle_2d(std::vector<Eigen::Vector2d>{{3.0, 0.0}, {-3.0, 0.0}}));
}

TEST(FitCircle2d, RefusesPointsOnALine) {
    const std::vector<Eigen::Vector2d> points{{0, 0}, {1, 1}, {2, 2}, {3, 3}};
    EXPECT_FALSE(fit_circle_2d(points));
}

// Readings of a turn on face +z: the plane is (y, x) for axis 2, so any order of the two
// in-plane axes must give the same coverage.
Eigen::Vector3d on_turn(double deg) {
    const double a = deg * std::numbers::pi / 180.0;
    return {100 + 200 * std::cos(a), -50 + 200 * std::sin(a), -470};
}

TEST(TurnCoverage, GrowsWithTheTurnAndReachesOneAfterAWholeTurn) {
    TurnCoverage coverage(2);
    for (int deg = 0; deg < 90; ++deg) coverage.add(on_turn(deg));
    EXPECT_NEAR(coverage.fraction(), 0.25, 0.03);
    for (int deg = 90; deg < 270; ++deg) coverage.add(on_turn(deg));
    EXPECT_NEAR(coverage.fraction(), 0.75, 0.03);
    for (int deg = 270; deg < 360; ++deg) coverage.add(on_turn(deg));
    EXPECT_DOUBLE_EQ(coverage.fraction(), 1.0);
    const auto centre = coverage.centre();
    ASSERT_TRUE(centre);
    EXPECT_NEAR((*centre - Eigen::Vector3d(100, -50, -470)).norm(), 0.0, 1e-6);
}

// No reading yet: nothing covered, no centre, and the mean along the axis and the excursion
// from it both 0 (not a reading never taken); after clear() the same.
TEST(TurnCoverage, NoReadingsAreNoTurn) {
    TurnCoverage coverage(2);
    const auto expect_empty = [&coverage] {
        EXPECT_EQ(coverage.count(), 0u);
        EXPECT_EQ(coverage.fraction(), 0.0);
        EXPECT_FALSE(coverage.centre());
        EXPECT_EQ(coverage.mean_normal(), 0.0);
        EXPECT_EQ(coverage.normal_excursion(), 0.0);
    };
    expect_empty();
    for (int deg = 0; deg < 360; ++deg) coverage.add(on_turn(deg));
    ASSERT_DOUBLE_EQ(coverage.mean_normal(), -470.0);
    coverage.clear();
    expect_empty();
}

TEST(TurnCoverage, NoiseWithoutATurnCoversNothing) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 2.0);
    TurnCoverage coverage(2);
    for (int i = 0; i < 500; ++i) coverage.add(on_turn(0) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    EXPECT_DOUBLE_EQ(coverage.fraction(), 0.0);
}

// A short arc fits its circle exactly, yet covers only its own angles; and an arc whose points
// span less than one radius (a 40-degree arc: chord 0.68 r) counts as no turn at all, since a
// noisy short arc can fit a small circle whose angles seem to go all round. At 70 degrees (chord
// 1.15 r) the covered bins count: 0..69 degrees are seven 10-degree bins.
TEST(TurnCoverage, AnArcSpanningLessThanItsRadiusCoversNothing) {
    TurnCoverage short_arc(2);
    for (int deg = 0; deg < 40; ++deg) short_arc.add(on_turn(deg));
    EXPECT_DOUBLE_EQ(short_arc.fraction(), 0.0);
    TurnCoverage longer_arc(2);
    for (int deg = 0; deg < 70; ++deg) longer_arc.add(on_turn(deg));
    EXPECT_NEAR(longer_arc.fraction(), 7.0 / 36.0, 1.01 / 36.0);
}

// Five readings of face +z at the centre and four `out` counts from it on the in-plane axes:
// a circle of radius exactly out / 1.5 (the mean squared distance, 4 out^2 / 9).
TurnCoverage centre_and_cross(double out) {
    TurnCoverage coverage(2);
    for (int i = 0; i < 5; ++i) coverage.add(Eigen::Vector3d(0.0, 0.0, -500.0));
    for (const auto& [x, y] : {std::pair{out, 0.0}, {0.0, out}, {-out, 0.0}, {0.0, -out}})
        coverage.add(Eigen::Vector3d(x, y, -500.0));
    return coverage;
}

// Only readings within half a radius of the circle count, both ends included. Four readings
// 150 counts out on the axes and five at the centre fit a circle of radius exactly 100 (the mean
// squared distance, 4 * 150^2 / 9): the four lie on 1.5 radii and cover their four bins, the
// five at the centre none.
TEST(TurnCoverage, AReadingExactlyOneAndAHalfRadiiOutStillCounts) {
    const TurnCoverage coverage = centre_and_cross(150.0);
    ASSERT_TRUE(coverage.circle());
    ASSERT_EQ(coverage.circle()->radius, 100.0);
    EXPECT_DOUBLE_EQ(coverage.fraction(), 4.0 / 36.0);
}

// The smallest turn that counts is min_radius_counts itself (40 counts): the same pattern 60
// counts out fits a circle of radius exactly 40, and its four readings cover their bins.
TEST(TurnCoverage, ACircleOfExactlyTheSmallestRadiusCounts) {
    const TurnCoverage coverage = centre_and_cross(60.0);
    ASSERT_TRUE(coverage.circle());
    ASSERT_EQ(coverage.circle()->radius, TurnCoverageOptions{}.min_radius_counts);
    EXPECT_DOUBLE_EQ(coverage.fraction(), 4.0 / 36.0);
}

// Readings far inside the circle (a jolt, a reading taken mid-swing) cover no angle: half a turn
// of 180 readings plus four strays a fifth of a radius from the centre, toward the unturned half,
// still cover the half turn's bins: 18, and one more at each end, as the strays pull the fitted
// circle toward them (the strays' own four bins, 2, 6, 10 and 14, stay empty).
TEST(TurnCoverage, ReadingsNearTheCentreCoverNoAngle) {
    TurnCoverage coverage(2);
    for (int deg = 0; deg < 180; ++deg) coverage.add(on_turn(deg));
    for (const double deg : {200.0, 240.0, 280.0, 320.0}) {
        const double a = deg * std::numbers::pi / 180.0;
        coverage.add({100 + 40 * std::cos(a), -50 + 40 * std::sin(a), -470});
    }
    EXPECT_GE(coverage.fraction(), 18.0 / 36.0);
    EXPECT_LE(coverage.fraction(), 20.0 / 36.0);
}

// The circle itself has no size floor (the fraction's is min_radius_counts): a circle of half a
// count is found like any other.
TEST(TurnCoverage, ACircleUnderOneCountIsStillACircle) {
    TurnCoverage coverage(2);
    for (int deg = 0; deg < 360; deg += 10) {
        const double a = deg * std::numbers::pi / 180.0;
        coverage.add({3.0 + 0.5 * std::cos(a), -2.0 + 0.5 * std::sin(a), -470});
    }
    const auto circle = coverage.circle();
    ASSERT_TRUE(circle);
    EXPECT_NEAR(circle->radius, 0.5, 1e-9);
    EXPECT_NEAR((circle->centre - Eigen::Vector2d(3.0, -2.0)).norm(), 0.0, 1e-9);
}

TEST(TurnCoverage, TracksHowFarReadingsLeaveThePlane) {
    TurnCoverage coverage(0);
    coverage.add({10, 0, 0});
    coverage.add({30, 0, 0});
    EXPECT_DOUBLE_EQ(coverage.mean_normal(), 20.0);
    EXPECT_DOUBLE_EQ(coverage.normal_excursion(), 10.0);
    TurnCoverage flat(0);   // readings in one plane: no excursion at all
    for (double x : {10.0, 10.0, 10.0}) flat.add({x, 0, 0});
    EXPECT_EQ(flat.normal_excursion(), 0.0);
    TurnCoverage slight(0);
    slight.add({10.0, 0, 0});
    slight.add({10.5, 0, 0});
    EXPECT_DOUBLE_EQ(slight.normal_excursion(), 0.25);
}

}  // namespace
}  // namespace magcald
