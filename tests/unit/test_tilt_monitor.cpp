// The tilt monitor: when the accelerometer's vertical is trusted, held, or dropped.
#include "magcald/core/tilt_monitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace magcald {
namespace {

constexpr std::uint64_t kTiltMonitorStepUsec = 10'000;  // 100 Hz

// Feeds `seconds` of readings from `force` (a function of the time in seconds) plus white noise.
template <typename Force>
std::uint64_t tilt_monitor_feed(TiltMonitor& monitor, std::uint64_t start_usec, double seconds, Force force,
                                double noise_g = 0.0, unsigned seed = 7) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);
    std::uint64_t t = start_usec;
    const std::uint64_t end = start_usec + static_cast<std::uint64_t>(seconds * 1e6);
    for (; t < end; t += kTiltMonitorStepUsec) {
        const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
        monitor.observe(t, force(static_cast<double>(t) / 1e6) + noise_g * n);
    }
    return t;
}

// Feeds `pushed` from `t` on, up to 8 readings, until the monitor holds its tilt; whether it did.
bool holds_within_8_readings(TiltMonitor& monitor, std::uint64_t t, const Eigen::Vector3d& pushed) {
    for (int i = 0; i < 8; ++i, t += kTiltMonitorStepUsec) {
        monitor.observe(t, pushed);
        if (monitor.trust() == TiltTrust::Holding) return true;
    }
    return false;
}

Eigen::Vector3d tilt_monitor_pose(double pitch_deg) {
    const double p = pitch_deg * M_PI / 180.0;
    return {std::sin(p), 0.0, std::cos(p)};
}

TEST(TiltMonitor, NothingSeenIsUnknownWithWords) {
    TiltMonitor monitor;
    EXPECT_EQ(monitor.trust(), TiltTrust::Unknown);
    EXPECT_FALSE(monitor.gravity());
    EXPECT_NE(monitor.detail().find("no accelerometer reading"), std::string::npos);
    EXPECT_STREQ(tilt_trust_name(TiltTrust::Holding), "holding");
}

TEST(TiltMonitor, AStillBodyIsSteadyAndItsTiltIsTheReading) {
    TiltMonitor monitor;
    const Eigen::Vector3d pose = tilt_monitor_pose(30);
    tilt_monitor_feed(monitor, 0, 1.0, [&](double) { return pose; });
    ASSERT_EQ(monitor.trust(), TiltTrust::Steady);
    ASSERT_TRUE(monitor.gravity());
    EXPECT_LT((*monitor.gravity() - pose).norm(), 1e-12);
    EXPECT_TRUE(monitor.detail().empty());
}

TEST(TiltMonitor, SmoothingCutsTheNoiseOfOneReadingSeveralFold) {
    TiltMonitor monitor;
    const Eigen::Vector3d pose = tilt_monitor_pose(-20);
    const double noise = 0.0033;  // an MPU6050 at 44 Hz
    double worst = 0;
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [&](double) { return pose; }, noise, 1);
    for (int i = 0; i < 50; ++i) {
        t = tilt_monitor_feed(monitor, t, 0.1, [&](double) { return pose; }, noise, 100 + i);
        ASSERT_EQ(monitor.trust(), TiltTrust::Steady) << "noise alone must not look like motion";
        worst = std::max(worst, (*monitor.gravity() - pose).norm());
    }
    // One reading is off by about sqrt(3) * 3.3 mg; a quarter second of 100 Hz readings by a fifth of that.
    EXPECT_LT(worst, 0.5 * std::sqrt(3.0) * noise);
}

// New limits (the daemon's TiltHoldSec reloaded) take effect, and start the monitor afresh.
TEST(TiltMonitor, NewLimitsApplyAndStartAfresh) {
    TiltMonitor monitor;
    const Eigen::Vector3d level(0, 0, 1);
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [&](double) { return level; });
    ASSERT_EQ(monitor.trust(), TiltTrust::Steady);
    TiltLimits limits;
    limits.hold_usec = 500'000;
    monitor.set_limits(limits);
    EXPECT_EQ(monitor.trust(), TiltTrust::Unknown) << "started afresh";
    t = tilt_monitor_feed(monitor, t, 1.0, [&](double) { return level; });
    const auto shaken = [&](double s) { return Eigen::Vector3d(0.5 * std::sin(2 * M_PI * 5 * s), 0, 1); };
    t = tilt_monitor_feed(monitor, t, 0.8, shaken);
    EXPECT_EQ(monitor.trust(), TiltTrust::Unknown) << "the new 0.5 s hold is over (the default is 2 s)";
    EXPECT_NE(monitor.detail().find("more than 0.5 s"), std::string::npos) << monitor.detail();
}

