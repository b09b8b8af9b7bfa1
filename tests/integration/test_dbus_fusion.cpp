// The daemon with the MPU6050's gyroscope (issue #20) on the simulated GY-87: the attitude
// filter settling after start-up and after a new calibration, its Attitude quaternion against
// Heading and the simulated pose, the gyroscope's bias and temperature against the simulated
// chip's, a shake the gyroscope carries the heading through (the accelerometer alone drops it:
// test_dbus_tilt.cpp), a turn's RateOfTurn and heading, a FIFO overflow counted, worded and
// recovered from, and the boards or settings without a gyroscope. Real daemon, real
// dbus-daemon, busctl for the struct properties.
//
// The simulator runs in real time: each test waits for the filter's start-up ramp (3 s, run
// again once the rest detector has learnt the gyroscope's bias: about 5 s in all).
#include "dbus_tilt_support.hpp"

#include "magcald/core/heading.hpp"
#include "magcald/sim/sim_mpu6050.hpp"

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <thread>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr double kFusionRadToDeg = 180.0 / std::numbers::pi;

// A struct of doubles as busctl shows it ("(dddd) 0.5 0.5 nan 1"): the signature checked, the
// numbers parsed (nan included). Empty, with a failure recorded, when it is not that struct.
std::vector<double> fusion_struct_property(const DaemonFixture& f, const std::string& property,
                                           const std::string& signature) {
    const CommandResult result = run_command(f.busctl() + " get-property " + kObject + " " + property);
    const std::string prefix = signature + " ";
    if (result.exit_code != 0 || !result.out.starts_with(prefix)) {
        ADD_FAILURE() << property << ": busctl said \"" << result.out << "\" " << result.err;
        return {};
    }
    std::vector<double> values;
    std::istringstream in(result.out.substr(prefix.size()));
    for (std::string word; in >> word;) values.push_back(std::strtod(word.c_str(), nullptr));
    if (values.size() != signature.size() - 2) ADD_FAILURE() << property << ": " << result.out;
    return values;
}

// Attitude as a quaternion (w, x, y, z), body FLU -> NWU; nullopt (a failure recorded) when it
// is not four numbers.
std::optional<Eigen::Quaterniond> fusion_attitude(const DaemonFixture& f) {
    const std::vector<double> q = fusion_struct_property(f, "Attitude", "(dddd)");
    if (q.size() != 4) return std::nullopt;
    return Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}

// The heading and pitch of body x from the attitude, computed here (not the daemon's code):
// body x turned into NWU; clockwise from north is toward -y (west is +y); nose up is +z.
double fusion_heading_of(const Eigen::Quaterniond& q) {
    const Eigen::Vector3d forward = q * Eigen::Vector3d::UnitX();
    const double deg = std::atan2(-forward.y(), forward.x()) * kFusionRadToDeg;
    return deg < 0.0 ? deg + 360.0 : deg;
}
double fusion_pitch_of(const Eigen::Quaterniond& q) {
    return std::asin(std::clamp((q * Eigen::Vector3d::UnitX()).z(), -1.0, 1.0)) * kFusionRadToDeg;
}

bool fusion_filter_is(DaemonFixture& f, const std::string& state, std::chrono::milliseconds timeout) {
    return eventually([&] { return f.client().get_string("FilterState") == state; }, timeout);
}

// A GY-87 at rest in `pose`, calibrated exactly (headings are then true), its filter running.
struct FusionPose {
    double roll, pitch, yaw;
};
std::string fusion_orient(const FusionPose& pose) {
    return fmt::format("orient {} {} {}", pose.roll, pose.pitch, pose.yaw);
}
void fusion_calibrate_and_settle(DaemonFixture& f) {
    ASSERT_NO_FATAL_FAILURE(tilt_calibrate_exactly(f, "MPU6050"));
    ASSERT_TRUE(fusion_filter_is(f, "running", 30s)) << f.client().get_string("FilterDetail");
}

