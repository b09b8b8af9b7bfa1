// The daemon with an accelerometer, on the simulated boards that carry one (GY-87: an MPU6050
// with the HMC5883L behind its I2C bypass; GY-85: an ADXL345 beside it): the bypass opened and
// said, the tilt-compensated heading against the simulated body's true heading at tilts where
// the level formula is far off, pitch and roll against the pose, a shake held then dropped, the
// 80-degree limit, a plain board without one, an accelerometer that goes away, saturation and a
// calibration made with another accelerometer family. Real daemon, real dbus-daemon.
#include "dbus_tilt_support.hpp"

#include "magcald/core/heading.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

struct TiltPose {
    double roll, pitch, yaw;
};

TEST(DbusTilt, OnAGy87TheTiltCompensatedHeadingIsTheTrueOneWhereTheLevelFormulaIsFarOff) {
    // The accelerometer alone: the poses below are jumps, which a gyroscope does not see (the
    // filter would reject the new vertical and field as a disturbance: test_dbus_fusion.cpp).
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Gyroscope]\nEnabled=no\n", {"heading 0"}));
    EXPECT_THAT(f.daemon_log(), HasSubstr("the I2C bypass of the MPU6050 at 0x68 is on"));
    EXPECT_EQ(f.client().get_string("Chip"), "HMC5883L") << "found behind the bypass";
    EXPECT_EQ(f.client().get_string("AccelerometerChip"), "MPU6050");
    tilt_calibrate_exactly(f, "MPU6050");
    for (const TiltPose pose : {TiltPose{20, -30, 45}, TiltPose{-35, 25, 200}, TiltPose{10, 40, 300}}) {
        f.control(fmt::format("orient {} {} {}", pose.roll, pose.pitch, pose.yaw));
        ASSERT_TRUE(eventually(
            [&] {
                return f.client().get_string("TiltState") == "steady" &&
                       std::abs(f.client().get_double("Pitch") - pose.pitch) < 1.0;
            },
            10s))
            << f.client().get_string("TiltDetail");
        ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
        const double heading = tilt_mean_heading(f.client(), 30);
        EXPECT_NEAR(heading_difference(heading, pose.yaw), 0.0, 0.5) << "yaw " << pose.yaw;
        EXPECT_NEAR(f.client().get_double("Pitch"), pose.pitch, 0.3);
        EXPECT_NEAR(f.client().get_double("Roll"), pose.roll, 0.3);
        EXPECT_TRUE(f.client().get_bool("TiltCompensated"));
        // The oracle's own check: at this tilt formula 1.2 on the same field is far from the truth.
        const Eigen::Vector3d field = f.client().get_field();
        const double level = *heading_degrees(field.x(), field.y());
        EXPECT_GT(std::abs(heading_difference(level, pose.yaw)), 5.0) << "the tilt must matter at yaw " << pose.yaw;
    }
    const auto gravity = run_command(f.busctl() + " get-property org.magcald.Magnetometer1 /org/magcald/Magnetometer1 "
                                                  "org.magcald.Magnetometer1 Gravity");
    EXPECT_THAT(gravity.out, HasSubstr("(ddd) ")) << "a struct of three doubles, in g";
    EXPECT_EQ(f.client().get_string("State"), "running");
}

TEST(DbusTilt, AShakeHoldsTheLastTiltForTiltHoldSecThenTheHeadingIsNoneAndStateDetailSaysWhy) {
    // The accelerometer alone (the gyroscope would carry the tilt through the shake: test_dbus_fusion.cpp).
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Accelerometer]\nTiltHoldSec=1\n[Gyroscope]\nEnabled=no\n",
                               {"orient 0 20 90"}));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "steady"; }, 10s));
    f.control("shake 0.5");
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "holding"; }, 5s));
    EXPECT_TRUE(std::isfinite(f.client().get_double("Heading"))) << "a held tilt still gives a heading";
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("held tilt"));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "unknown"; }, 5s));
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    EXPECT_TRUE(std::isnan(f.client().get_double("Heading"))) << "never a heading from a tilt nothing measures";
    EXPECT_FALSE(f.client().get_bool("TiltCompensated"));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("no heading: the body accelerates"));
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("for more than 1.0 s"));
    EXPECT_EQ(f.client().get_string("State"), "running") << "the magnetometer is fine";
    f.control("shake 0");
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "steady"; }, 5s));
    ASSERT_TRUE(eventually([&] { return std::isfinite(f.client().get_double("Heading")); }, 5s));
    EXPECT_EQ(f.client().get_string("StateDetail"), "");
}

TEST(DbusTilt, BeyondEightyDegreesOfPitchThereIsNoHeadingAndTheWordsSayWhy) {
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n", {"orient 0 85 30"}));
    tilt_calibrate_exactly(f, "MPU6050");
    ASSERT_TRUE(eventually([&] { return std::abs(f.client().get_double("Pitch") - 85) < 1; }, 10s));
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    EXPECT_TRUE(std::isnan(f.client().get_double("Heading")));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("80"));
    f.control("orient 0 70 30");
    ASSERT_TRUE(eventually([&] { return std::isfinite(f.client().get_double("Heading")); }, 10s));
}

TEST(DbusTilt, APlainBoardHasNoAccelerometerAndKeepsTheLevelHeadingSayingSo) {
    DaemonFixture f(tilt_board("sim", ""));
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    EXPECT_EQ(f.client().get_string("TiltState"), "none");
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("no accelerometer answered"));
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("0x68: nothing answered"));
    EXPECT_EQ(f.client().get_string("AccelerometerChip"), "");
    EXPECT_FALSE(f.client().get_bool("TiltCompensated"));
    EXPECT_TRUE(std::isnan(f.client().get_double("Pitch")));
    EXPECT_TRUE(std::isfinite(f.client().get_double("Heading"))) << "the level formula, as before";
    EXPECT_EQ(f.client().get_string("StateDetail"), "") << "no accelerometer is not a fault";
}

