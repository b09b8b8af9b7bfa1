// The daemon's sensor supervision on a simulated HMC5883L and a made-up clock: set-up, the
// states and words of each failure, exponential backoff, recovery, re-opening a vanished
// node, and new settings, all without waiting.
#include "magcald/service/sensor_supervisor.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <memory>

namespace magcald::service {
namespace {

using namespace std::chrono_literals;
using chip::Hmc5883l;
using Kind = SensorEvent::Kind;
using ::testing::HasSubstr;

// What the opener hands out: a view of the test's one simulated chip, so the test can unplug
// it while the supervisor owns "the device".
class SimView final : public i2c::Device {
public:
    explicit SimView(sim::SimHmc5883l& sim) : sim_(sim) {}
    void write_register(std::uint8_t reg, std::uint8_t value) override { sim_.write_register(reg, value); }
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override { sim_.read_registers(first, out); }
    std::string description() const override { return sim_.description(); }

private:
    sim::SimHmc5883l& sim_;
};

class SupervisorTest : public ::testing::Test {
protected:
    SupervisorTest()
        : sim(sim::SensorModel({50, 65}, {}, 1090, 3), [this] { return now; }),
          supervisor(
              [this]() -> std::unique_ptr<i2c::Device> {
                  ++opens;
                  if (node_missing) throw i2c::BusError("opening /dev/i2c-9 failed: No such file or directory", ENOENT);
                  return std::make_unique<SimView>(sim);
              },
              Hmc5883l::continuous_settings(Hmc5883l::kDefaultGain, Hmc5883l::Averaging::X8, 15),
              [this](std::chrono::microseconds d) { now += d; }) {}

    // The supervisor's clock in microseconds; the sim's advances with the driver's waits too.
    std::uint64_t usec() const { return static_cast<std::uint64_t>(now.count() / 1000); }
    SensorEvent tick_at(std::uint64_t at_usec) {
        if (std::chrono::nanoseconds(at_usec * 1000) > now) now = std::chrono::nanoseconds(at_usec * 1000);
        return supervisor.tick(at_usec);
    }