TEST(DbusFusion, OnAGy87TheFilterSettlesToTheTruePoseAndItsAttitudeAgreesWithHeading) {
    const FusionPose pose{15, -25, 140};
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n", {fusion_orient(pose)}));
    EXPECT_THAT(f.daemon_log(), HasSubstr("fused with its gyroscope"));
    EXPECT_TRUE(fusion_filter_is(f, "initialising", 10s)) << "the start-up ramp";
    EXPECT_THAT(f.client().get_string("FilterDetail"),
                ::testing::AnyOf(HasSubstr("settling"), HasSubstr("waits for the board to rest")));
    ASSERT_NO_FATAL_FAILURE(tilt_calibrate_exactly(f, "MPU6050"));
    // The calibration moves the frames the filter works in (both sensors' axes): it starts again
    // rather than follow the step at its low gain for tens of seconds.
    EXPECT_EQ(f.client().get_string("FilterState"), "initialising");
    EXPECT_THAT(f.client().get_string("FilterDetail"), HasSubstr("after the calibration changed"));
    ASSERT_TRUE(fusion_filter_is(f, "running", 30s)) << f.client().get_string("FilterDetail");

    EXPECT_EQ(f.client().get_string("FilterDetail"), "") << "nothing to say while running";
    EXPECT_EQ(f.client().get_string("StateDetail"), "");
    const double heading = tilt_mean_heading(f.client(), 25);
    EXPECT_NEAR(heading_difference(heading, pose.yaw), 0.0, 1.0);
    EXPECT_NEAR(f.client().get_double("Pitch"), pose.pitch, 0.5);
    EXPECT_NEAR(f.client().get_double("Roll"), pose.roll, 0.5);
    EXPECT_TRUE(f.client().get_bool("TiltCompensated"));

    const std::optional<Eigen::Quaterniond> q = fusion_attitude(f);
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR(q->norm(), 1.0, 1e-4) << "a unit quaternion";
    const double published = f.client().get_double("Heading");
    EXPECT_NEAR(heading_difference(fusion_heading_of(*q), published), 0.0, 0.5)
        << "Attitude turns body x to Heading (body FLU -> NWU)";
    EXPECT_NEAR(fusion_pitch_of(*q), pose.pitch, 0.5);

    EXPECT_NEAR(f.client().get_double("RateOfTurn"), 0.0, 0.5) << "at rest, the bias removed";
    // The simulated MPU6050 warms from 25 C over minutes: TEMP_OUT converted as the datasheet says.
    const double temperature = f.client().get_double("GyroTemperature");
    EXPECT_NEAR(temperature, sim::SimMpu6050::kWarmUpStartC, 1.0);
    // The bias learnt at rest is the simulated chip's own (turned into the body frame: the same
    // size; a rest window's mean of 200 samples of 0.05 deg/s noise is well within 0.1).
    const std::vector<double> bias = fusion_struct_property(f, "GyroBias", "(ddd)");
    ASSERT_EQ(bias.size(), 3u);
    const Eigen::Vector3d learnt(bias[0], bias[1], bias[2]);
    ASSERT_TRUE(learnt.allFinite());
    const Eigen::Vector3d truth = io::demo_accel_sensor(1).ideal_dps(Eigen::Vector3d::Zero(), temperature);
    EXPECT_GT(truth.norm(), 0.5) << "the demo gyroscope has a bias to learn";
    EXPECT_NEAR(learnt.norm(), truth.norm(), 0.1) << "learnt " << learnt.transpose() << ", chip " << truth.transpose();
    EXPECT_EQ(f.client().get_u64("FifoOverflows"), 0u);
    EXPECT_EQ(f.client().get_string("State"), "running");
}

// A board that turns from the start never gives the rest detector a window of rest (the
// field turns through it), and no bias is stored: the filter waits, and says it waits for rest,
// not that it is settling, however long the start-up ramp has been over.
TEST(DbusFusion, ABoardThatNeverRestsKeepsTheFilterWaitingForRestAndSaysSo) {
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n", {"spin 30"}));
    ASSERT_TRUE(fusion_filter_is(f, "initialising", 10s));
    std::this_thread::sleep_for(4s);  // beyond the 3 s ramp and two rest windows
    EXPECT_EQ(f.client().get_string("FilterState"), "initialising");
    const std::string detail = f.client().get_string("FilterDetail");
    EXPECT_THAT(detail, HasSubstr("waits for the board to rest"));
    EXPECT_THAT(detail, Not(HasSubstr("settling")));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("waits for the board to rest"));
}

