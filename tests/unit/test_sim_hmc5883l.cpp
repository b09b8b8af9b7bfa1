// The simulated HMC5883L at register level, and the real driver running on it.
#include "magcald/chip/hmc5883l/hmc5883l.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;
using chip::Hmc5883l;
using ::testing::HasSubstr;

// A sim on a hand-driven clock, with a perfect (or chosen) sensor.
class SimTest : public ::testing::Test {
protected:
    explicit SimTest(SensorErrors errors = {}, WorldField field = {50.0, 65.0})
        : sim(SensorModel(field, errors, 1090.0, 42), [this] { return now; }) {}

    std::uint8_t reg(std::uint8_t r) {
        std::array<std::uint8_t, 1> b{};
        sim.read_registers(r, b);
        return b[0];
    }
    std::array<std::int16_t, 3> data_xyz() {  // sensor order
        std::array<std::uint8_t, 6> b{};
        sim.read_registers(0x03, b);
        auto be = [&](int i) { return static_cast<std::int16_t>((b[static_cast<std::size_t>(i)] << 8) | b[static_cast<std::size_t>(i + 1)]); };
        return {be(0), be(4), be(2)};
    }
    Hmc5883l driver() {
        return Hmc5883l::open(sim, [this](std::chrono::microseconds d) { now += d; });
    }

    std::chrono::nanoseconds now{0};
    SimHmc5883l sim;
};

TEST_F(SimTest, IdRegistersAndPointerWrapping) {
    std::array<std::uint8_t, 3> id{};
    sim.read_registers(0x0A, id);
    EXPECT_EQ(id, (std::array<std::uint8_t, 3>{'H', '4', '3'}));
    // Defaults, then a burst across the end of the data registers re-reads from 0x03.
    std::array<std::uint8_t, 3> config{};
    sim.read_registers(0x00, config);
    EXPECT_EQ(config, (std::array<std::uint8_t, 3>{0x10, 0x20, 0x01}));
    sim.write_register(0x00, 0x18);
    std::array<std::uint8_t, 4> burst{};
    sim.read_registers(0x0B, burst);  // IdB, IdC, then wraps to 0x00 (CRA), 0x01 (CRB)
    EXPECT_EQ(burst, (std::array<std::uint8_t, 4>{'4', '3', 0x18, 0x20}));
    EXPECT_EQ(reg(0x0D), 0);
    EXPECT_EQ(reg(0x40), 0);
    sim.write_register(0x0A, 0x99);  // read-only: ignored
    EXPECT_EQ(reg(0x0A), 'H');
}

TEST_F(SimTest, BurstAfterYLsbReturnsToXMsb) {
    sim.write_register(0x02, 0x00);  // continuous, 15 Hz default
    now += 200ms;
    std::array<std::uint8_t, 8> burst{};
    sim.read_registers(0x03, burst);
    EXPECT_EQ(burst[6], burst[0]);
    EXPECT_EQ(burst[7], burst[1]);
}

TEST_F(SimTest, ContinuousModeDeliversTheFirstSetAfterTwoPeriodsThenOneEveryPeriod) {
    sim.write_register(0x00, 0x18);  // 1 sample, 75 Hz
    sim.write_register(0x02, 0x00);
    now += 26ms;
    EXPECT_EQ(reg(0x09) & 1, 0);
    now += 1ms;  // 2/75 Hz = 26.7 ms
    EXPECT_EQ(reg(0x09) & 1, 1);
    data_xyz();
    EXPECT_EQ(reg(0x09) & 1, 0) << "RDY clears once all six bytes were read";
    now += 12ms;  // the next set lands at 26.7 + 13.3 = 40 ms
    EXPECT_EQ(reg(0x09) & 1, 0);
    now += 2ms;
    EXPECT_EQ(reg(0x09) & 1, 1);
}

TEST_F(SimTest, SingleModeMeasuresOnceThenIdles) {
    sim.write_register(0x02, 0x01);
    now += 5ms;
    EXPECT_EQ(reg(0x09) & 1, 0);
    now += 1ms;
    EXPECT_EQ(reg(0x09), 0x01);
    const long made = sim.measurements();
    EXPECT_EQ(sim.peek(0x02), 0x03) << "idle after the single measurement";
    now += 1s;
    data_xyz();
    EXPECT_EQ(sim.measurements(), made);
    sim.write_register(0x02, 0x02);  // idle
    now += 1s;
    EXPECT_EQ(reg(0x09) & 1, 0);
}

