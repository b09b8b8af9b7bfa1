// The daemon's sensor supervision on a simulated board and a made-up clock: Chip=auto finding
// either chip, what nothing found says, the states and words of each failure, exponential
// backoff, recovery, a board swap, a chip that stops delivering data (no tick ever waits), the
// configuration read-back, and new settings, all without waiting.
#include "magcald/service/sensor_supervisor.hpp"
#include "magcald/sim/sim_board.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <memory>

namespace magcald::service {
namespace {

using namespace std::chrono_literals;
using Kind = SensorEvent::Kind;
using ::testing::HasSubstr;

// Counts the transactions the supervisor makes, whatever address it opened.
class CountingView final : public i2c::Device {
public:
    CountingView(std::unique_ptr<i2c::Device> inner, int& transactions) : inner_(std::move(inner)), count_(transactions) {}
    void write_register(std::uint8_t reg, std::uint8_t value) override {
        ++count_;
        inner_->write_register(reg, value);
    }
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override {
        ++count_;
        inner_->read_registers(first, out);
    }
    std::string description() const override { return inner_->description(); }

private:
    std::unique_ptr<i2c::Device> inner_;
    int& count_;
};

class SupervisorTest : public ::testing::Test {
protected:
    explicit SupervisorTest(ChipModel carried = ChipModel::Hmc5883l, chip::ChipChoice choice = {})
        : board(std::make_shared<sim::SimBoard>(sim::SensorModel({50, 65}, {}, 1090, 3), [this] { return now; },
                                                carried, "test board")),
          supervisor(
              [this](std::uint8_t address) -> std::unique_ptr<i2c::Device> {
                  ++opens;
                  if (node_missing) throw i2c::BusError("opening /dev/i2c-9 failed: No such file or directory", ENOENT);
                  return std::make_unique<CountingView>(board->open(address), transactions);
              },
              choice, chip::MeasurementSettings{}) {}

    std::uint64_t usec() const { return static_cast<std::uint64_t>(now.count() / 1000); }
    // Moves the clock (the only thing that does: no tick sleeps) and ticks.
    SensorEvent tick_at(std::uint64_t at_usec) {
        if (std::chrono::nanoseconds(at_usec * 1000) > now) now = std::chrono::nanoseconds(at_usec * 1000);
        const auto before = now;
        SensorEvent event = supervisor.tick(at_usec);
        EXPECT_EQ(now, before) << "a tick never waits";
        return event;
    }
    // Ticks every `step` until a reading (or `limit` ticks): the first one after a set-up.
    SensorEvent first_reading(std::uint64_t step = 66'667, int limit = 20) {
        for (int i = 0; i < limit; ++i) {
            SensorEvent event = tick_at(usec() + step);
            if (event.kind != Kind::Waiting) return event;
        }
        return {};
    }