    std::chrono::nanoseconds now{0};
    sim::SimHmc5883l sim;
    int opens = 0;
    bool node_missing = false;
    SensorSupervisor supervisor;
};

TEST(Backoff, DoublesFrom100MsUpTo3s) {
    EXPECT_EQ(backoff_usec(1), 100'000u);
    EXPECT_EQ(backoff_usec(2), 200'000u);
    EXPECT_EQ(backoff_usec(5), 1'600'000u);
    EXPECT_EQ(backoff_usec(6), 3'000'000u);
    EXPECT_EQ(backoff_usec(1000), 3'000'000u);
}

TEST_F(SupervisorTest, TheFirstTickSetsUpAndReads) {
    const SensorEvent event = supervisor.tick(0);
    ASSERT_EQ(event.kind, Kind::Reading);
    EXPECT_TRUE(event.set_up);
    EXPECT_EQ(event.failures_before, 0);
    EXPECT_TRUE(event.reading->discarded_stale) << "the first configure counts as a gain change";
    EXPECT_TRUE(supervisor.ready());
    const SensorEvent next = tick_at(usec() + 66'667);
    ASSERT_EQ(next.kind, Kind::Reading);
    EXPECT_FALSE(next.set_up);
    EXPECT_EQ(opens, 1);
}

TEST_F(SupervisorTest, AnUnpluggedChipIsNoDeviceAndRetriedWithBackoffOnTheSameNode) {
    ASSERT_EQ(supervisor.tick(0).kind, Kind::Reading);
    sim.unplug(ENXIO);
    std::uint64_t t = usec() + 10'000;
    SensorEvent event = tick_at(t);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::NoDevice);
    EXPECT_THAT(event.detail, HasSubstr("No such device or address"));
    EXPECT_FALSE(event.same_problem);
    EXPECT_FALSE(supervisor.ready());

    const std::uint64_t expected[] = {100'000, 200'000, 400'000, 800'000, 1'600'000, 3'000'000, 3'000'000};
    for (std::size_t i = 0; i < std::size(expected); ++i) {
        const std::uint64_t wait = expected[i];
        EXPECT_EQ(event.retry_in_usec, wait);
        EXPECT_EQ(tick_at(t + wait - 1).kind, Kind::Waiting) << "nothing is tried before the backoff ends";
        t += wait;
        event = tick_at(t);
        ASSERT_EQ(event.kind, Kind::Failed);
        EXPECT_EQ(event.state, SensorState::NoDevice);
        // The first retry fails in the probe, with other words than the read; from then on the
        // words repeat, so the daemon logs them once.
        EXPECT_EQ(event.same_problem, i > 0) << "retry " << i + 1;
    }
    EXPECT_THAT(event.detail, HasSubstr("no device acknowledged"));
    EXPECT_EQ(opens, 1) << "a chip that does not answer is retried on the open node";

    sim.replug();
    t += event.retry_in_usec;
    event = tick_at(t);
    ASSERT_EQ(event.kind, Kind::Reading);
    EXPECT_TRUE(event.set_up);
    EXPECT_EQ(event.failures_before, 8);
    EXPECT_EQ(supervisor.failures(), 0);
    t = usec() + 10'000;
    sim.fail_next(1, EIO);
    event = tick_at(t);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.retry_in_usec, 100'000u) << "the backoff starts over after a recovery";
}

TEST_F(SupervisorTest, AVanishedNodeIsOpenedAgain) {
    ASSERT_EQ(supervisor.tick(0).kind, Kind::Reading);
    sim.fail_next(1, ENODEV);  // the adapter went away under the open descriptor
    node_missing = true;
    SensorEvent event = tick_at(usec() + 10'000);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::NoDevice);
    event = tick_at(usec() + event.retry_in_usec);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_THAT(event.detail, HasSubstr("/dev/i2c-9"));
    EXPECT_EQ(opens, 2) << "ENODEV: the node is opened again, not retried";
    node_missing = false;
    event = tick_at(usec() + event.retry_in_usec);
    ASSERT_EQ(event.kind, Kind::Reading);
    EXPECT_EQ(opens, 3);
}

TEST_F(SupervisorTest, ABusErrorIsDeviceErrorAndAWrongChipIsNamed) {
    sim.set_id(sim::SimHmc5883l::kQmcId);
    SensorEvent event = supervisor.tick(0);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::DeviceError);
    EXPECT_THAT(event.detail, HasSubstr("QMC5883L"));
    sim.set_id(sim::SimHmc5883l::kHmcId);
    event = tick_at(event.retry_in_usec);
    ASSERT_EQ(event.kind, Kind::Reading);
    EXPECT_EQ(opens, 1) << "the wrong chip was retried on the same node";

    sim.fail_next(1, EIO);
    event = tick_at(usec() + 10'000);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::DeviceError);
    EXPECT_THAT(event.detail, HasSubstr("Input/output error"));
}

TEST_F(SupervisorTest, NewSettingsSetTheChipUpAgainOnTheSameNode) {
    ASSERT_EQ(supervisor.tick(0).kind, Kind::Reading);
    Hmc5883l::Settings lower = supervisor.settings();
    lower.gain = Hmc5883l::Gain::Ga4_0;
    supervisor.reconfigure(lower);
    EXPECT_FALSE(supervisor.ready());
    const SensorEvent event = tick_at(usec() + 66'667);
    ASSERT_EQ(event.kind, Kind::Reading);
    EXPECT_TRUE(event.set_up);
    EXPECT_EQ(event.reading->gain, Hmc5883l::Gain::Ga4_0);
    EXPECT_EQ(sim.peek(0x01), 0x80) << "CRB holds GN=4";
    EXPECT_EQ(opens, 1);
    supervisor.reconfigure(lower);
    EXPECT_TRUE(supervisor.ready()) << "the same settings change nothing";
}

}  // namespace
}  // namespace magcald::service
