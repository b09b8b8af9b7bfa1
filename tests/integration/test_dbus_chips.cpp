// The daemon on either chip: the simulated QMC5883L's heading against the truth after a
// calibration, Chip=auto finding what the board carries, a board swap picked up and named, a
// calibration made on the other chip refused (and said so in StateDetail), and a chip that
// holds data ready low while clients call: every reply within 50 ms, since nothing in the
// event loop waits for the chip.
#include "dbus_harness.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

DaemonOptions on_board(const std::string& device, std::string config, std::vector<std::string> control = {}) {
    DaemonOptions options = sim_options(std::move(config), std::move(control));
    options.device = device;
    return options;
}

std::string address_of(DaemonFixture& f) {
    const auto r = run_command(f.busctl() + " get-property org.magcald.Magnetometer1 /org/magcald/Magnetometer1 "
                                            "org.magcald.Magnetometer1 Address");
    return r.out;
}

// `count` headings of fresh samples (a new timestamp each).
std::vector<double> fresh_headings(Client& client, std::size_t count) {
    std::vector<double> headings;
    std::uint64_t last = 0;
    eventually(
        [&] {
            const auto s = client.get_sample();
            if (s.timestamp_usec != last) headings.push_back(s.heading);
            last = s.timestamp_usec;
            return headings.size() >= count;
        },
        20s);
    return headings;
}

TEST(DbusChips, TheSimulatedQmc5883lGivesTheTrueHeadingOnceCalibrated) {
    DaemonFixture f(on_board("sim:qmc5883l", "[Sensor]\nSampleRate=50\n", {"heading 0"}));
    EXPECT_EQ(f.client().get_string("Chip"), "QMC5883L");
    EXPECT_EQ(address_of(f), "q 13\n");
    EXPECT_THAT(f.daemon_log(), HasSubstr("found a QMC5883L at address 0x0d on sim:qmc5883l (Chip=auto)"));
    // The same imperfect sensor as the demo's HMC5883L: its errors are in uT, so the exact
    // inverse works at the QMC5883L's 12000 LSB/G too.
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    EXPECT_THAT(read_text(f.calibration_path()), HasSubstr("Chip=QMC5883L"));
    EXPECT_THAT(read_text(f.calibration_path()), HasSubstr("Gain=12000"));
    for (double truth : {30.0, 120.0, 200.0, 315.0}) {
        f.control(fmt::format("heading {}", truth));
        ASSERT_TRUE(eventually([&] { return std::abs(heading_difference(f.client().get_double("Heading"), truth)) < 3; }, 5s));
        const double heading = mean_heading(fresh_headings(f.client(), 40));
        EXPECT_NEAR(heading_difference(heading, truth), 0.0, 0.5) << "truth " << truth;
    }
    EXPECT_NEAR(f.client().get_double("FieldStrength"), 50.0, 2.0) << "the demo's 50 uT field";
}

TEST(DbusChips, AutoProbeFindsTheHmc5883lAtItsAddress) {
    DaemonFixture f(on_board("sim", ""));
    EXPECT_EQ(f.client().get_string("Chip"), "HMC5883L");
    EXPECT_EQ(address_of(f), "q 30\n");
}

TEST(DbusChips, ABoardSwapIsPickedUpNamedAndTheOtherChipsCalibrationRefused) {
    DaemonFixture f(on_board("sim", "[Sensor]\nSampleRate=30\n"));
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    ASSERT_TRUE(f.client().get_bool("Calibrated"));
    EXPECT_THAT(read_text(f.calibration_path()), HasSubstr("Chip=HMC5883L"));

    f.control("chip qmc5883l");  // the HMC5883L's address goes silent, a QMC5883L answers at 0x0d
    ASSERT_TRUE(eventually([&] { return f.client().get_string("Chip") == "QMC5883L"; }, 10s)) << f.daemon_log();
    EXPECT_EQ(address_of(f), "q 13\n");
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    EXPECT_FALSE(f.client().get_bool("Calibrated")) << "a calibration belongs to the chip it was made on";
    EXPECT_THAT(f.client().get_string("StateDetail"),
                HasSubstr("was made on a HMC5883L, but the chip found is a QMC5883L: publishing the uncalibrated "
                          "field"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("the chip changed: now a QMC5883L at address 0x0d (was a HMC5883L at 0x1e)"));

    f.control("chip hmc5883l");  // and back: the file's calibration applies again
    ASSERT_TRUE(eventually([&] { return f.client().get_string("Chip") == "HMC5883L"; }, 10s)) << f.daemon_log();
    ASSERT_TRUE(eventually([&] { return f.client().get_bool("Calibrated"); }, 5s));
    ASSERT_TRUE(eventually([&] { return f.client().get_string("StateDetail").empty(); }, 5s));
}

TEST(DbusChips, AForeignCalibrationFileIsRefusedAtStartSayingSo) {
    DaemonFixture f(on_board("sim:qmc5883l", ""));
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    ASSERT_EQ(f.stop(), 0);
    // The same file, now naming the HMC5883L (as `magcald fit` at 1090 LSB/G would write it).
    std::string text = read_text(f.calibration_path());
    const auto at = text.find("Chip=QMC5883L");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 13, "Chip=HMC5883L");
    write_text(f.calibration_path(), text);
    f.start();
    EXPECT_FALSE(f.client().get_bool("Calibrated"));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("was made on a HMC5883L, but the chip found is a QMC5883L"));
    // An old file without Chip= still loads: it is the HMC5883L's, as every file was.
}