TEST(DbusTilt, AnAccelerometerThatGoesAwayIsNamedAndComesBackWhileTheDaemonRuns) {
    DaemonFixture f(tilt_board("sim:gy85", "[Sensor]\nSampleRate=50\n[Accelerometer]\nTiltHoldSec=0.5\n"));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("AccelerometerChip") == "ADXL345"; }, 10s));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "steady"; }, 5s));
    f.control("accel none");
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "unknown"; }, 10s));
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("the accelerometer failed"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("accelerometer: "));
    EXPECT_EQ(f.client().get_string("State"), "running");
    f.control("accel adxl345");
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "steady"; }, 15s))
        << f.client().get_string("TiltDetail");
    ASSERT_TRUE(eventually([&] { return std::isfinite(f.client().get_double("Heading")); }, 5s));
}

TEST(DbusTilt, ShakenBeyondItsRangeTheAccelerometerIsSaidToOverRange) {
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Accelerometer]\nRange=2\n"));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "steady"; }, 10s));
    f.control("shake 3");
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltDetail").find("over-ranged") != std::string::npos; },
                           5s))
        << f.client().get_string("TiltDetail");
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("+-2 g range"));
}

TEST(DbusTilt, ACalibrationMadeWithAnotherAccelerometerIsRefusedForTheAccelerometerOnly) {
    DaemonFixture f(tilt_board("sim:gy85", "[Sensor]\nSampleRate=50\n"));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("AccelerometerChip") == "ADXL345"; }, 10s));
    tilt_calibrate_exactly(f, "MPU6050");
    ASSERT_TRUE(eventually(
        [&] { return f.client().get_string("StateDetail").find("made with an MPU6050") != std::string::npos; }, 5s))
        << f.client().get_string("StateDetail");
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("the accelerometer found is an ADXL345"));
    EXPECT_TRUE(f.client().get_bool("Calibrated")) << "the magnetometer's calibration still applies";
}

TEST(DbusTilt, AGy87UsedAsAPlainCompassStillOpensTheBypassForItsMagnetometer) {
    DaemonFixture f(tilt_board("sim:gy87", "[Accelerometer]\nChip=none\n"));
    EXPECT_EQ(f.client().get_string("Chip"), "HMC5883L");
    EXPECT_EQ(f.client().get_string("TiltState"), "none");
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("Chip=none"));
    EXPECT_EQ(f.client().get_string("AccelerometerChip"), "");
}

// The bypass is opened again before every search for the magnetometer (a chip that failed
// is searched for afresh); the log tells a change in it, not every opening.
TEST(DbusTilt, TheBypassOpenedAgainAfterABusErrorIsNotSaidAgain) {
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Accelerometer]\nChip=none\n"));
    const std::string opened = "the I2C bypass of the MPU6050 at 0x68 is on";
    const auto times_said = [&](const std::string& words) { return occurrences(f.daemon_log(), words); };
    ASSERT_EQ(times_said(opened), 1) << f.daemon_log();
    f.control("fault eio 1");  // one failed transfer: the magnetometer is searched for again
    ASSERT_TRUE(eventually([&] { return times_said("is back after") == 1; }, 10s)) << f.daemon_log();
    EXPECT_EQ(times_said("cannot open the I2C bypass"), 0) << f.daemon_log();
    EXPECT_EQ(times_said(opened), 1) << "opened again, unchanged: " << f.daemon_log();
}

// The accelerometer turned a quarter on the board and not calibrated: [Accelerometer]
// MountRotation= puts it onto the magnetometer's axes; without it nose-up reads as a roll.
TEST(DbusTilt, AnUncalibratedAccelerometerTurnedAQuarterNeedsItsMountRotation) {
    const std::vector<std::string> turned{"accel-mount 0 0 90", "orient 0 30 0"};
    DaemonFixture wrong(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n", turned));
    ASSERT_TRUE(eventually([&] { return wrong.client().get_string("TiltState") == "steady"; }, 10s));
    ASSERT_TRUE(wait_for_fresh_sample(wrong.client(), 5s));
    EXPECT_NEAR(std::abs(wrong.client().get_double("Roll")), 30.0, 6.0) << "the nose-up read on the wrong axis";
    EXPECT_NEAR(wrong.client().get_double("Pitch"), 0.0, 6.0);

    DaemonFixture right(
        tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Accelerometer]\nMountRotation=0 0 90\n", turned));
    ASSERT_TRUE(eventually([&] { return right.client().get_string("TiltState") == "steady"; }, 10s));
    ASSERT_TRUE(wait_for_fresh_sample(right.client(), 5s));
    // Uncalibrated: within the MPU6050's offsets and scale (a few degrees).
    EXPECT_NEAR(right.client().get_double("Pitch"), 30.0, 6.0);
    EXPECT_NEAR(right.client().get_double("Roll"), 0.0, 6.0);
}

TEST(DbusTilt, AFixedAccelerometerThatIsNotThereIsAFaultNamingWhatWasTried) {
    DaemonFixture f(tilt_board("sim:gy87", "[Accelerometer]\nChip=adxl345\n"));
    ASSERT_TRUE(eventually(
        [&] { return f.client().get_string("TiltDetail").find("no usable accelerometer") != std::string::npos; }, 10s))
        << f.client().get_string("TiltDetail");
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("Chip=ADXL345"));
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("0x53"));
    EXPECT_EQ(f.client().get_string("State"), "running");
}

}  // namespace
}  // namespace magcald::testing
