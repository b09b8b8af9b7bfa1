#include "magcald/core/units.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace magcald::sim {
namespace {

// A stray field keeps its own direction: the body sees the Earth's field plus the stray one,
// whatever the pose, though the sum's model points its field north.
TEST(SensorModel, AStrayFieldAddsToTheEarthsInEveryPose) {
    const SensorModel earth(WorldField{50.0, 65.0}, SensorErrors{}, 1090.0, 1);
    const Eigen::Vector3d stray(4.0, -2.0, 3.0);
    StrayFieldSensor near = with_stray_field(earth, stray, 2);
    for (const Eigen::Quaterniond& pose : {level_orientation(0.0), level_orientation(123.0), face_orientation(0, -1, 40.0),
                                           euler_orientation(20.0, -35.0, 250.0)}) {
        near.model.set_orientation(near.world_turn * pose);
        const Eigen::Vector3d expected = pose.inverse() * (earth.field().vector_ut() + stray);
        EXPECT_LT((near.model.body_field_ut() - expected).norm(), 1e-9);
    }
}

TEST(SensorModel, LevelBodyFacingEastSeesNorthOnItsLeft) {
    SensorModel model(WorldField{50.0, 60.0}, SensorErrors{}, 1090.0, 1);
    model.set_orientation(level_orientation(90.0));
    const Eigen::Vector3d h = model.body_field_ut();
    EXPECT_NEAR(h.x(), 0.0, 1e-9);
    EXPECT_NEAR(h.y(), 25.0, 1e-9);  // y is left; north is on the left when facing east
    EXPECT_NEAR(h.z(), -50.0 * std::sin(60.0 / kRadToDeg), 1e-9);
}

TEST(SensorModel, HeadingOfLevelBodyIsAtan2OfHorizontalField) {
    SensorModel model(WorldField{48.0, 70.0}, SensorErrors{}, 1090.0, 1);
    for (double heading = 0.0; heading < 360.0; heading += 17.5) {
        model.set_orientation(level_orientation(heading));
        const Eigen::Vector3d h = model.body_field_ut();
        double got = std::atan2(h.y(), h.x()) * kRadToDeg;
        if (got < 0) got += 360.0;
        EXPECT_NEAR(got, heading, 1e-9) << "heading " << heading;
    }
}

TEST(SensorModel, FaceOrientationPutsTheNamedAxisUp) {
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    for (int axis = 0; axis < 3; ++axis) {
        for (int sign : {+1, -1}) {
            for (double turn : {0.0, 37.0, 180.0}) {
                const Eigen::Quaterniond q = face_orientation(axis, sign, turn);
                const Eigen::Vector3d body_axis = Eigen::Vector3d::Unit(axis) * sign;
                EXPECT_NEAR((q * body_axis - up).norm(), 0.0, 1e-12) << axis << sign << turn;
            }
        }
    }
}

TEST(SensorModel, TurningHalfWayNegatesTheHorizontalFieldOnly) {
    SensorModel model(WorldField{50.0, 65.0}, SensorErrors{}, 1090.0, 1);
    model.set_orientation(face_orientation(1, -1, 10.0));
    const Eigen::Vector3d a = model.body_field_ut();
    model.set_orientation(face_orientation(1, -1, 190.0));
    const Eigen::Vector3d b = model.body_field_ut();
    const Eigen::Vector3d centre = (a + b) / 2.0;
    // Only the vertical part survives, along the up axis (-y): V * (-e_y).
    EXPECT_NEAR(centre.y(), -model.field().vertical_ut(), 1e-9);
    EXPECT_NEAR(centre.x(), 0.0, 1e-9);
    EXPECT_NEAR(centre.z(), 0.0, 1e-9);
}

TEST(SensorModel, SamplesAreReproducibleForASeedAndNoisyAroundTheIdealReading) {
    std::mt19937_64 rng(7);
    const SensorErrors errors = random_sensor(RandomSensorSpec{}, rng);
    SensorModel a(WorldField{}, errors, 1090.0, 42);
    SensorModel b(WorldField{}, errors, 1090.0, 42);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    const int n = 4000;
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d sa = a.sample_counts();
        EXPECT_EQ(sa, b.sample_counts());
        EXPECT_EQ(sa, sa.array().round().matrix());
        sum += sa;
    }
    EXPECT_NEAR((sum / n - a.ideal_counts()).norm(), 0.0, 0.2);
}

TEST(SensorModel, DistortionOfAnErrorFreeBudgetIsIdentityAndGainErrorsScaleRows) {
    EXPECT_TRUE(make_distortion(ErrorBudget{}).isApprox(Eigen::Matrix3d::Identity()));
    ErrorBudget budget;
    budget.gain_error = Eigen::Vector3d(0.05, -0.02, 0.0);
    const Eigen::Matrix3d a = make_distortion(budget);
    EXPECT_NEAR(a(0, 0), 1.05, 1e-12);
    EXPECT_NEAR(a(1, 1), 0.98, 1e-12);
    EXPECT_NEAR(a(2, 2), 1.0, 1e-12);
}

}  // namespace
}  // namespace magcald::sim
