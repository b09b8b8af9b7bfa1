// The Mahony candidate filter's own rules (its headings are compared with Fusion's in
// test_attitude_filter.cpp): settings it refuses, and Fusion's rejection and recovery timing.
#include "magcald/core/error.hpp"
#include "magcald/core/mahony_filter.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace magcald {
namespace {

std::string refusal_of(const MahonySettings& settings) {
    try {
        MahonyFilter filter(settings);
    } catch (const Error& e) {
        return e.what();
    }
    return {};
}

TEST(MahonySettings, ANegativeOrNonFiniteSettingIsRefusedByName) {
    MahonySettings negative;
    negative.proportional_gain = -0.1;
    EXPECT_THAT(refusal_of(negative), ::testing::HasSubstr("proportional gain is -0.1, expected a finite number >= 0"));
    MahonySettings infinite;
    infinite.rejection_timeout_s = std::numeric_limits<double>::infinity();
    EXPECT_THAT(refusal_of(infinite), ::testing::HasSubstr("rejection timeout is inf"));
    MahonySettings not_a_number;
    not_a_number.integral_gain = std::nan("");
    EXPECT_THAT(refusal_of(not_a_number), ::testing::HasSubstr("integral gain is nan"));
    MahonySettings no_rate;
    no_rate.sample_rate_hz = 0.0;
    EXPECT_THAT(refusal_of(no_rate), ::testing::HasSubstr("sample rate is 0 Hz, expected a finite number > 0"));
    EXPECT_EQ(refusal_of(MahonySettings{}), "") << "the defaults are taken";
}

// A filter at 100 Hz whose rejections time out after 5 updates (0.05 s).
MahonyFilter five_update_timeout_filter() {
    MahonySettings settings;
    settings.sample_rate_hz = 100.0;
    settings.rejection_timeout_s = 0.05;
    return MahonyFilter(settings);
}

// A specific force 46 degrees off the level filter's vertical: well past the rejection angle.
const Eigen::Vector3d kPushed46Deg(0.0, std::sin(0.8), std::cos(0.8));

// Level and still, without a field, until the start-up ramp is over.
void ramp_level_and_still(MahonyFilter& filter) {
    for (int i = 0; i < 400 && filter.starting_up(); ++i)
        filter.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 1.0), std::nullopt, 0.01);
}

// Fusion's start-up ramp: the gain falls from 10 to the proportional gain in equal steps over
// 3 s of updates, 300 at 100 Hz, whatever that gain (then the ramp is over).
TEST(MahonyStartup, TheRampLastsThreeSecondsOfUpdates) {
    for (const double gain : {0.5, 2.0}) {
        MahonySettings settings;
        settings.sample_rate_hz = 100.0;
        settings.proportional_gain = gain;
        MahonyFilter filter(settings);
        int updates = 0;
        while (filter.starting_up() && updates < 1000) {
            filter.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 1.0), std::nullopt, 0.01);
            ++updates;
        }
        EXPECT_NEAR(updates, 300, 1) << "gain " << gain;
    }
}

// The ramp's end exactly: at 1 Hz from 10 to a gain of 7 the steps are exactly 1 (9, 8, 7), and
// the update whose gain reaches the proportional gain is the ramp's last, not one more.
TEST(MahonyStartup, TheUpdateThatReachesTheGainEndsTheRamp) {
    MahonySettings settings;
    settings.sample_rate_hz = 1.0;
    settings.proportional_gain = 7.0;
    MahonyFilter filter(settings);
    for (int update = 1; update <= 3; ++update) {
        ASSERT_TRUE(filter.starting_up()) << "before update " << update;
        filter.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 1.0), std::nullopt, 1.0);
    }
    EXPECT_FALSE(filter.starting_up()) << "three steps of 1 from 10 reach 7";
}