TEST(TiltMonitor, AShakeHoldsTheLastSteadyTiltThenDropsItAfterTheHold) {
    TiltLimits limits;
    limits.hold_usec = 2'000'000;
    TiltMonitor monitor(limits);
    const Eigen::Vector3d level(0, 0, 1);
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [&](double) { return level; });
    const auto shaken = [&](double s) { return Eigen::Vector3d(0.5 * std::sin(2 * M_PI * 5 * s), 0, 1); };
    t = tilt_monitor_feed(monitor, t, 0.3, shaken);
    ASSERT_EQ(monitor.trust(), TiltTrust::Holding);
    // The shake's first readings pass as steady (the window's spread rises over a few) and blend into
    // the smoothing: the tilt held is the one from before them.
    EXPECT_LT((*monitor.gravity() - level).norm(), 1e-9) << "the held tilt is the last steady one, not the shake";
    EXPECT_NE(monitor.detail().find("accelerates"), std::string::npos) << monitor.detail();
    EXPECT_NE(monitor.detail().find("holding the tilt"), std::string::npos) << monitor.detail();
    t = tilt_monitor_feed(monitor, t, 2.0, shaken);
    EXPECT_EQ(monitor.trust(), TiltTrust::Unknown);
    EXPECT_FALSE(monitor.gravity());
    EXPECT_NE(monitor.detail().find("more than 2.0 s"), std::string::npos) << monitor.detail();
}

// The spread limit holds at its value: readings whose spread is exactly the limit (the spread a
// monitor with a wide limit finds in the same readings) are steady; a hair under it they are not.
TEST(TiltMonitor, ASpreadExactlyAtItsLimitIsSteady) {
    const auto wobbling = [](double s) { return Eigen::Vector3d(0.02 * std::sin(2 * M_PI * 3 * s), 0, 1); };
    TiltLimits wide;
    wide.spread_limit_g = 1.0;
    TiltMonitor measuring(wide);
    const std::uint64_t end = tilt_monitor_feed(measuring, 0, 1.0, wobbling);
    const double spread = measuring.spread_g();
    ASSERT_GT(spread, 0.01);
    TiltLimits at_spread;
    at_spread.spread_limit_g = spread;
    TiltMonitor exact(at_spread);
    tilt_monitor_feed(exact, 0, 1.0, wobbling);
    EXPECT_EQ(exact.spread_g(), spread);
    EXPECT_EQ(exact.trust(), TiltTrust::Steady);
    at_spread.spread_limit_g = std::nextafter(spread, 0.0);
    TiltMonitor under(at_spread);
    EXPECT_EQ(tilt_monitor_feed(under, 0, 1.0, wobbling), end);
    EXPECT_NE(under.trust(), TiltTrust::Steady);
}