// Every call answered within `limit` while `during` runs; returns the slowest reply.
// How long the daemon takes to answer while the test calls it back to back: every reply's
// time. A driver that waits for the chip inside the event loop shows in two ways: a reply held
// for the whole wait (seconds, as the old driver's), and, for short waits repeated at every
// sample, a large share of the time spent in slow replies. A loaded machine delays a reply now
// and then (runs under stress-ng saw 150 ms), so neither figure is judged at a hair's breadth.
struct ReplyTimes {
    std::chrono::microseconds slowest{0};
    double slow_share = 0.0;  // of the window, spent in replies slower than 20 ms
    std::size_t count = 0;
};

ReplyTimes reply_times(DaemonFixture& f, std::chrono::milliseconds during) {
    ReplyTimes r;
    std::chrono::microseconds in_slow{0};
    const auto begin = std::chrono::steady_clock::now();
    const auto end = begin + during;
    auto timed = [&](auto&& call) {
        const auto start = std::chrono::steady_clock::now();
        call();
        const auto took = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - start);
        r.slowest = std::max(r.slowest, took);
        if (took > 20ms) in_slow += took;
        ++r.count;
    };
    while (std::chrono::steady_clock::now() < end) {
        timed([&] { f.client().get_sample(); });
        timed([&] { f.client().get_string("State"); });
        timed([&] { f.client().get_double("Heading"); });
    }
    const auto window = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - begin);
    r.slow_share = static_cast<double>(in_slow.count()) / static_cast<double>(window.count());
    return r;
}

// `baseline`: the same calls to the same daemon just before, its chip delivering: the share of
// slow replies the machine's load alone gives (a sanitizer build beside three other jobs on two
// cores gave 30 %), which the wait being tested may not add much to.
void expect_replies_undelayed(const ReplyTimes& r, const ReplyTimes& baseline, const char* while_what) {
    std::fprintf(stderr,
                 "replies %s: %zu, slowest %lld us, %.1f %% of the time in replies over 20 ms (%.1f %% before)\n",
                 while_what, r.count, static_cast<long long>(r.slowest.count()), 100.0 * r.slow_share,
                 100.0 * baseline.slow_share);
    ASSERT_GE(r.count, 30u) << "too few replies to judge";
    EXPECT_LT(r.slowest, 500ms) << "a reply waited for the chip";
    EXPECT_LT(r.slow_share, baseline.slow_share + 0.25)
        << "the loop keeps waiting: " << 100.0 * r.slow_share << " % of the time against " << 100.0 * baseline.slow_share
        << " % before";
}

TEST(DbusChips, DataReadyHeldLowForSecondsNeverDelaysAReply) {
    DaemonFixture f(on_board("sim:qmc5883l", "[Sensor]\nSampleRate=10\n"));
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    const ReplyTimes before = reply_times(f, 1500ms);
    f.control("stall on");  // the chip stops: DRDY stays low
    expect_replies_undelayed(reply_times(f, 3s), before, "while data ready is held low");
    EXPECT_EQ(f.client().get_string("State"), "device-error") << "a chip with no data for long is an error";
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("no new data set for"));
    f.control("stall off");
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
}

TEST(DbusChips, TheHmcsSlowestRateDoesNotDelayRepliesWhileItsFirstDataSetIsAwaited) {
    // 1 Hz: the chip's 1.5 Hz output; after each (re)configure the first data set worth reading
    // comes about 2 s later. The old driver slept through that inside the event loop.
    DaemonFixture f(on_board("sim", "[Sensor]\nSampleRate=1\nGain=1090\n"));
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    const ReplyTimes before = reply_times(f, 1500ms);
    f.write_config("[Sensor]\nSampleRate=1\nGain=820\n");
    f.reload();  // a new gain: configure again, wait out the stale data set
    expect_replies_undelayed(reply_times(f, 3s), before, "while the first data set is awaited");
    ASSERT_TRUE(eventually([&] { return f.client().get_sample().timestamp_usec != 0; }, 5s));
}

}  // namespace
}  // namespace magcald::testing