    std::chrono::nanoseconds now{0};
    std::shared_ptr<sim::SimBoard> board;
    int opens = 0;
    int transactions = 0;
    bool node_missing = false;
    SensorSupervisor supervisor;
};

class QmcSupervisorTest : public SupervisorTest {
protected:
    QmcSupervisorTest() : SupervisorTest(ChipModel::Qmc5883l) {}
};

TEST(Backoff, DoublesFrom100MsUpTo3s) {
    EXPECT_EQ(backoff_usec(1), 100'000u);
    EXPECT_EQ(backoff_usec(2), 200'000u);
    EXPECT_EQ(backoff_usec(5), 1'600'000u);
    EXPECT_EQ(backoff_usec(6), 3'000'000u);
    EXPECT_EQ(backoff_usec(1000), 3'000'000u);
}

TEST_F(SupervisorTest, AutoFindsTheHmcAndCollectsOnceTheFirstDataSetIsDue) {
    const SensorEvent event = tick_at(0);
    EXPECT_EQ(event.kind, Kind::Waiting) << "set up; the first data set is not there yet";
    EXPECT_TRUE(event.set_up);
    EXPECT_EQ(supervisor.chip(), ChipModel::Hmc5883l);
    EXPECT_EQ(supervisor.address(), 0x1e);
    const int after_setup = transactions;
    EXPECT_EQ(tick_at(1000).kind, Kind::Waiting);
    EXPECT_EQ(transactions, after_setup) << "nothing is read before the data set is due";
    const SensorEvent reading = first_reading();
    ASSERT_EQ(reading.kind, Kind::Reading);
    EXPECT_EQ(reading.reading->gain_lsb_per_gauss, 1090);
    EXPECT_EQ(transactions, after_setup + 1) << "one bus transaction per sample";
    ASSERT_EQ(tick_at(usec() + 66'667).kind, Kind::Reading);
    EXPECT_EQ(transactions, after_setup + 2);
    EXPECT_EQ(opens, 1);
}

TEST_F(QmcSupervisorTest, AutoFindsTheQmcAtItsAddressAfterTheHmcsIsSilent) {
    EXPECT_TRUE(tick_at(0).set_up);
    EXPECT_EQ(supervisor.chip(), ChipModel::Qmc5883l);
    EXPECT_EQ(supervisor.address(), 0x0d);
    EXPECT_EQ(opens, 2) << "0x1e tried first";
    const int after_setup = transactions;
    const SensorEvent reading = first_reading();
    ASSERT_EQ(reading.kind, Kind::Reading);
    EXPECT_EQ(reading.reading->gain_lsb_per_gauss, 12000);
    EXPECT_EQ(transactions, after_setup + 1) << "status and data in one transaction";
    // The field in uT agrees with the truth's strength (50 uT, no sensor errors).
    const Eigen::Vector3d ut = reading.reading->counts * 100.0 / 12000.0;
    EXPECT_NEAR(ut.norm(), 50.0, 1.0);
}

TEST_F(SupervisorTest, NothingFoundNamesBothAddressesAndWhatAnswered) {
    board->unplug(ENXIO);
    SensorEvent event = tick_at(0);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::NoDevice);
    EXPECT_THAT(event.detail, HasSubstr("HMC5883L at 0x1e"));
    EXPECT_THAT(event.detail, HasSubstr("QMC5883L at 0x0d"));
    board->replug();
    board->set_id({'X', 'Y', 'Z'});  // something answers at 0x1e, but not an HMC5883L
    event = tick_at(event.retry_in_usec);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::DeviceError) << "something answered";
    EXPECT_THAT(event.detail, HasSubstr("read 58 59 5a"));
    EXPECT_THAT(event.detail, HasSubstr("0x0d"));
}

TEST_F(SupervisorTest, AnUnpluggedChipIsNoDeviceAndRetriedWithBackoff) {
    tick_at(0);
    ASSERT_EQ(first_reading().kind, Kind::Reading);
    board->unplug(ENXIO);
    std::uint64_t t = usec() + 66'667;
    SensorEvent event = tick_at(t);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::NoDevice);
    EXPECT_THAT(event.detail, HasSubstr("No such device or address"));
    EXPECT_FALSE(supervisor.ready());
    const std::uint64_t expected[] = {100'000, 200'000, 400'000, 800'000, 1'600'000, 3'000'000, 3'000'000};
    for (std::size_t i = 0; i < std::size(expected); ++i) {
        EXPECT_EQ(event.retry_in_usec, expected[i]);
        EXPECT_EQ(tick_at(t + expected[i] - 1).kind, Kind::Waiting) << "nothing is tried before the backoff ends";
        t += expected[i];
        event = tick_at(t);
        ASSERT_EQ(event.kind, Kind::Failed);
        EXPECT_EQ(event.same_problem, i > 0) << "the probe's words repeat from the second retry on";
    }
    board->replug();
    event = tick_at(t + event.retry_in_usec);
    EXPECT_TRUE(event.set_up);
    EXPECT_EQ(event.failures_before, 8);
    ASSERT_EQ(first_reading().kind, Kind::Reading);
    board->fail_next(1, EIO);
    event = tick_at(usec() + 66'667);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::DeviceError);
    EXPECT_THAT(event.detail, HasSubstr("Input/output error"));
    EXPECT_EQ(event.retry_in_usec, 100'000u) << "the backoff starts over after a recovery";
}

TEST_F(SupervisorTest, AMissingNodeIsNoDeviceNamingThePath) {
    node_missing = true;
    const SensorEvent event = tick_at(0);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::NoDevice);
    EXPECT_THAT(event.detail, HasSubstr("/dev/i2c-9"));
    EXPECT_EQ(opens, 1) << "a missing node is the same at every address: said once";
}

TEST_F(SupervisorTest, ABoardSwapIsPickedUpAndNamed) {
    tick_at(0);
    ASSERT_EQ(first_reading().kind, Kind::Reading);
    board->select_chip(ChipModel::Qmc5883l);
    SensorEvent event = tick_at(usec() + 66'667);
    ASSERT_EQ(event.kind, Kind::Failed) << "the HMC5883L's address no longer answers";
    EXPECT_EQ(event.state, SensorState::NoDevice);
    event = tick_at(usec() + event.retry_in_usec);
    EXPECT_TRUE(event.set_up);
    EXPECT_EQ(supervisor.chip(), ChipModel::Qmc5883l);
    EXPECT_EQ(supervisor.address(), 0x0d);
    const SensorEvent reading = first_reading();
    ASSERT_EQ(reading.kind, Kind::Reading);
    EXPECT_EQ(reading.reading->gain_lsb_per_gauss, 12000);
}

TEST(SupervisorChoice, AFixedChipProbesOnlyItsAddress) {
    std::chrono::nanoseconds now{0};
    auto board = std::make_shared<sim::SimBoard>(sim::SensorModel({50, 65}, {}, 1090, 3), [&] { return now; },
                                                 ChipModel::Qmc5883l, "test board");
    std::vector<std::uint8_t> opened;
    SensorSupervisor supervisor(
        [&](std::uint8_t address) {
            opened.push_back(address);
            return board->open(address);
        },
        chip::ChipChoice{.model = ChipModel::Hmc5883l, .address = std::nullopt}, chip::MeasurementSettings{});
    const SensorEvent event = supervisor.tick(0);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_THAT(event.detail, HasSubstr("Chip=HMC5883L"));
    EXPECT_EQ(opened, std::vector<std::uint8_t>{0x1e});
}

TEST_F(QmcSupervisorTest, AChipThatStopsDeliveringIsAnErrorAfterAWhileAndNoTickWaits) {
    tick_at(0);
    ASSERT_EQ(first_reading(20'000).kind, Kind::Reading);
    board->hold_data(true);
    // 10 Hz output at the default 15 Hz sample rate? No: the slowest rate >= 15 Hz is 50 Hz.
    SensorEvent event;
    int waiting = 0;
    for (int i = 0; i < 100 && event.kind != Kind::Failed; ++i) {
        event = tick_at(usec() + 20'000);
        if (event.kind == Kind::Waiting) ++waiting;
    }
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::DeviceError);
    EXPECT_THAT(event.detail, HasSubstr("no new data set for"));
    EXPECT_GE(waiting, 10) << "data ready low: ticks wait (return) rather than block";
    board->hold_data(false);
    event = tick_at(usec() + event.retry_in_usec);
    EXPECT_TRUE(event.set_up);
    EXPECT_EQ(first_reading(20'000).kind, Kind::Reading);
}

TEST_F(QmcSupervisorTest, AChipResetToStandbyIsCaughtByTheReadBackAndConfiguredAgain) {
    tick_at(0);
    ASSERT_EQ(first_reading(20'000).kind, Kind::Reading);
    board->qmc().replug();  // a brown-out: every register back to its power-on default (standby)
    SensorEvent event;
    for (int i = 0; i < 50 && event.reinitialised.empty(); ++i) {
        event = tick_at(usec() + 20'000);
        ASSERT_NE(event.kind, Kind::Failed) << event.detail;
    }
    EXPECT_THAT(event.reinitialised, HasSubstr("control 1 0x00"));
    EXPECT_THAT(event.reinitialised, HasSubstr("the chip was reset"));
    EXPECT_EQ(supervisor.reinitialisations(), 1);
    EXPECT_EQ(first_reading(20'000).kind, Kind::Reading) << "data again after the re-initialisation";
}

TEST_F(SupervisorTest, TheHmcsConfigurationIsReadBackEveryFewHundredSamples) {
    tick_at(0);
    ASSERT_EQ(first_reading().kind, Kind::Reading);
    board->hmc().replug();  // back to CRA 0x10, CRB 0x20, single mode: stale data keeps coming
    int readings = 0;
    SensorEvent event;
    while (event.reinitialised.empty() && readings <= kConfigurationCheckInterval) {
        event = tick_at(usec() + 66'667);
        if (event.kind == Kind::Reading) ++readings;
    }
    EXPECT_LT(readings, kConfigurationCheckInterval) << "caught within one check interval";
    EXPECT_THAT(event.reinitialised, HasSubstr("CRA 0x10 CRB 0x20"));
    EXPECT_EQ(supervisor.reinitialisations(), 1);
    EXPECT_EQ(board->hmc().peek(0x00), 0x70) << "8x averaging at 15 Hz again";
}

TEST_F(SupervisorTest, TheReadBackOfAHealthyChipChangesNothing) {
    tick_at(0);
    for (int i = 0; i < kConfigurationCheckInterval + 5; ++i) {
        const SensorEvent event = tick_at(usec() + 66'667);
        EXPECT_TRUE(event.reinitialised.empty());
    }
    EXPECT_EQ(supervisor.reinitialisations(), 0);
}

// The read-back interval counts the data sets since the last set-up: a chip set up again (new
// settings here; a recovery alike) has its first read-back after a whole interval, not after
// what was left of the old one. A read-back is the tick of two transactions (the 3-byte
// read-back, then the data set).
TEST_F(SupervisorTest, TheReadBackIntervalStartsAgainAtEachSetUp) {
    tick_at(0);
    ASSERT_EQ(first_reading().kind, Kind::Reading);
    for (int i = 0; i < 200; ++i) ASSERT_EQ(tick_at(usec() + 66'667).kind, Kind::Reading);
    chip::MeasurementSettings lower = supervisor.settings();
    lower.gain_lsb_per_gauss = 440;
    supervisor.reconfigure(lower);
    ASSERT_TRUE(tick_at(usec() + 66'667).set_up);
    ASSERT_EQ(first_reading().kind, Kind::Reading);
    int readings = 1;
    for (; readings < 2 * kConfigurationCheckInterval; ++readings) {
        const int before = transactions;
        ASSERT_EQ(tick_at(usec() + 66'667).kind, Kind::Reading);
        if (transactions - before == 2) break;
    }
    EXPECT_EQ(readings, kConfigurationCheckInterval) << "data sets since the set-up before its first read-back";
}

TEST_F(SupervisorTest, NewSettingsSetTheChipUpAgain) {
    tick_at(0);
    ASSERT_EQ(first_reading().kind, Kind::Reading);
    chip::MeasurementSettings lower = supervisor.settings();
    lower.gain_lsb_per_gauss = 440;
    supervisor.reconfigure(lower);
    EXPECT_FALSE(supervisor.ready());
    EXPECT_TRUE(tick_at(usec() + 66'667).set_up);
    const SensorEvent event = first_reading();
    ASSERT_EQ(event.kind, Kind::Reading);
    EXPECT_EQ(event.reading->gain_lsb_per_gauss, 440);
    EXPECT_EQ(board->hmc().peek(0x01), 0x80) << "CRB holds GN=4";
    supervisor.reconfigure(lower);
    EXPECT_TRUE(supervisor.ready()) << "the same settings change nothing";
}

TEST_F(QmcSupervisorTest, AGainTheChipHasNotIsADeviceErrorNamingItsGains) {
    chip::MeasurementSettings hmc_gain;
    hmc_gain.gain_lsb_per_gauss = 1090;
    supervisor.reconfigure(hmc_gain);
    const SensorEvent event = tick_at(0);
    ASSERT_EQ(event.kind, Kind::Failed);
    EXPECT_EQ(event.state, SensorState::DeviceError);
    EXPECT_THAT(event.detail, HasSubstr("the QMC5883L has no gain 1090 LSB/gauss: choose 12000 (2 G range) or 3000"));
}

}  // namespace
}  // namespace magcald::service