// An accelerometer read more slowly than the lookback (5 Hz, readings 200 ms apart): the tilt
// held at a shake is the last steady one, the only one within the lookback when it was taken,
// not the one before it.
TEST(TiltMonitor, ReadingsFurtherApartThanTheLookbackHoldTheLastSteadyTilt) {
    TiltMonitor monitor;
    std::uint64_t t = 0;
    for (; t <= 2'000'000; t += 200'000) monitor.observe(t, Eigen::Vector3d(0, 0, 1));
    monitor.observe(t, tilt_monitor_pose(1.0));  // within the spread allowed: steady, blended in
    ASSERT_EQ(monitor.trust(), TiltTrust::Steady);
    const Eigen::Vector3d last_steady = *monitor.gravity();
    ASSERT_GT((last_steady - Eigen::Vector3d(0, 0, 1)).norm(), 1e-3);
    monitor.observe(t + 200'000, Eigen::Vector3d(0, 0, 1.5));
    ASSERT_EQ(monitor.trust(), TiltTrust::Holding);
    EXPECT_EQ(*monitor.gravity(), last_steady);
}

// A reading stamped before the one before it (a replayed or restarted clock) starts the spread's
// window afresh from that reading: the spread is its own, zero, never the mean of no readings.
TEST(TiltMonitor, AReadingStampedEarlierStartsTheSpreadAfresh) {
    TiltMonitor monitor;
    const std::uint64_t t = tilt_monitor_feed(monitor, 1'000'000, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1); });
    ASSERT_GT(t, 500'000u);
    monitor.observe(500'000, Eigen::Vector3d(0, 0, 1));
    EXPECT_EQ(monitor.spread_g(), 0.0);
    EXPECT_EQ(monitor.trust(), TiltTrust::Steady);
}

TEST(TiltMonitor, AStepOfLateralAccelerationIsCaughtByTheSpreadThoughTheMagnitudeBarelyMoves) {
    TiltMonitor monitor;
    const Eigen::Vector3d level(0, 0, 1);
    const std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [&](double) { return level; });
    // 0.1 g forward: |f| = 1.005 g, well inside the magnitude tolerance; the apparent vertical tilts 5.7 degrees.
    const Eigen::Vector3d pushed(0.1, 0, 1);
    EXPECT_TRUE(holds_within_8_readings(monitor, t, pushed)) << "spread " << monitor.spread_g();
    EXPECT_LT((*monitor.gravity() - level).norm(), 1e-9) << "held level, not tilted by the push's 0.1 g";
}

TEST(TiltMonitor, AMagnitudeFarFromOneGIsNotSteadyAtOnce) {
    TiltMonitor monitor;
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1); });
    monitor.observe(t, Eigen::Vector3d(0, 0, 1.3));  // a jolt upwards
    EXPECT_EQ(monitor.trust(), TiltTrust::Holding);
    EXPECT_NE(monitor.detail().find("1.300 g"), std::string::npos) << monitor.detail();
}

// The hold includes its last microsecond: an unusable reading exactly hold_usec after the last
// steady one still holds the tilt, one a microsecond later drops it.
TEST(TiltMonitor, TheHoldIncludesItsLastMicrosecond) {
    TiltLimits limits;
    limits.hold_usec = 500'000;
    for (const std::uint64_t after : {limits.hold_usec, limits.hold_usec + 1}) {
        TiltMonitor monitor(limits);
        const std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1); });
        const std::uint64_t last_steady = t - kTiltMonitorStepUsec;
        monitor.observe_unusable(last_steady + after, "the accelerometer over-ranged");
        EXPECT_EQ(monitor.trust(), after == limits.hold_usec ? TiltTrust::Holding : TiltTrust::Unknown) << after;
    }
}

// The window's sums are made again from its readings every 1024 updates (so rounding cannot
// build up): fifteen seconds still, past that, keep a spread of nothing and the body steady.
TEST(TiltMonitor, TheSpreadStaysRightPastTheWindowsResum) {
    TiltMonitor monitor;
    const std::uint64_t t = tilt_monitor_feed(monitor, 0, 15.0, [](double) { return tilt_monitor_pose(25); });
    EXPECT_EQ(monitor.trust(), TiltTrust::Steady);
    EXPECT_LT(monitor.spread_g(), 1e-6);
    // And a push past the resum is seen as at the start: 0.1 g forward spreads the window.
    const Eigen::Vector3d pushed = tilt_monitor_pose(25) + Eigen::Vector3d(0.1, 0.0, 0.0);
    EXPECT_TRUE(holds_within_8_readings(monitor, t, pushed)) << "spread " << monitor.spread_g();
}

// The words of a held tilt say how old it is: the last steady reading was 10 ms before the
// jolt, so after half a second of jolting the tilt held is 0.5 s old.
TEST(TiltMonitor, AHeldTiltSaysHowManySecondsAgoItWasSteady) {
    TiltMonitor monitor;
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1); });
    t = tilt_monitor_feed(monitor, t, 0.49, [](double) { return Eigen::Vector3d(0, 0, 1.3); });
    ASSERT_EQ(monitor.trust(), TiltTrust::Holding);
    EXPECT_NE(monitor.detail().find("holding the tilt of 0.5 s ago"), std::string::npos) << monitor.detail();
}