// Fusion's recovery: each rejected update adds one to the counter, and once it exceeds the
// timeout (in updates) the accelerometer is used again: ignored for exactly `timeout` updates.
TEST(MahonyRejection, ALargeAccelerationIsIgnoredForExactlyTheTimeoutThenUsed) {
    MahonyFilter filter = five_update_timeout_filter();
    const Eigen::Vector3d still = Eigen::Vector3d::Zero();
    ramp_level_and_still(filter);
    ASSERT_FALSE(filter.starting_up());
    int ignored = 0;
    for (int i = 0; i < 20; ++i) {
        filter.update(still, kPushed46Deg, std::nullopt, 0.01);
        if (!filter.accelerometer_ignored()) break;
        ++ignored;
    }
    EXPECT_EQ(ignored, 5);
    // Used from then on, the push becomes the attitude and the counter runs down; the recovery
    // is over, so going back to level is a new disturbance, ignored for the timeout again.
    for (int i = 0; i < 3000; ++i) filter.update(still, kPushed46Deg, std::nullopt, 0.01);  // 30 s at gain 0.1
    ASSERT_FALSE(filter.accelerometer_ignored());
    ignored = 0;
    for (int i = 0; i < 20; ++i) {
        filter.update(still, Eigen::Vector3d(0.0, 0.0, 1.0), std::nullopt, 0.01);
        if (!filter.accelerometer_ignored()) break;
        ++ignored;
    }
    EXPECT_EQ(ignored, 5) << "the second disturbance, after a recovery";
}

// Fusion's counter rises by one for each rejected update and falls by nine for each used one:
// a sensor rejected in ten updates of every eleven recovers once the counter passes the timeout
// (100 updates, about 92 cycles), one rejected in nine of every ten never does.
TEST(MahonyRejection, OnlyMoreThanNineRejectionsInTenRecover) {
    const auto used_pushes = [](int rejected_per_accepted) {
        MahonySettings settings;
        settings.sample_rate_hz = 100.0;
        settings.rejection_timeout_s = 1.0;
        MahonyFilter filter(settings);
        ramp_level_and_still(filter);
        int used = 0;
        for (int cycle = 0; cycle < 200; ++cycle) {
            filter.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 1.0), std::nullopt, 0.01);
            for (int i = 0; i < rejected_per_accepted; ++i) {
                filter.update(Eigen::Vector3d::Zero(), kPushed46Deg, std::nullopt, 0.01);
                if (!filter.accelerometer_ignored()) ++used;
            }
        }
        return used;
    };
    EXPECT_EQ(used_pushes(9), 0);
    EXPECT_GT(used_pushes(10), 0);
}

// The bound is the threshold's sine and a residual on it is used: at 90 degrees the bound is 1,
// which every residual meets (at and beyond 90 degrees the residual is a unit vector), so a
// 90-degree threshold rejects nothing.
TEST(MahonyRejection, ANinetyDegreeThresholdRejectsNothing) {
    MahonySettings settings;
    settings.sample_rate_hz = 100.0;
    settings.acceleration_rejection_deg = 90.0;
    for (const Eigen::Vector3d& force : {Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.0, 1.0, -1.0)}) {
        MahonyFilter filter(settings);
        ramp_level_and_still(filter);
        ASSERT_FALSE(filter.starting_up());
        filter.update(Eigen::Vector3d::Zero(), force, std::nullopt, 0.01);
        EXPECT_FALSE(filter.accelerometer_ignored()) << force.transpose();
    }
}

// As in Fusion, rejection needs both a gain and a timeout: with either at 0 a large acceleration
// is used at once, never ignored. A timeout under one update (5 ms at 100 Hz: zero updates)
// ignores nothing either: every large acceleration is already past it, update after update
// (the recovery never ends in an ignored update).
TEST(MahonyRejection, AZeroGainOrATimeoutUnderOneUpdateTurnsRejectionOff) {
    MahonySettings no_gain;
    no_gain.proportional_gain = 0.0;
    MahonySettings no_timeout;
    no_timeout.rejection_timeout_s = 0.0;
    MahonySettings zero_updates;
    zero_updates.sample_rate_hz = 100.0;
    zero_updates.rejection_timeout_s = 0.005;
    for (const MahonySettings& settings : {no_gain, no_timeout, zero_updates}) {
        MahonyFilter filter(settings);
        ramp_level_and_still(filter);
        ASSERT_FALSE(filter.starting_up());
        for (int i = 0; i < 10; ++i) {
            filter.update(Eigen::Vector3d::Zero(), kPushed46Deg, std::nullopt, 0.01);
            EXPECT_FALSE(filter.accelerometer_ignored())
                << "gain " << settings.proportional_gain << ", timeout " << settings.rejection_timeout_s << " s, update "
                << i + 1;
        }
    }
}

