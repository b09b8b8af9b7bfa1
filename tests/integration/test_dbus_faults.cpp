// Sensor failures never kill the daemon: State tells what is wrong and it recovers.
// Also the systemd protocol: READY=1 once the name is owned, STATUS=, WATCHDOG=1.
#include "dbus_harness.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

TEST(DbusFaults, InjectedBusErrorsGiveDeviceErrorThenRecovery) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=30\n"));
    f.control("fault eio 5");
    ASSERT_TRUE(f.wait_for_state("device-error", 5s));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("Input/output error"));
    EXPECT_TRUE(std::isnan(f.client().get_double("Heading"))) << "no valid sample while the device fails";
    EXPECT_TRUE(std::isnan(f.client().get_sample().heading));
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    EXPECT_FALSE(std::isnan(f.client().get_double("Heading")));
    EXPECT_EQ(f.client().get_string("StateDetail"), "");
    const std::string log = f.daemon_log();
    EXPECT_THAT(log, HasSubstr("<4>sensor device-error:"));
    EXPECT_THAT(log, HasSubstr("<5>sensor on sim is back after"));
}

TEST(DbusFaults, UnpluggedDeviceIsNoDeviceUntilReplugged) {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=30\n");
    options.verbose = true;  // each retry is a debug line
    DaemonFixture f(options);
    f.control("unplug");
    ASSERT_TRUE(f.wait_for_state("no-device", 5s));
    // Not a fixed wait: the daemon says when it has tried again (100, 200, 400 ms backoff).
    ASSERT_TRUE(eventually([&] { return f.daemon_log().find("sensor still no-device") != std::string::npos &&
                                        f.daemon_log().find("(attempt 3,") != std::string::npos; }, 20s))
        << f.daemon_log();
    EXPECT_EQ(f.client().get_string("State"), "no-device") << "stays so while unplugged";
    f.control("replug");
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    EXPECT_TRUE(f.daemon().running());
}

// A power glitch (the chip back at its reset defaults, no error seen): the configuration
// read-back finds it, the chip is configured again, and Reinitialisations and the log count it.
TEST(DbusFaults, AChipResetInPlaceIsConfiguredAgainAndCounted) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=30\n"));
    EXPECT_EQ(f.client().get_u64("Reinitialisations"), 0u);
    f.control("replug");  // without an unplug: the registers reset, the bus never failed
    // The read-back comes every kConfigurationCheckInterval (300) data sets, 10 s at 30 Hz: a
    // bound of one interval was met by a hair on an idle machine and missed on a loaded one.
    ASSERT_TRUE(eventually([&] { return f.client().get_u64("Reinitialisations") == 1; }, 20s)) << f.daemon_log();
    EXPECT_THAT(f.daemon_log(), HasSubstr("the chip was configured again (1 times so far)"));
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    EXPECT_TRUE(wait_for_fresh_sample(f.client(), 5s)) << "sampling again";
}

DaemonOptions not_waiting(DaemonOptions options) {
    options.wait_running = false;
    return options;
}

TEST(DbusFaults, AWrongChipIsReportedWithWhatAnsweredAtBothAddresses) {
    DaemonFixture f(not_waiting(sim_options("", {"id 58 59 5a"})));
    ASSERT_TRUE(f.wait_for_state("device-error", 5s));
    const std::string detail = f.client().get_string("StateDetail");
    EXPECT_THAT(detail, HasSubstr("HMC5883L at 0x1e: no HMC5883L on"));
    EXPECT_THAT(detail, HasSubstr("read 58 59 5a"));
    EXPECT_THAT(detail, HasSubstr("QMC5883L at 0x0d"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("read 58 59 5a"));
    f.control("id 48 34 33");
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
}

TEST(DbusFaults, AFixedChipThatIsNotThereSaysWhich) {
    DaemonFixture f(not_waiting(sim_options("[Sensor]\nChip=qmc5883l\n")));
    ASSERT_TRUE(f.wait_for_state("no-device", 5s));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("Chip=QMC5883L"));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("QMC5883L at 0x0d"));
    f.control("chip qmc5883l");
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    EXPECT_EQ(f.client().get_string("Chip"), "QMC5883L");
}