TEST(DbusFusion, TheGyroscopeCarriesTheHeadingThroughAShakeThatDropsTheAccelerometersTilt) {
    const FusionPose pose{0, 20, 90};
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Accelerometer]\nTiltHoldSec=1\n",
                               {fusion_orient(pose)}));
    ASSERT_NO_FATAL_FAILURE(fusion_calibrate_and_settle(f));
    f.control("shake 0.5");
    // 0.5 g at 5 Hz along north tips the accelerometer's vertical by up to 27 deg: beyond the
    // filter's 10 deg acceleration rejection for most of each cycle, so it is ignored then.
    bool accelerating = false;
    double worst_deg = 0;
    const bool tilt_lost = eventually(
        [&] {
            const Client::Sample s = f.client().get_sample();
            if (!std::isfinite(s.heading)) {
                ADD_FAILURE() << "no heading during the shake: " << f.client().get_string("StateDetail");
                return true;
            }
            worst_deg = std::max(worst_deg, std::abs(heading_difference(s.heading, pose.yaw)));
            accelerating = accelerating || f.client().get_string("FilterState") == "accelerating";
            // The accelerometer's own monitor gives up after TiltHoldSec; that alone would drop the heading.
            return accelerating && f.client().get_string("TiltState") == "unknown";
        },
        10s);
    ASSERT_TRUE(tilt_lost) << "accelerating seen: " << accelerating << "; " << f.client().get_string("TiltDetail");
    EXPECT_THAT(f.client().get_string("TiltDetail"), HasSubstr("for more than 1.0 s"));
    // A second past the hold: still a heading, the gyroscope's, near the truth.
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    const double heading = tilt_mean_heading(f.client(), 25);
    EXPECT_NEAR(heading_difference(heading, pose.yaw), 0.0, 1.0);
    EXPECT_LT(worst_deg, 1.5) << "at any sample of the shake";
    EXPECT_TRUE(f.client().get_bool("TiltCompensated"));
    EXPECT_NEAR(f.client().get_double("Pitch"), pose.pitch, 3.0) << "the gyroscope holds the tilt too";
    EXPECT_THAT(f.client().get_string("StateDetail"), Not(HasSubstr("no heading")));
    EXPECT_EQ(f.client().get_string("State"), "running");
    f.control("shake 0");
    ASSERT_TRUE(fusion_filter_is(f, "running", 10s)) << f.client().get_string("FilterDetail");
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "steady"; }, 5s));
    EXPECT_NEAR(heading_difference(tilt_mean_heading(f.client(), 10), pose.yaw), 0.0, 1.0);
}

// The heading over the seconds between two samples of a turn, unwrapped: degrees per second.
double fusion_heading_rate(const Client::Sample& first, const Client::Sample& second) {
    const double seconds = static_cast<double>(second.timestamp_usec - first.timestamp_usec) / 1e6;
    return heading_difference(second.heading, first.heading) / seconds;
}

// The heading the field itself gives a level body (formula 1.2 on the calibrated field).
double fusion_level_heading(const Client::Sample& s) {
    return heading_degrees(s.field.x(), s.field.y()).value_or(std::numeric_limits<double>::quiet_NaN());
}

// The FIFO runs at 50 Hz here, not the default 100: the filter steps each frame by the chip's own
// sample period, which only a rate other than the default shows (stepped by 10 ms, the heading
// would turn half as fast as the body).
TEST(DbusFusion, ATurnToStarboardIsAPositiveRateOfTurnAndTheHeadingFollowsIt) {
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Gyroscope]\nRate=50\n", {"heading 40"}));
    ASSERT_NO_FATAL_FAILURE(fusion_calibrate_and_settle(f));
    for (const double rate : {30.0, -30.0}) {
        f.control(fmt::format("spin {}", rate));  // + : the heading grows, clockwise seen from above
        ASSERT_TRUE(eventually([&] { return std::abs(f.client().get_double("RateOfTurn") - rate) < 3; }, 5s))
            << "spin " << rate << ": RateOfTurn " << f.client().get_double("RateOfTurn");
        // The gyroscope's scale is off by up to 3 % and its noise is 0.05 deg/s.
        EXPECT_NEAR(f.client().get_double("RateOfTurn"), rate, 2.0);
        const Client::Sample first = f.client().get_sample();
        std::this_thread::sleep_for(700ms);
        const Client::Sample second = f.client().get_sample();
        ASSERT_GT(second.timestamp_usec, first.timestamp_usec);
        // Heading and field of one sample: the filter's heading keeps with the field's through the turn.
        EXPECT_NEAR(fusion_heading_rate(first, second), rate, 3.0) << "the heading turns with RateOfTurn's sign";
        EXPECT_NEAR(heading_difference(second.heading, fusion_level_heading(second)), 0.0, 3.0);
        EXPECT_EQ(f.client().get_string("FilterState"), "running") << f.client().get_string("FilterDetail");
    }
    f.control("spin 0");
    ASSERT_TRUE(eventually([&] { return std::abs(f.client().get_double("RateOfTurn")) < 0.5; }, 5s));
    // Still again, the heading settles on the field's within a degree (on a loaded machine a
    // sample or two after the rate has: not taken from the first sample alone).
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    double off_deg = 0.0;
    EXPECT_TRUE(eventually([&] {
        const Client::Sample still = f.client().get_sample();
        off_deg = heading_difference(still.heading, fusion_level_heading(still));
        return std::abs(off_deg) < 1.0;
    }, 5s)) << off_deg << " degrees off the field's heading";
}

