// The pure compass step behind the D-Bus properties: counts -> uT -> calibration -> mount -> heading.
#include "magcald/core/compass.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>

namespace magcald {
namespace {

TEST(Compass, CalibrationThenMountThenHeading) {
    CompassSettings settings;
    settings.calibration.matrix = Eigen::Vector3d(2, 1, 1).asDiagonal();
    settings.calibration.offset_ut = Eigen::Vector3d(10, 0, 0);
    settings.declination_deg = 5;
    // raw_uT (20, 10, -40) -> calibrated (20, 10, -40) -> heading atan2(10, 20).
    const CompassSample s = compute_sample(RawSample{{200, 100, -400}, false, 1000}, settings, 42);
    ASSERT_TRUE(s.valid);
    EXPECT_NEAR(s.field_ut.x(), 20, 1e-12);
    EXPECT_NEAR(s.field_ut.y(), 10, 1e-12);
    EXPECT_NEAR(s.field_ut.z(), -40, 1e-12);
    EXPECT_NEAR(s.field_strength_ut, std::sqrt(400 + 100 + 1600), 1e-12);
    EXPECT_NEAR(s.heading_deg, std::atan2(10, 20) * 180 / M_PI, 1e-9);
    EXPECT_NEAR(s.true_heading_deg, s.heading_deg + 5, 1e-9);
    EXPECT_EQ(s.timestamp_usec, 42u);

    // The mount rotation acts on the calibrated field (yaw 90: sensor x is body y).
    settings.mount = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const CompassSample m = compute_sample(RawSample{{200, 100, -400}, false, 1000}, settings, 42);
    EXPECT_NEAR(m.field_ut.x(), -10, 1e-12);
    EXPECT_NEAR(m.field_ut.y(), 20, 1e-12);
}

TEST(Compass, SaturationGivesNoValuesButKeepsTheCounts) {
    const CompassSample s = compute_sample(RawSample{{-4096, 10, 10}, true}, CompassSettings{}, 7);
    EXPECT_FALSE(s.valid);
    EXPECT_TRUE(std::isnan(s.heading_deg));
    EXPECT_TRUE(std::isnan(s.field_ut.x()));
    EXPECT_TRUE(std::isnan(s.field_strength_ut));
    EXPECT_EQ(s.raw.counts[0], -4096);
    EXPECT_EQ(s.timestamp_usec, 7u);
}

TEST(Compass, TheCountsAreConvertedWithTheGainTheyWereTakenAt) {
    // 1090 counts at 1090 LSB/G are 1 G = 100 uT; the same counts at 230 LSB/G are 474 uT.
    const CompassSample at_1090 = compute_sample(RawSample{{1090, 0, 0}, false, 1090}, CompassSettings{}, 0);
    const CompassSample at_230 = compute_sample(RawSample{{1090, 0, 0}, false, 230}, CompassSettings{}, 0);
    EXPECT_NEAR(at_1090.field_ut.x(), 100.0, 1e-9);
    EXPECT_NEAR(at_230.field_ut.x(), 1090.0 / 230.0 * 100.0, 1e-9);
    EXPECT_EQ(at_230.raw.gain_lsb_per_gauss, 230.0) << "the sample keeps its gain for a later recompute";
}

TEST(Compass, NoHorizontalFieldIsNoHeading) {
    const CompassSample s = compute_sample(RawSample{{0, 0, -500}}, CompassSettings{}, 1);
    EXPECT_TRUE(s.valid);
    EXPECT_TRUE(std::isnan(s.heading_deg));
    EXPECT_TRUE(std::isnan(s.true_heading_deg));
}

// The gyroscope shares the accelerometer's die: its rate turns into the body frame by the rotation
// the accelerometer's calibration holds, without the accelerometer's own scale errors.
TEST(Compass, AngularRateTurnsWithTheAccelerometerCalibrationsRotationOnly) {
    CompassSettings settings;
    settings.accel_mount = mount_rotation_matrix(Eigen::Vector3d(0, 0, 90));  // uncalibrated: the configured mount
    EXPECT_TRUE(body_angular_rate(Eigen::Vector3d(10, 0, 0), settings).isApprox(Eigen::Vector3d(0, 10, 0), 1e-12));
    const Eigen::Matrix3d rotation = mount_rotation_matrix(Eigen::Vector3d(5, -3, 30));
    settings.accel_calibration.matrix = rotation * Eigen::Vector3d(1.03, 0.97, 1.01).asDiagonal();
    settings.accel_calibration.offset_g = Eigen::Vector3d(0.05, 0, 0);
    const Eigen::Vector3d raw(3, -4, 12);
    const Eigen::Vector3d body = body_angular_rate(raw, settings);
    EXPECT_NEAR(body.norm(), raw.norm(), 1e-9);  // a rotation: no scale, no offset
    // R times a scale: the polar decomposition's rotation is R itself.
    EXPECT_TRUE(body.isApprox(rotation * raw, 1e-9));
    settings.mount = mount_rotation_matrix(Eigen::Vector3d(0, 0, 180));
    EXPECT_TRUE(body_angular_rate(raw, settings).isApprox(settings.mount * body, 1e-12));
}

// A calibration matrix that is a reflection (refused when read, but never let it turn the rate's
// sense) still turns the rate by a proper rotation: the nearest one with determinant +1.
TEST(Compass, AngularRateTurnsByAProperRotationEvenForAReflectedCalibration) {
    CompassSettings settings;
    settings.accel_calibration.matrix = Eigen::Vector3d(1.02, 0.98, -1.0).asDiagonal();
    Eigen::Matrix3d turn;
    for (int k = 0; k < 3; ++k) turn.col(k) = body_angular_rate(Eigen::Vector3d::Unit(k), settings);
    EXPECT_TRUE((turn.transpose() * turn).isIdentity(1e-12)) << turn;
    EXPECT_NEAR(turn.determinant(), 1.0, 1e-12) << turn;
}

// The accelerometer uncalibrated turns by the configured accel_mount onto the magnetometer, then
// by the mount into the body; calibrated on the brick's faces its calibration already holds that
// turn, so the configured accel_mount is not applied again: mount * M * (raw - offset).
TEST(Compass, SpecificForceTakesTheCalibrationInsteadOfTheConfiguredAccelMount) {
    CompassSettings settings;
    settings.accel_mount = mount_rotation_matrix(Eigen::Vector3d(0, 0, 90));
    settings.mount = mount_rotation_matrix(Eigen::Vector3d(180, 0, 0));
    const Eigen::Vector3d raw(0.25, -0.5, 0.75);
    EXPECT_TRUE(body_specific_force(raw, settings).isApprox(settings.mount * settings.accel_mount * raw, 1e-12));
    settings.accel_calibration.matrix = Eigen::Vector3d(1.02, 0.98, 1.01).asDiagonal();
    settings.accel_calibration.offset_g = Eigen::Vector3d(0.05, -0.02, 0.01);
    const Eigen::Vector3d calibrated =
        settings.accel_calibration.matrix * (raw - settings.accel_calibration.offset_g);
    EXPECT_TRUE(body_specific_force(raw, settings).isApprox(settings.mount * calibrated, 1e-12))
        << body_specific_force(raw, settings).transpose();
}

}  // namespace
}  // namespace magcald
