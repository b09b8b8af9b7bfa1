// The PropertiesChanged rate limit, on a made-up clock.
#include "magcald/service/signal_limiter.hpp"

#include <gtest/gtest.h>

namespace magcald::service {
namespace {

TEST(SignalLimiter, TheFirstChangeGoesOutAtOnceThenOneIntervalApart) {
    SignalLimiter limiter(10.0);  // 100 ms
    EXPECT_EQ(limiter.interval_usec(), 100'000u);
    EXPECT_EQ(limiter.earliest_signal(5'000'000), 5'000'000u) << "nothing sent yet";
    limiter.signalled(5'000'000);
    EXPECT_EQ(limiter.earliest_signal(5'000'001), 5'100'000u);
    EXPECT_EQ(limiter.earliest_signal(5'099'999), 5'100'000u);
    EXPECT_EQ(limiter.earliest_signal(5'100'000), 5'100'000u) << "exactly one interval: now";
    EXPECT_EQ(limiter.earliest_signal(7'000'000), 7'000'000u);
}

TEST(SignalLimiter, OverManyChangesTheSignalsNeverExceedTheRate) {
    SignalLimiter limiter(4.0);  // 250 ms
    int signals = 0;
    std::uint64_t scheduled = 0;
    bool pending = false;
    // A change every 13.3 ms (75 Hz) for 10 s, handled as DbusObject::publish does.
    for (std::uint64_t t = 0; t <= 10'000'000; t += 13'333) {
        if (pending && t >= scheduled) {
            limiter.signalled(t);
            ++signals;
            pending = false;
        }
        if (pending) continue;
        const std::uint64_t due = limiter.earliest_signal(t);
        if (due == t) {
            limiter.signalled(t);
            ++signals;
        } else {
            scheduled = due;
            pending = true;
        }
    }
    EXPECT_GE(signals, 39);
    EXPECT_LE(signals, 41) << "4 a second over 10 s";
}

TEST(SignalLimiter, ANewRateAppliesToTheNextSignal) {
    SignalLimiter limiter(10.0);
    limiter.signalled(0);
    limiter.set_rate(0.5);
    EXPECT_EQ(limiter.earliest_signal(1), 2'000'000u);
    limiter.set_rate(1000);
    EXPECT_EQ(limiter.earliest_signal(1), 1'000u);
}

// A waiting signal's timer slack, at both of its limits: a sample period, at most half the
// interval, never under 1 ms.
TEST(SignalLimiter, ATimersSlackIsASamplePeriodWithinAMillisecondAndHalfTheInterval) {
    SignalLimiter limiter(10.0);  // 100 ms: half is 50 ms
    EXPECT_EQ(limiter.timer_slack_usec(75.0), 13'333u) << "one sample period";
    EXPECT_EQ(limiter.timer_slack_usec(1000.0), 1'000u) << "exactly the floor";
    EXPECT_EQ(limiter.timer_slack_usec(4000.0), 1'000u) << "a 250 us period is held at the 1 ms floor";
    EXPECT_EQ(limiter.timer_slack_usec(0.0), 1'000u) << "no rate known yet";
    EXPECT_EQ(limiter.timer_slack_usec(20.0), 50'000u) << "exactly half the interval";
    EXPECT_EQ(limiter.timer_slack_usec(0.75), 50'000u) << "a slow rate does not hold signals back";
    limiter.set_rate(1000.0);  // 1 ms: half is 0.5 ms, under the floor
    EXPECT_EQ(limiter.timer_slack_usec(75.0), 1'000u);
    EXPECT_EQ(limiter.timer_slack_usec(0.0), 1'000u);
}

}  // namespace
}  // namespace magcald::service