// Fusion's over-range restart: a rate beyond the gyroscope's range (any range, under 1 deg/s too)
// runs the start-up ramp again; a range of 0 is none.
TEST(MahonyOverrange, ARateBeyondTheRangeRestartsTheRamp) {
    for (const double range : {0.8, 0.0}) {
        MahonySettings settings;
        settings.gyro_range_dps = range;
        MahonyFilter filter(settings);
        ramp_level_and_still(filter);
        ASSERT_FALSE(filter.starting_up());
        filter.update(Eigen::Vector3d(0.0, 0.0, 1.0), Eigen::Vector3d(0.0, 0.0, 1.0), std::nullopt, 0.01);
        EXPECT_EQ(filter.starting_up(), range > 0.0) << "range " << range;
    }
    // Fusion's trip is beyond 98 % of the range: a rate of exactly 98 % still integrates.
    MahonySettings settings;
    settings.gyro_range_dps = 2000.0;
    for (const double rate : {0.98 * 2000.0, std::nextafter(0.98 * 2000.0, 3000.0)}) {
        MahonyFilter filter(settings);
        ramp_level_and_still(filter);
        ASSERT_FALSE(filter.starting_up());
        filter.update(Eigen::Vector3d(0.0, 0.0, rate), Eigen::Vector3d(0.0, 0.0, 1.0), std::nullopt, 0.01);
        EXPECT_EQ(filter.starting_up(), rate > 0.98 * 2000.0) << rate << " deg/s";
    }
}

// A restart of the ramp clears what the last update ignored: nothing is ignored until the next.
TEST(MahonyRejection, ARestartOfTheRampClearsTheIgnoredFlags) {
    MahonyFilter filter = five_update_timeout_filter();
    ramp_level_and_still(filter);
    filter.update(Eigen::Vector3d::Zero(), kPushed46Deg, Eigen::Vector3d(0.0, -0.4, -0.9), 0.01);
    ASSERT_TRUE(filter.accelerometer_ignored());
    ASSERT_TRUE(filter.magnetometer_ignored());
    filter.restart_ramp();
    EXPECT_FALSE(filter.accelerometer_ignored());
    EXPECT_FALSE(filter.magnetometer_ignored());
}

// Only the specific force's direction corrects the attitude: the same tip read at 0.8 g and
// at 1.2 g (a scale error, or a steady vertical acceleration) turns the filter alike.
TEST(MahonyCorrection, TheSpecificForcesDirectionAloneCorrectsTheAttitude) {
    const auto after_tip = [](double magnitude_g) {
        MahonyFilter filter(MahonySettings{});
        const Eigen::Vector3d tipped(0.0, std::sin(0.2), std::cos(0.2));  // 11.5 degrees of roll
        for (int i = 0; i < 300; ++i) filter.update(Eigen::Vector3d::Zero(), magnitude_g * tipped, std::nullopt, 0.01);
        return filter.attitude();
    };
    const Eigen::Quaterniond at_one_g = after_tip(1.0);
    EXPECT_GT(at_one_g.angularDistance(Eigen::Quaterniond::Identity()), 0.1) << "it did turn";
    EXPECT_LT(after_tip(0.8).angularDistance(at_one_g), 1e-12);
    EXPECT_LT(after_tip(1.2).angularDistance(at_one_g), 1e-12);
}

// The field's counter starts from zero at every start of the ramp, also when no field came
// during it: a field far off the heading right after the ramp is ignored for exactly the
// timeout, the first time and after a restart alike.
TEST(MahonyRejection, AFieldFarOffTheHeadingAfterTheRampIsIgnoredForExactlyTheTimeout) {
    MahonyFilter filter = five_update_timeout_filter();
    const Eigen::Vector3d still = Eigen::Vector3d::Zero(), level(0.0, 0.0, 1.0);
    const Eigen::Vector3d east(0.0, -0.4, -0.9);  // 90 degrees off the start's north (NWU: east is -y)
    for (int round = 0; round < 2; ++round) {
        if (round == 1) filter.restart_ramp();
        ramp_level_and_still(filter);
        ASSERT_FALSE(filter.starting_up());
        int ignored = 0;
        for (int i = 0; i < 20; ++i) {
            filter.update(still, level, east, 0.01);
            if (!filter.magnetometer_ignored()) break;
            ++ignored;
        }
        EXPECT_EQ(ignored, 5) << "round " << round;
    }
    // An update without a field uses none: the magnetometer counts as ignored for it.
    ASSERT_FALSE(filter.magnetometer_ignored());
    filter.update(still, level, std::nullopt, 0.01);
    EXPECT_TRUE(filter.magnetometer_ignored());
}

}  // namespace
}  // namespace magcald