TEST_F(SimTest, APartialDataReadLocksTheRegistersUntilAllSixAreRead) {
    sim.set_motion([](double s) { return level_orientation(90.0 * s); });  // field keeps changing
    sim.write_register(0x02, 0x00);
    now += 200ms;
    std::array<std::uint8_t, 2> x{};
    sim.read_registers(0x03, x);
    EXPECT_EQ(reg(0x09) & 0x02, 0x02) << "LOCK";
    now += 500ms;  // several data sets come and go while locked
    std::array<std::uint8_t, 2> x_again{};
    sim.read_registers(0x03, x_again);
    EXPECT_EQ(x, x_again);
    std::array<std::uint8_t, 4> rest{};
    sim.read_registers(0x05, rest);
    EXPECT_EQ(reg(0x09) & 0x02, 0) << "all six read: unlocked";
    reg(0x02);  // reading the mode register locks too
    EXPECT_EQ(reg(0x09) & 0x02, 0x02);
    sim.write_register(0x02, 0x00);
    EXPECT_EQ(reg(0x09) & 0x02, 0);
}

TEST_F(SimTest, CountsFollowTheGainAndTheFirstSetAfterAGainChangeUsesTheOldGain) {
    sim.set_orientation(level_orientation(0));  // x north: x counts = horizontal * gain
    const double horizontal_ut = (WorldField{50, 65}).horizontal_ut();
    sim.write_register(0x00, 0x18);
    sim.write_register(0x02, 0x00);
    now += 30ms;
    EXPECT_NEAR(data_xyz()[0], horizontal_ut * 1090 / 100, 1.0);
    sim.write_register(0x01, 0x60);  // GN 3: 660 LSB/G
    now += 27ms;                       // first set after the change
    EXPECT_NEAR(data_xyz()[0], horizontal_ut * 1090 / 100, 1.0);
    now += 14ms;
    EXPECT_NEAR(data_xyz()[0], horizontal_ut * 660 / 100, 1.0);
}

class StrongFieldSim : public SimTest {
protected:
    StrongFieldSim() : SimTest({}, WorldField{200.0, 0.0}) {}  // 2 G horizontal
};

TEST_F(StrongFieldSim, AnOverRangedAxisReadsMinus4096) {
    sim.set_orientation(level_orientation(0));
    sim.write_register(0x01, 0x00);  // 1370 LSB/G: 2740 counts on X
    sim.write_register(0x02, 0x00);
    now += 300ms;
    data_xyz();  // the first set used the power-on gain (1090: 2180 counts, also over range)
    now += 100ms;
    const auto xyz = data_xyz();
    EXPECT_EQ(xyz[0], -4096);
    EXPECT_NEAR(xyz[1], 0, 2);
    sim.write_register(0x01, 0xE0);  // 230 LSB/G: 460 counts
    now += 300ms;
    EXPECT_NEAR(data_xyz()[0], 460, 2);
}

TEST_F(SimTest, BiasModesReadTheStrapFieldOnly) {
    sim.write_register(0x00, 0x71);
    sim.write_register(0x01, 0xA0);
    sim.write_register(0x02, 0x00);
    now += 300ms;
    data_xyz();
    now += 70ms;
    auto xyz = data_xyz();
    EXPECT_NEAR(xyz[0], 452, 4);
    EXPECT_NEAR(xyz[1], 452, 4);
    EXPECT_NEAR(xyz[2], 421, 4);
    sim.write_register(0x00, 0x72);
    now += 300ms;
    xyz = data_xyz();
    EXPECT_NEAR(xyz[0], -452, 4);
    EXPECT_NEAR(xyz[2], -421, 4);
}

TEST_F(SimTest, InjectedFaultsUnplugAndAWrongId) {
    sim.fail_next(2, EIO);
    for (int i = 0; i < 2; ++i) {
        try {
            reg(0x0A);
            FAIL() << "no injected fault";
        } catch (const i2c::BusError& error) {
            EXPECT_EQ(error.error_number(), EIO);
            EXPECT_THAT(error.what(), HasSubstr("reading 1 registers from 0x0a failed: Input/output error (errno 5)"));
        }
    }
    EXPECT_EQ(reg(0x0A), 'H');
    sim.unplug();
    EXPECT_FALSE(sim.plugged());
    for (int i = 0; i < 3; ++i) {
        try {
            sim.write_register(0x02, 0x00);
            FAIL();
        } catch (const i2c::BusError& error) {
            EXPECT_EQ(error.error_number(), ENXIO);
        }
    }
    sim.replug();
    EXPECT_EQ(reg(0x02), 0x01) << "power-on defaults after a replug";
    sim.set_id(SimHmc5883l::kQmcId);
    EXPECT_FALSE(Hmc5883l::probe(sim).has_value());
    EXPECT_THAT(Hmc5883l::probe_error(sim), HasSubstr("read 00 01 01"));
}

// --- the real driver on the simulator ------------------------------------------------------