TEST(DbusFusion, AFifoOverflowIsCountedWordedAndTheFilterStartsAgainWhileTheCompassRuns) {
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n", {"orient 0 10 200"}));
    ASSERT_TRUE(fusion_filter_is(f, "running", 30s)) << f.client().get_string("FilterDetail");
    EXPECT_EQ(f.client().get_u64("FifoOverflows"), 0u);
    f.control("fifo-overflow");
    ASSERT_TRUE(eventually([&] { return f.client().get_u64("FifoOverflows") >= 1; }, 10s));
    EXPECT_EQ(f.client().get_string("FilterState"), "initialising") << "the filter starts again";
    const std::string detail = f.client().get_string("FilterDetail");
    EXPECT_THAT(detail, HasSubstr("FIFO overflowed"));
    EXPECT_THAT(detail, HasSubstr("frames lost"));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("FIFO overflowed")) << "said where users look";
    EXPECT_EQ(f.client().get_string("State"), "running") << "the magnetometer is fine";
    EXPECT_TRUE(std::isfinite(f.client().get_double("Heading"))) << "the accelerometer's meanwhile";
    EXPECT_THAT(f.daemon_log(), HasSubstr("FIFO overflowed"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("the attitude filter starts again"));
    ASSERT_TRUE(fusion_filter_is(f, "running", 30s)) << f.client().get_string("FilterDetail");
    EXPECT_EQ(f.client().get_string("FilterDetail"), "");
    EXPECT_EQ(f.client().get_string("StateDetail"), "");
    EXPECT_EQ(f.client().get_u64("FifoOverflows"), 1u) << "one overflow, counted once";
    EXPECT_EQ(f.client().get_string("State"), "running");
}

// Without the gyroscope everything stays as the tilt issue left it: no attitude, no rate of
// turn, the accelerometer's tilt compensation, and no complaint.
void fusion_expect_no_filter(DaemonFixture& f, const std::string& why) {
    ASSERT_TRUE(eventually([&] { return f.client().get_string("TiltState") == "steady"; }, 10s));
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    EXPECT_EQ(f.client().get_string("FilterState"), "none");
    EXPECT_THAT(f.client().get_string("FilterDetail"), HasSubstr(why));
    const std::optional<Eigen::Quaterniond> q = fusion_attitude(f);
    ASSERT_TRUE(q.has_value());
    EXPECT_TRUE(std::isnan(q->w()) && std::isnan(q->x()) && std::isnan(q->y()) && std::isnan(q->z()));
    EXPECT_TRUE(std::isnan(f.client().get_double("RateOfTurn")));
    EXPECT_TRUE(std::isnan(f.client().get_double("GyroTemperature")));
    const std::vector<double> bias = fusion_struct_property(f, "GyroBias", "(ddd)");
    ASSERT_EQ(bias.size(), 3u);
    EXPECT_TRUE(std::isnan(bias[0]) && std::isnan(bias[1]) && std::isnan(bias[2]));
    EXPECT_TRUE(f.client().get_bool("TiltCompensated"));
    EXPECT_TRUE(std::isfinite(f.client().get_double("Heading")));
    EXPECT_TRUE(std::isfinite(f.client().get_double("Pitch")));
    EXPECT_EQ(f.client().get_string("StateDetail"), "") << "no gyroscope is not a fault";
    EXPECT_EQ(f.client().get_u64("FifoOverflows"), 0u);
}

TEST(DbusFusion, WithTheGyroscopeDisabledAGy87KeepsTheAccelerometersTiltCompensation) {
    DaemonFixture f(tilt_board("sim:gy87", "[Sensor]\nSampleRate=50\n[Gyroscope]\nEnabled=no\n", {"orient 0 20 60"}));
    EXPECT_THAT(f.daemon_log(), Not(HasSubstr("fused with its gyroscope")));
    fusion_expect_no_filter(f, "no gyroscope");
    // The filter never runs.
    EXPECT_FALSE(fusion_filter_is(f, "initialising", 500ms));
}

TEST(DbusFusion, AGy85HasNoGyroscopeAndSaysSoWithoutComplaint) {
    DaemonFixture f(tilt_board("sim:gy85", "[Sensor]\nSampleRate=50\n", {"orient 0 -15 300"}));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("AccelerometerChip") == "ADXL345"; }, 10s));
    fusion_expect_no_filter(f, "no gyroscope");
    EXPECT_EQ(f.client().get_string("State"), "running");
}

}  // namespace
}  // namespace magcald::testing