TEST(DbusFaults, SaturationIsAStateAndNoHeading) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=30\n"));
    f.control("saturate on");
    ASSERT_TRUE(f.wait_for_state("saturated", 5s));
    EXPECT_TRUE(std::isnan(f.client().get_double("Heading")));
    EXPECT_TRUE(std::isnan(f.client().get_field().x()));
    const auto raw = f.client().get_raw_field();
    EXPECT_EQ(raw[0], -4096) << "RawField shows what was read";
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("-4096"));
    f.control("saturate off");
    ASSERT_TRUE(f.wait_for_state("running", 5s));
    EXPECT_FALSE(std::isnan(f.client().get_double("Heading")));
}

TEST(DbusFaults, AMissingDeviceNodeIsNoDeviceAndTheDaemonStaysUp) {
    DaemonOptions options = not_waiting(sim_options(""));
    options.device = "/dev/i2c-magcald-test-missing";
    options.verbose = true;  // each retry is a debug line
    DaemonFixture f(options);
    ASSERT_TRUE(f.wait_for_state("no-device", 5s));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("/dev/i2c-magcald-test-missing"));
    EXPECT_EQ(f.client().get_string("Device"), "/dev/i2c-magcald-test-missing");
    EXPECT_TRUE(std::isnan(f.client().get_sample().heading));
    // Still up after it has retried (the daemon's own line), not after some fixed time.
    ASSERT_TRUE(eventually([&] { return f.daemon_log().find("(attempt 2,") != std::string::npos; }, 20s))
        << f.daemon_log();
    EXPECT_TRUE(f.daemon().running());
}

TEST(DbusFaults, ReadRawTimesOutWhileTheDeviceIsGone) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n"));
    f.control("unplug");
    ASSERT_TRUE(f.wait_for_state("no-device", 5s));
    std::string message;
    // 10 samples at 75 Hz: the daemon gives up after 2 * 0.13 s + 2 s.
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(f.client().read_raw(10, nullptr, &message), "org.magcald.Magnetometer1.Error.Timeout");
    EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
    EXPECT_THAT(message, HasSubstr("got 0 of 10 raw samples in time; State is no-device"));
}

// A datagram socket standing in for systemd's NOTIFY_SOCKET.
class NotifySocket {
public:
    explicit NotifySocket(const std::string& path) : path_(path) {
        fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path.c_str());
        if (::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) throw std::runtime_error("bind");
    }
    ~NotifySocket() { ::close(fd_); }
    // Every datagram received within `duration`.
    std::string receive_for(std::chrono::milliseconds duration) {
        std::string all;
        const auto end = std::chrono::steady_clock::now() + duration;
        while (std::chrono::steady_clock::now() < end) {
            timeval tv{0, 20000};
            ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
            char buffer[4096];
            const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
            if (n > 0) all.append(buffer, static_cast<std::size_t>(n)).append("\n");
        }
        return all;
    }

private:
    std::string path_;
    int fd_ = -1;
};

TEST(DbusFaults, NotifiesReadyStatusAndWatchdog) {
    TempDir dir;
    NotifySocket notify(dir.file("notify"));
    DaemonOptions options = sim_options("");
    options.env = {{"NOTIFY_SOCKET", dir.file("notify")}, {"WATCHDOG_USEC", "200000"}};
    DaemonFixture f(options);
    const std::string messages = notify.receive_for(1500ms);
    EXPECT_THAT(messages, HasSubstr("READY=1"));
    EXPECT_THAT(messages, HasSubstr("STATUS=running, heading "));
    EXPECT_THAT(messages, HasSubstr("WATCHDOG=1"));
    f.control("unplug");
    ASSERT_TRUE(f.wait_for_state("no-device", 5s));
    EXPECT_THAT(notify.receive_for(300ms), HasSubstr("STATUS=no-device: "));
}

// STATUS= goes out at once on a change of state, and otherwise at most once a second (with the
// heading): not once a sample, which would make systemd's journal of the unit's status churn.
TEST(DbusFaults, StatusIsSentAtMostOnceASecondWhileNothingChanges) {
    TempDir dir;
    NotifySocket notify(dir.file("notify"));
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=30\n");
    options.env = {{"NOTIFY_SOCKET", dir.file("notify")}};
    DaemonFixture f(options);
    notify.receive_for(500ms);  // start-up's
    const std::string steady = notify.receive_for(3000ms);
    const int statuses = occurrences(steady, "STATUS=");
    EXPECT_GE(statuses, 2) << steady;
    EXPECT_LE(statuses, 4) << "90 samples in 3 s; " << steady;
}

}  // namespace
}  // namespace magcald::testing