TEST_F(SimTest, TheDriverReadsTheHeadingOfALevelBody) {
    Hmc5883l chip = driver();
    chip.configure({});
    for (double heading : {0.0, 37.0, 90.0, 181.0, 270.0, 333.0}) {
        sim.set_orientation(level_orientation(heading));
        const auto reading = chip.read();
        ASSERT_FALSE(reading.saturated);
        const auto measured = heading_degrees(reading.counts.x(), reading.counts.y());
        ASSERT_TRUE(measured.has_value());
        const double truth = sim.truth().heading_deg;
        EXPECT_NEAR(truth, heading, 1e-9);
        const double error = std::remainder(*measured - truth, 360.0);
        EXPECT_NEAR(error, 0.0, 0.5) << "at heading " << heading;
        const Eigen::Vector3d expected = sim.truth().body_field_ut * 1090 / 100;
        EXPECT_NEAR((reading.counts - expected).norm(), 0.0, 3.0);
    }
}

TEST_F(SimTest, TheDriverFollowsAMovingBodyOnTheSimulatedClock) {
    sim.set_motion([](double seconds) { return level_orientation(10.0 * seconds); });
    Hmc5883l chip = driver();
    chip.configure({});
    chip.read();
    now += 3s;
    const auto reading = chip.read();
    const double truth = sim.truth().heading_deg;
    EXPECT_NEAR(truth, 30.0, 0.5);
    EXPECT_NEAR(std::remainder(*heading_degrees(reading.counts.x(), reading.counts.y()) - truth, 360.0), 0, 1.0);
}

TEST_F(SimTest, TheDriverSelfTestPassesAndRestoresTheSettings) {
    Hmc5883l chip = driver();
    Hmc5883l::Settings settings;
    settings.gain = Hmc5883l::Gain::Ga1_9;
    chip.configure(settings);
    const auto result = chip.self_test();
    EXPECT_TRUE(result.passed) << result.summary;
    EXPECT_EQ(result.gain, Hmc5883l::Gain::Ga4_7);
    EXPECT_NEAR(result.axes[0].positive, 452, 5);
    EXPECT_NEAR(result.axes[2].negative, -421, 5);
    EXPECT_EQ(sim.peek(0x00), 0x78);
    EXPECT_EQ(sim.peek(0x01), 0x40);
    EXPECT_EQ(sim.peek(0x02), 0x00);
    const auto reading = chip.read();
    EXPECT_TRUE(reading.discarded_stale);
    EXPECT_NEAR((reading.counts - sim.truth().body_field_ut * 820 / 100).norm(), 0, 3.0);
}

TEST_F(SimTest, TheDriverSeesSaturationAsSaturation) {
    Hmc5883l chip = driver();
    chip.configure({});
    chip.read();
    sim.set_forced_overflow(true);
    const auto reading = chip.read();
    EXPECT_TRUE(reading.saturated);
    EXPECT_EQ(reading.raw, (std::array<std::int16_t, 3>{-4096, -4096, -4096}));
}

TEST_F(SimTest, TheDriverDropsTheOldGainsDataSetAfterAGainChange) {
    sim.set_orientation(level_orientation(0));
    Hmc5883l chip = driver();
    chip.configure({});
    const double x1090 = chip.read().counts.x();
    Hmc5883l::Settings lower;
    lower.gain = Hmc5883l::Gain::Ga4_0;  // 440 LSB/G
    chip.configure(lower);
    const auto reading = chip.read();
    EXPECT_TRUE(reading.discarded_stale);
    EXPECT_NEAR(reading.counts.x() / x1090, 440.0 / 1090.0, 0.01);
}

class DistortedSim : public SimTest {
protected:
    DistortedSim() : SimTest(errors()) {}
    static SensorErrors errors() {
        SensorErrors e;
        e.distortion = Eigen::Vector3d(1.1, 0.9, 1.0).asDiagonal();
        e.noise_counts = 1.0;
        return e;
    }
};

TEST_F(DistortedSim, SelfTestSeesTheElementGainsAndTheTruthIsBeforeDistortion) {
    Hmc5883l chip = driver();
    chip.configure({});
    const auto result = chip.self_test();
    EXPECT_NEAR(result.axes[0].positive, 452 * 1.1, 5);
    EXPECT_NEAR(result.axes[1].positive, 452 * 0.9, 5);
    sim.set_orientation(level_orientation(45));
    const auto reading = chip.read();
    const Eigen::Vector3d truth = sim.truth().body_field_ut;
    EXPECT_NEAR(reading.counts.x(), truth.x() * 1.1 * 10.9, 4);
    EXPECT_NEAR(reading.counts.y(), truth.y() * 0.9 * 10.9, 4);
}

}  // namespace
}  // namespace magcald::sim