TEST(TiltMonitor, AnUncalibratedAccelerometerReadingOffOneGIsSteadyOnlyWithALearntReference) {
    const Eigen::Vector3d off(0.02, -0.03, 1.08);  // offsets and scale of an uncalibrated MPU6050
    TiltMonitor fixed;                             // reference 1 g
    tilt_monitor_feed(fixed, 0, 1.0, [&](double) { return off; });
    EXPECT_NE(fixed.trust(), TiltTrust::Steady);

    TiltLimits learning;
    learning.reference_g.reset();
    TiltMonitor learnt(learning);
    tilt_monitor_feed(learnt, 0, 1.0, [&](double) { return off; });
    EXPECT_EQ(learnt.trust(), TiltTrust::Steady);
    EXPECT_NEAR(learnt.reference_g(), off.norm(), 1e-6);

    // A reference given is the one used: the same readings against 1.08 g are steady.
    TiltLimits given;
    given.reference_g = 1.08;
    TiltMonitor told(given);
    tilt_monitor_feed(told, 0, 1.0, [&](double) { return off; });
    EXPECT_EQ(told.trust(), TiltTrust::Steady);
    EXPECT_EQ(told.reference_g(), 1.08);
}

// The reference is learnt at the first steady reading and then only follows slowly (a minute's
// time constant): a magnitude creeping from 1.08 g to 1.16 g over four seconds, too slow for
// the spread to see, is caught by the magnitude against the reference learnt before it.
TEST(TiltMonitor, ALearntReferenceIsNotDraggedAlongByASlowCreep) {
    TiltLimits learning;
    learning.reference_g.reset();
    TiltMonitor monitor(learning);
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1.08); });
    ASSERT_EQ(monitor.trust(), TiltTrust::Steady);
    const double start_s = static_cast<double>(t) / 1e6;
    tilt_monitor_feed(monitor, t, 4.0, [&](double s) { return Eigen::Vector3d(0, 0, 1.08 + 0.02 * (s - start_s)); });
    EXPECT_NE(monitor.trust(), TiltTrust::Steady) << "spread " << monitor.spread_g();
    EXPECT_LT(monitor.spread_g(), 0.01) << "the creep is too slow for the spread";
    EXPECT_NEAR(monitor.reference_g(), 1.08, 0.01);
}

// What the learnt reference does follow: a magnitude that steps by 0.02 g (within the tolerance,
// too little for the spread) and stays, reached with a minute's time constant: after a minute
// at 1.10 g, 1.10 - 0.02 / e.
TEST(TiltMonitor, ALearntReferenceFollowsASteadyMagnitudeWithAMinutesTimeConstant) {
    TiltLimits learning;
    learning.reference_g.reset();
    TiltMonitor monitor(learning);
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1.08); });
    ASSERT_DOUBLE_EQ(monitor.reference_g(), 1.08);
    tilt_monitor_feed(monitor, t, 60.0, [](double) { return Eigen::Vector3d(0, 0, 1.10); });
    EXPECT_EQ(monitor.trust(), TiltTrust::Steady);
    EXPECT_NEAR(monitor.reference_g(), 1.10 - 0.02 * std::exp(-1.0), 1e-9);
}

// With no smoothing (a time constant of 0) the steady tilt is each reading as it is, also one
// stamped at the same microsecond as the last.
TEST(TiltMonitor, NoSmoothingMakesTheSteadyTiltEachReading) {
    TiltLimits limits;
    limits.smoothing_usec = 0;
    TiltMonitor monitor(limits);
    const std::uint64_t t = tilt_monitor_feed(monitor, 0, 0.5, [](double) { return tilt_monitor_pose(10); });
    monitor.observe(t, tilt_monitor_pose(11));
    ASSERT_EQ(monitor.trust(), TiltTrust::Steady);
    EXPECT_EQ(*monitor.gravity(), tilt_monitor_pose(11));
    monitor.observe(t, tilt_monitor_pose(12));
    EXPECT_EQ(*monitor.gravity(), tilt_monitor_pose(12));
}

// The spread is over the readings of the last window only: two readings a second apart (a slow
// step, each alone in its quarter-second window) spread nothing.
TEST(TiltMonitor, AReadingAloneInItsWindowSpreadsNothing) {
    TiltMonitor monitor;
    monitor.observe(0, tilt_monitor_pose(10));
    monitor.observe(1'000'000, tilt_monitor_pose(12));
    EXPECT_LT(monitor.spread_g(), 1e-6) << "the running sums' rounding at most; the two readings are 0.035 g apart";
    EXPECT_EQ(monitor.trust(), TiltTrust::Steady);
}

