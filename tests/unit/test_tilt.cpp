// Tilt compensation against an oracle built from rotation matrices: a body turned by yaw,
// pitch and roll sees the world's field and gravity through R^T, and its heading is the
// compass direction of its x axis in the world.
#include "magcald/core/compass.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/units.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <optional>
#include <random>

using namespace magcald;

namespace {
// Named apart from the other unit tests' helpers: the tests are compiled as unity units.
namespace tilt_test {

// World frame x north, y west, z up. Yaw clockwise from north (a negative turn about up),
// then nose up (a negative turn about body y, which points left), then the right side down
// (a positive turn about body x): body to world.
Eigen::Matrix3d body_to_world(double roll_deg, double pitch_deg, double yaw_deg) {
    return (Eigen::AngleAxisd(-yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(-pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(roll_deg * kDegToRad, Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
}

Eigen::Vector3d world_field(double strength, double inclination_deg) {
    return {strength * std::cos(inclination_deg * kDegToRad), 0.0, -strength * std::sin(inclination_deg * kDegToRad)};
}

// The compass direction of body x in the world, degrees clockwise from north: the oracle.
double true_heading_of_x(const Eigen::Matrix3d& r) {
    const Eigen::Vector3d x = r.col(0);
    const double heading = std::atan2(-x.y(), x.x()) * kRadToDeg;  // east is -y
    return heading < 0.0 ? heading + 360.0 : heading;
}

double angle_difference(double a, double b) { return std::remainder(a - b, 360.0); }

}  // namespace tilt_test
}  // namespace

TEST(TiltFromSpecificForce, LevelIsZeroAndTheSignsFollowTheBodyFrame) {
    const auto level = tilt_from_specific_force({0.0, 0.0, 1.0});
    ASSERT_TRUE(level);
    EXPECT_EQ(level->pitch_deg, 0.0);
    EXPECT_EQ(level->roll_deg, 0.0);
    // Nose up: the up direction leans toward body x.
    const double s = std::sin(10.0 * kDegToRad), c = std::cos(10.0 * kDegToRad);
    EXPECT_NEAR(tilt_from_specific_force({s, 0.0, c})->pitch_deg, 10.0, 1e-12);
    // Right side down: the left side (y) rises, so up leans toward +y.
    EXPECT_NEAR(tilt_from_specific_force({0.0, s, c})->roll_deg, 10.0, 1e-12);
    EXPECT_NEAR(tilt_from_specific_force({0.0, -s, c})->roll_deg, -10.0, 1e-12);
    // Upside down is a roll of 180, never -180 (the range is (-180, 180]).
    EXPECT_EQ(tilt_from_specific_force({0.0, 0.0, -1.0})->roll_deg, 180.0);
    EXPECT_EQ(tilt_from_specific_force({0.0, -0.0, -1.0})->roll_deg, 180.0);
}

TEST(TiltFromSpecificForce, RecoversThePitchAndRollOfConstructedOrientations) {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> pitch(-89.0, 89.0), roll(-179.9, 179.9), yaw(0.0, 360.0), g(0.3, 3.0);
    for (int i = 0; i < 2000; ++i) {
        const double p = pitch(rng), r = roll(rng);
        const Eigen::Matrix3d body = tilt_test::body_to_world(r, p, yaw(rng));
        const auto tilt = tilt_from_specific_force(body.transpose() * Eigen::Vector3d(0.0, 0.0, g(rng)));
        ASSERT_TRUE(tilt);
        EXPECT_NEAR(tilt->pitch_deg, p, 1e-9);
        EXPECT_NEAR(tilt->roll_deg, r, 1e-9);
    }
}

TEST(TiltFromSpecificForce, AZeroOrNonFiniteForceHasNoTilt) {
    EXPECT_FALSE(tilt_from_specific_force(Eigen::Vector3d::Zero()));
    EXPECT_FALSE(tilt_from_specific_force({std::nan(""), 0.0, 1.0}));
    EXPECT_FALSE(tilt_from_specific_force({0.0, std::numeric_limits<double>::infinity(), 1.0}));
}

TEST(TiltHeading, IsTheTrueHeadingOfBodyXAtAnyTiltUpTo75Degrees) {
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> tilt(-75.0, 75.0), yaw(0.0, 360.0), incl(-80.0, 80.0), strength(5.0, 70.0),
        g(0.5, 2.0);
    for (int i = 0; i < 5000; ++i) {
        const double inclination = incl(rng);
        const Eigen::Matrix3d r = tilt_test::body_to_world(tilt(rng), tilt(rng), yaw(rng));
        const Eigen::Vector3d field = r.transpose() * tilt_test::world_field(strength(rng), inclination);
        const Eigen::Vector3d force = r.transpose() * Eigen::Vector3d(0.0, 0.0, g(rng));
        const TiltHeading got = tilt_compensated_heading(field, force);
        ASSERT_TRUE(got.heading_deg) << got.why_not;
        EXPECT_TRUE(got.why_not.empty());
        EXPECT_NEAR(tilt_test::angle_difference(*got.heading_deg, tilt_test::true_heading_of_x(r)), 0.0, 1e-9);
        EXPECT_GE(*got.heading_deg, 0.0);
        EXPECT_LT(*got.heading_deg, 360.0);
        EXPECT_NEAR(got.inclination_deg, inclination, 1e-9);
    }
}

// The compass step's use of it: every figure of a tilted sample set from the one specific
// force, and none (NaN, with the reason) where the tilt or the field is missing.
TEST(ApplyTilt, GivesATiltedSampleItsHeadingTrueHeadingPitchRollAndInclination) {
    const Eigen::Matrix3d r = tilt_test::body_to_world(-20.0, 30.0, 200.0);
    const Eigen::Vector3d force = r.transpose() * Eigen::Vector3d::UnitZ();
    CompassSample tilted;
    tilted.valid = true;
    tilted.field_ut = r.transpose() * tilt_test::world_field(50.0, 65.0);
    EXPECT_EQ(apply_tilt(tilted, force, 7.5), "");
    EXPECT_TRUE(tilted.tilt_compensated);
    EXPECT_NEAR(tilt_test::angle_difference(tilted.heading_deg, 200.0), 0.0, 1e-9);
    EXPECT_NEAR(tilt_test::angle_difference(tilted.true_heading_deg, 207.5), 0.0, 1e-9);
    EXPECT_NEAR(tilted.pitch_deg, 30.0, 1e-9);
    EXPECT_NEAR(tilted.roll_deg, -20.0, 1e-9);
    EXPECT_NEAR(tilted.inclination_deg, 65.0, 1e-9);
    EXPECT_EQ(tilted.gravity_g, force);

    CompassSample unknown = tilted;
    EXPECT_EQ(apply_tilt(unknown, std::nullopt, 7.5), "the tilt is not known");
    EXPECT_FALSE(unknown.tilt_compensated);
    EXPECT_TRUE(std::isnan(unknown.heading_deg) && std::isnan(unknown.true_heading_deg));
    EXPECT_TRUE(std::isnan(unknown.pitch_deg) && std::isnan(unknown.roll_deg) && std::isnan(unknown.gravity_g.x()));

    CompassSample saturated = tilted;
    saturated.valid = false;
    EXPECT_EQ(apply_tilt(saturated, force, 7.5), "no valid field");
    EXPECT_FALSE(saturated.tilt_compensated);
    EXPECT_TRUE(std::isnan(saturated.heading_deg) && std::isnan(saturated.true_heading_deg));
    EXPECT_NEAR(saturated.pitch_deg, 30.0, 1e-9) << "the tilt is known without the field";
}

TEST(TiltHeading, EqualsTheLevelFormulaForALevelBody) {
    std::mt19937_64 rng(13);
    std::normal_distribution<double> component(0.0, 30.0);
    for (int i = 0; i < 2000; ++i) {
        const Eigen::Vector3d field(component(rng), component(rng), -std::abs(component(rng)));
        if (std::hypot(field.x(), field.y()) < 0.02 * field.norm()) continue;  // along the vertical: refused
        const TiltHeading got = tilt_compensated_heading(field, {0.0, 0.0, 1.0});
        ASSERT_TRUE(got.heading_deg);
        const double level = *heading_degrees(field.x(), field.y());
        EXPECT_NEAR(tilt_test::angle_difference(*got.heading_deg, level), 0.0, 1e-9);
        EXPECT_NEAR(got.inclination_deg, level_inclination_degrees(field.x(), field.y(), field.z()), 1e-9);
    }
}

TEST(TiltHeading, IsTheSameAtEveryRoll) {
    const Eigen::Vector3d world = tilt_test::world_field(50.0, 65.0);
    for (double roll = -179.0; roll <= 180.0; roll += 7.0) {
        const Eigen::Matrix3d r = tilt_test::body_to_world(roll, 30.0, 200.0);
        const TiltHeading got =
            tilt_compensated_heading(r.transpose() * world, r.transpose() * Eigen::Vector3d::UnitZ());
        ASSERT_TRUE(got.heading_deg) << "roll " << roll;
        EXPECT_NEAR(*got.heading_deg, 200.0, 1e-9) << "roll " << roll;
    }
}

// The simulator builds its poses its own way (quaternions, sim::euler_orientation): the same
// headings through it.
TEST(TiltHeading, AgreesWithTheSimulatorsOrientations) {
    sim::SensorModel model(sim::WorldField{48.0, 70.0}, sim::SensorErrors{}, 1090.0, 1);
    for (double roll : {-60.0, -5.0, 0.0, 33.0, 75.0})
        for (double pitch : {-70.0, -20.0, 0.0, 45.0, 79.0})
            for (double yaw = 0.0; yaw < 360.0; yaw += 30.0) {
                const Eigen::Quaterniond q = sim::euler_orientation(roll, pitch, yaw);
                model.set_orientation(q);
                const TiltHeading got =
                    tilt_compensated_heading(model.body_field_ut(), q.inverse() * Eigen::Vector3d::UnitZ());
                ASSERT_TRUE(got.heading_deg) << got.why_not;
                EXPECT_NEAR(tilt_test::angle_difference(*got.heading_deg, yaw), 0.0, 1e-9);
                const auto tilt = tilt_from_specific_force(q.inverse() * Eigen::Vector3d::UnitZ());
                EXPECT_NEAR(tilt->pitch_deg, pitch, 1e-9);
                EXPECT_NEAR(tilt->roll_deg, roll, 1e-9);
            }
}

TEST(TiltHeading, DependsOnTheReadingsDirectionsOnly) {
    const Eigen::Matrix3d r = tilt_test::body_to_world(-30.0, 40.0, 77.0);
    const Eigen::Vector3d field = r.transpose() * tilt_test::world_field(1.0, 66.0);
    const Eigen::Vector3d up = r.transpose() * Eigen::Vector3d::UnitZ();
    for (double scale : {1e-300, 1e-160, 1e-3, 1.0, 1e3, 1e160, 1e300}) {
        const TiltHeading got = tilt_compensated_heading(scale * field, up / scale);
        ASSERT_TRUE(got.heading_deg) << scale << ": " << got.why_not;
        EXPECT_NEAR(*got.heading_deg, 77.0, 1e-9) << scale;
        EXPECT_NEAR(got.inclination_deg, 66.0, 1e-9) << scale;
    }
}

TEST(TiltHeading, RefusesAPitchBeyondTheLimit) {
    const Eigen::Vector3d world = tilt_test::world_field(50.0, 60.0);
    for (double pitch : {84.0, -84.0, 80.01, 89.999}) {
        const Eigen::Matrix3d r = tilt_test::body_to_world(10.0, pitch, 45.0);
        const TiltHeading got =
            tilt_compensated_heading(r.transpose() * world, r.transpose() * Eigen::Vector3d::UnitZ());
        EXPECT_FALSE(got.heading_deg) << "pitch " << pitch;
        EXPECT_NE(got.why_not.find("beyond the 80-degree limit"), std::string::npos) << got.why_not;
        EXPECT_NE(got.why_not.find(pitch > 0 ? "straight up" : "straight down"), std::string::npos) << got.why_not;
        EXPECT_NEAR(got.inclination_deg, 60.0, 1e-9);  // still known: it needs no heading
    }
    const Eigen::Matrix3d r = tilt_test::body_to_world(0.0, 84.0, 0.0);
    EXPECT_EQ(
        tilt_compensated_heading(r.transpose() * world, r.transpose() * Eigen::Vector3d::UnitZ()).why_not,
        "pitch 84.0 degrees is beyond the 80-degree limit: the body's x axis points nearly straight up, so it has "
        "no heading");
    // Just inside the limit the heading is still made, and right.
    const Eigen::Matrix3d inside = tilt_test::body_to_world(-20.0, 79.9, 123.0);
    const TiltHeading got =
        tilt_compensated_heading(inside.transpose() * world, inside.transpose() * Eigen::Vector3d::UnitZ());
    ASSERT_TRUE(got.heading_deg) << got.why_not;
    EXPECT_NEAR(*got.heading_deg, 123.0, 1e-9);
}

TEST(TiltHeading, RefusesAZeroOrNonFiniteReading) {
    const Eigen::Vector3d field(20.0, 0.0, -40.0);
    TiltHeading got = tilt_compensated_heading(field, Eigen::Vector3d::Zero());
    EXPECT_FALSE(got.heading_deg);
    EXPECT_EQ(got.why_not, "no specific force (the accelerometer reads zero)");
    EXPECT_TRUE(std::isnan(got.inclination_deg));
    got = tilt_compensated_heading(field, {std::nan(""), 0.0, 1.0});
    EXPECT_FALSE(got.heading_deg);
    EXPECT_EQ(got.why_not, "no specific force (the accelerometer reading is not a finite number)");
    got = tilt_compensated_heading(Eigen::Vector3d::Zero(), {0.0, 0.0, 1.0});
    EXPECT_FALSE(got.heading_deg);
    EXPECT_EQ(got.why_not, "no magnetic field (the magnetometer reads zero)");
    got = tilt_compensated_heading({1.0, std::numeric_limits<double>::infinity(), 0.0}, {0.0, 0.0, 1.0});
    EXPECT_FALSE(got.heading_deg);
    EXPECT_EQ(got.why_not, "no magnetic field (the magnetometer reading is not a finite number)");
}

TEST(TiltHeading, RefusesAFieldAlongTheVertical) {
    for (double inclination : {90.0, -90.0, 89.9}) {
        const Eigen::Matrix3d r = tilt_test::body_to_world(15.0, -25.0, 300.0);
        const TiltHeading got = tilt_compensated_heading(r.transpose() * tilt_test::world_field(55.0, inclination),
                                                         r.transpose() * Eigen::Vector3d::UnitZ());
        EXPECT_FALSE(got.heading_deg) << inclination;
        EXPECT_EQ(got.why_not.rfind("the field is along the vertical", 0), 0u) << got.why_not;
        EXPECT_NEAR(got.inclination_deg, inclination, 1e-6);
    }
    // Straight down (up) the vertical in any direction of the body, the dip is 90 (-90) degrees,
    // never NaN: the two unit vectors' dot product may round a hair past -1 (1).
    std::mt19937_64 rng(75);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int i = 0; i < 2000; ++i) {
        const Eigen::Vector3d up(normal(rng), normal(rng), normal(rng));
        const TiltHeading down = tilt_compensated_heading(-37.0 * up, up);
        EXPECT_NEAR(down.inclination_deg, 90.0, 1e-5) << up.transpose();  // asin is steep at 1: an ulp is 1e-6 deg
        EXPECT_NEAR(tilt_compensated_heading(37.0 * up, up).inclination_deg, -90.0, 1e-5) << up.transpose();
    }
    // 89 degrees of dip still has a horizontal part to give a heading.
    const Eigen::Matrix3d r = tilt_test::body_to_world(15.0, -25.0, 300.0);
    const TiltHeading got = tilt_compensated_heading(r.transpose() * tilt_test::world_field(55.0, 89.0),
                                                     r.transpose() * Eigen::Vector3d::UnitZ());
    ASSERT_TRUE(got.heading_deg) << got.why_not;
    EXPECT_NEAR(*got.heading_deg, 300.0, 1e-9);
}