// The window includes its edge: a reading exactly 0.25 s old still counts, one a microsecond
// older does not. Two readings 0.5 g apart along x (binary fractions: exact sums) spread 0.25 g.
TEST(TiltMonitor, TheSpreadWindowIncludesAReadingExactlyItsLengthOld) {
    const auto spread_after = [](std::uint64_t gap_usec) {
        TiltMonitor monitor;
        monitor.observe(0, Eigen::Vector3d(0.25, 0.0, 1.0));
        monitor.observe(gap_usec, Eigen::Vector3d(-0.25, 0.0, 1.0));
        return monitor.spread_g();
    };
    EXPECT_EQ(spread_after(250'000), 0.25);
    EXPECT_EQ(spread_after(250'001), 0.0);
}

// The held tilt is the steady one of the lookback (0.1 s) before the motion, that limit
// included: a steady reading exactly 0.1 s before the last steady one is the one held.
TEST(TiltMonitor, TheHeldTiltIsTheSteadyOneExactlyTheLookbackBefore) {
    TiltLimits limits;
    limits.smoothing_usec = 0;  // the steady tilt each reading itself
    TiltMonitor monitor(limits);
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return tilt_monitor_pose(10); });
    const std::uint64_t last_at_ten = t - kTiltMonitorStepUsec;
    monitor.observe(last_at_ten + kHoldLookbackUsec, tilt_monitor_pose(11));
    ASSERT_EQ(monitor.trust(), TiltTrust::Steady);
    monitor.observe(last_at_ten + kHoldLookbackUsec + 1000, Eigen::Vector3d(0.6, 0.0, 1.0));  // a push
    ASSERT_EQ(monitor.trust(), TiltTrust::Holding);
    EXPECT_EQ(*monitor.gravity(), tilt_monitor_pose(10));
}

// A magnitude exactly its tolerance from the reference (here 0.25 g, exact in binary) still
// counts as gravity, above it and below.
TEST(TiltMonitor, AMagnitudeExactlyAtItsToleranceIsSteady) {
    TiltLimits limits;
    limits.magnitude_tolerance_g = 0.25;
    for (const double magnitude : {1.25, 0.75}) {
        TiltMonitor monitor(limits);
        tilt_monitor_feed(monitor, 0, 0.5, [&](double) { return Eigen::Vector3d(0, 0, magnitude); });
        EXPECT_EQ(monitor.trust(), TiltTrust::Steady) << magnitude << " g";
    }
}

TEST(TiltMonitor, ANewStillPoseAfterMotionStartsFromItsOwnReadings) {
    TiltMonitor monitor;
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1); });
    t = tilt_monitor_feed(monitor, t, 0.3, [](double s) { return Eigen::Vector3d(0.6 * std::sin(30 * s), 0, 1); });
    ASSERT_NE(monitor.trust(), TiltTrust::Steady);
    const Eigen::Vector3d tipped = tilt_monitor_pose(40);
    // Trusted again a window's length (a quarter second) after the move ends.
    t = tilt_monitor_feed(monitor, t, 0.3, [&](double) { return tipped; });
    ASSERT_EQ(monitor.trust(), TiltTrust::Steady);
    EXPECT_LT((*monitor.gravity() - tipped).norm(), 1e-12) << "no trace of the level pose before the motion";
}

TEST(TiltMonitor, AnUnusableReadingHoldsThenDropsTheTiltWithItsReason) {
    TiltLimits limits;
    limits.hold_usec = 500'000;
    TiltMonitor monitor(limits);
    std::uint64_t t = tilt_monitor_feed(monitor, 0, 1.0, [](double) { return Eigen::Vector3d(0, 0, 1); });
    monitor.observe_unusable(t, "the accelerometer over-ranged");
    EXPECT_EQ(monitor.trust(), TiltTrust::Holding);
    monitor.observe_unusable(t + 600'000, "the accelerometer over-ranged");
    EXPECT_EQ(monitor.trust(), TiltTrust::Unknown);
    EXPECT_NE(monitor.detail().find("over-ranged for more than 0.5 s"), std::string::npos) << monitor.detail();
    monitor.observe(t + 700'000, Eigen::Vector3d::Constant(std::nan("")));
    EXPECT_EQ(monitor.trust(), TiltTrust::Unknown);
}

}  // namespace
}  // namespace magcald
