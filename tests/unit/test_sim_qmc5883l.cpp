// The simulated QMC5883L at register level: registers, timing, DRDY/DOR/OVL, the data lock,
// the pointer and its roll-over, soft reset, noise, temperature, faults.
#include "magcald/sim/sim_qmc5883l.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <vector>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

constexpr std::uint8_t kStatus = 0x06, kControl1 = 0x09, kControl2 = 0x0A;
constexpr std::uint8_t kDrdy = 0x01, kOvl = 0x02, kDor = 0x04;
constexpr std::uint8_t kContinuous10Hz = 0x01, kContinuous200Hz = 0x0D;

// A sim on a hand-driven clock, noiseless unless a test asks, level and facing north.
class QmcSimTest : public ::testing::Test {
protected:
    explicit QmcSimTest(WorldField field = {50.0, 65.0}, SensorErrors errors = {})
        : sim(SensorModel(field, errors, 12000.0, 42), [this] { return now; }) {
        sim.set_noise_scale(0.0);
    }

    std::uint8_t reg(std::uint8_t r) {
        std::array<std::uint8_t, 1> b{};
        sim.read_registers(r, b);
        return b[0];
    }
    template <std::size_t N>
    std::array<std::uint8_t, N> block(std::uint8_t first) {
        std::array<std::uint8_t, N> b{};
        sim.read_registers(first, b);
        return b;
    }
    static std::int16_t le(std::uint8_t lsb, std::uint8_t msb) { return static_cast<std::int16_t>((msb << 8) | lsb); }
    std::array<std::int16_t, 3> data_xyz() {  // reads 0x00..0x05, releasing the lock
        const auto b = block<6>(0x00);
        return {le(b[0], b[1]), le(b[2], b[3]), le(b[4], b[5])};
    }

    // The standard deviation of X over 400 data sets at `control1`, with the datasheet's noise.
    double measured_noise_counts(std::uint8_t control1) {
        sim.set_noise_scale(1.0);
        sim.write_register(kControl1, control1);
        std::vector<double> x;
        for (int i = 0; i < 400; ++i) {
            now += 10ms;
            x.push_back(data_xyz()[0]);
        }
        double mean = 0, variance = 0;
        for (double v : x) mean += v / static_cast<double>(x.size());
        for (double v : x) variance += (v - mean) * (v - mean) / static_cast<double>(x.size() - 1);
        return std::sqrt(variance);
    }

    std::chrono::nanoseconds now{0};
    SimQmc5883l sim;
};

TEST_F(QmcSimTest, PowerOnRegistersAndStandby) {
    const auto all = block<14>(0x00);
    const std::array<std::uint8_t, 14> expected{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x01, 0xFF};
    EXPECT_EQ(all, expected) << "zeros, standby, 0x0C = 0x01, chip ID 0xFF";
    now += 1s;
    EXPECT_EQ(reg(kStatus), 0) << "standby measures nothing";
    EXPECT_EQ(sim.measurements(), 0);
    EXPECT_EQ(reg(0x0E), 0) << "undocumented addresses read 0";
}

TEST_F(QmcSimTest, ContinuousModeLandsOneSetPerOutputPeriod) {
    sim.write_register(kControl1, kContinuous10Hz);
    now += 99ms;
    EXPECT_EQ(reg(kStatus) & kDrdy, 0);
    now += 1ms;
    EXPECT_EQ(reg(kStatus), kDrdy);
    data_xyz();
    sim.write_register(kControl1, kContinuous200Hz);  // restarts the schedule
    now += 4ms;
    EXPECT_EQ(reg(kStatus) & kDrdy, 0);
    now += 1ms;
    EXPECT_EQ(reg(kStatus) & kDrdy, kDrdy);
    sim.write_register(kControl1, 0x00);  // standby
    data_xyz();
    now += 1s;
    EXPECT_EQ(reg(kStatus) & kDrdy, 0);
    EXPECT_EQ(sim.measurements(), 2);
}

TEST_F(QmcSimTest, ReadingAnyOneDataByteClearsDrdy) {
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    EXPECT_EQ(reg(kStatus) & kDrdy, kDrdy);
    EXPECT_EQ(reg(kStatus) & kDrdy, kDrdy) << "reading the status alone leaves DRDY set";
    reg(0x05);  // Z MSB only
    EXPECT_EQ(reg(kStatus) & kDrdy, 0);
}

TEST_F(QmcSimTest, TheStatusByteAfterTheDataShowsDrdyAlreadyCleared) {
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    const auto b = block<7>(0x00);
    EXPECT_EQ(b[6] & kDrdy, 0) << "reading 0x00 cleared DRDY before the status byte went out";
}

TEST_F(QmcSimTest, APartialReadLocksTheDataUntilZMsbAndLosesTheSetsMeanwhile) {
    sim.set_motion([](double s) { return level_orientation(90.0 * s); });  // the field keeps turning
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    const auto x = block<2>(0x00);
    now += 100ms;  // twenty sets come while locked
    EXPECT_EQ(block<2>(0x00), x) << "frozen";
    EXPECT_EQ(reg(kStatus), kDor) << "the sets were lost: DOR; none ready";
    EXPECT_EQ(reg(kStatus), 0) << "reading the status cleared DOR";
    reg(0x05);  // releases the lock
    now += 5ms;
    EXPECT_EQ(reg(kStatus), kDrdy);
    EXPECT_NE(block<2>(0x00), x) << "a new set landed";
}

TEST_F(QmcSimTest, DorWhenASetIsOverwrittenUnreadAndItShowsInTheBlockRead) {
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    EXPECT_EQ(reg(kStatus), kDrdy);
    now += 5ms;  // the second set overwrites the unread first
    const auto b = block<7>(0x00);
    EXPECT_EQ(b[6], kDor);
    EXPECT_EQ(reg(kStatus), 0) << "the block's status byte cleared DOR";
    now += 15ms;  // three sets at once, nothing read in between
    EXPECT_EQ(reg(kStatus), kDrdy | kDor);
}

TEST_F(QmcSimTest, DataAreLittleEndianXYZAtTwelveThousandLsbPerGauss) {
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    const Eigen::Vector3d expected = sim.truth().body_field_ut * 120.0;  // 12000 LSB/G = 120 LSB/uT
    const auto xyz = data_xyz();
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(xyz[static_cast<std::size_t>(i)], expected[i], 0.5) << "axis " << i;
    EXPECT_GT(xyz[0], 2000);
    EXPECT_LT(xyz[2], -5000) << "the field dips down: negative z";
}

TEST_F(QmcSimTest, TheEightGaussRangeGivesThreeThousandLsbPerGauss) {
    sim.set_orientation(level_orientation(30));
    sim.write_register(kControl1, 0x1D);  // the datasheet's example: OSR 512, 8 G, 200 Hz, continuous
    now += 5ms;
    const Eigen::Vector3d expected = sim.truth().body_field_ut * 30.0;
    const auto xyz = data_xyz();
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(xyz[static_cast<std::size_t>(i)], expected[i], 0.5) << "axis " << i;
}

TEST_F(QmcSimTest, ThePointerAutoIncrementsAndRollsOverOnlyWithRolPnt) {
    sim.write_register(kControl1, kContinuous200Hz);
    sim.write_register(0x0B, 0x01);
    now += 5ms;
    const auto nine = block<9>(0x00);  // data, status, temperature
    EXPECT_EQ(le(nine[7], nine[8]), 2500) << "25 degC";
    now += 5ms;
    EXPECT_EQ(block<3>(0x0B), (std::array<std::uint8_t, 3>{0x01, 0x01, 0xFF}));

    sim.write_register(kControl2, 0x40);  // ROL_PNT
    EXPECT_EQ(reg(kControl2), 0x40);
    const auto fourteen = block<14>(0x00);
    for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(fourteen[i + 7], fourteen[i]) << "0x06 rolled over to 0x00";
    now += 5ms;
    // From 0x06: the status with DRDY intact, then X Y Z, in one transaction.
    const auto status_first = block<7>(kStatus);
    EXPECT_EQ(status_first[0] & kDrdy, kDrdy);
    EXPECT_EQ(reg(kStatus) & kDrdy, 0) << "the wrapped-to data bytes cleared DRDY";
    EXPECT_EQ(block<3>(0x07)[2], kContinuous200Hz) << "a read from 0x07 does not roll over";
}

TEST_F(QmcSimTest, SoftResetRestoresDefaultsAfterThePowerOnWindow) {
    sim.write_register(kControl1, kContinuous200Hz);
    sim.write_register(kControl2, 0x41);
    sim.write_register(0x0B, 0x01);
    now += 5ms;
    sim.write_register(kControl2, 0x80);
    try {
        reg(kControl1);
        FAIL() << "answered during the power-on reset";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("350 us"));
    }
    now += 350us;
    EXPECT_EQ(block<14>(0x00), (std::array<std::uint8_t, 14>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x01, 0xFF}))
        << "standby, SOFT_RST self-cleared, ROL_PNT / INT_ENB / period back to 0";
    now += 1s;
    EXPECT_EQ(reg(kStatus), 0);
}

TEST_F(QmcSimTest, ReadOnlyRegistersAndBlankBitsIgnoreWrites) {
    for (std::uint8_t r : {0x00, 0x06, 0x07, 0x0C, 0x0D, 0x20}) sim.write_register(r, 0x5A);
    EXPECT_EQ(block<14>(0x00), (std::array<std::uint8_t, 14>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x01, 0xFF}));
    sim.write_register(kControl2, 0x3F);
    EXPECT_EQ(reg(kControl2), 0x01) << "bits 5:1 are read-only blanks";
    sim.write_register(kControl1, 0xFF);
    EXPECT_EQ(reg(kControl1), 0xFF) << "stored as written";
    now += 1s;
    EXPECT_EQ(reg(kStatus), 0) << "a reserved MODE code measures nothing";
}

class QmcStrongFieldSim : public QmcSimTest {
protected:
    QmcStrongFieldSim() : QmcSimTest(WorldField{300.0, 0.0}) {}  // 3 G horizontal: beyond the 2 G rails
};

TEST_F(QmcStrongFieldSim, AnAxisBeyondInt16SaturatesAndSetsOvlUntilTheNextInRangeSet) {
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    const auto b = block<7>(0x00);
    EXPECT_EQ(le(b[0], b[1]), 32767) << "36000 counts clip at the rail";
    EXPECT_NEAR(le(b[2], b[3]), 0, 1);
    EXPECT_EQ(b[6] & kOvl, kOvl);
    sim.set_orientation(level_orientation(180));
    now += 5ms;
    EXPECT_EQ(data_xyz()[0], -32768);
    sim.write_register(kControl1, 0x1D);  // 8 G: 9000 counts
    EXPECT_EQ(reg(kStatus) & kOvl, kOvl) << "OVL belongs to the data set still held";
    now += 5ms;
    const auto b8 = block<7>(0x00);
    EXPECT_NEAR(le(b8[0], b8[1]), -9000, 1);
    EXPECT_EQ(b8[6] & kOvl, 0);
}

TEST_F(QmcSimTest, ForcedOverflowRailsEveryAxisTowardItsFieldsSign) {
    sim.set_forced_overflow(true);
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    EXPECT_EQ(reg(kStatus) & kOvl, kOvl);
    EXPECT_EQ(data_xyz(), (std::array<std::int16_t, 3>{32767, 32767, -32768}));
    sim.set_forced_overflow(false);
    now += 5ms;
    EXPECT_EQ(reg(kStatus) & kOvl, 0);
}

// The datasheet's 2 mG (OSR 512, 2 G); sqrt(512/OSR) for the others; the same gauss at 8 G.
TEST_F(QmcSimTest, NoiseFollowsTheDatasheetPerOversamplingAndRange) {
    EXPECT_DOUBLE_EQ(SimQmc5883l::noise_gauss(0), 0.002);
    EXPECT_NEAR(SimQmc5883l::noise_gauss(3), 0.002 * std::sqrt(8.0), 1e-12);
    EXPECT_NEAR(measured_noise_counts(0x09), 24.0, 24.0 * 0.12) << "OSR 512, 2 G, 100 Hz";
    EXPECT_NEAR(measured_noise_counts(0xC9), 67.9, 67.9 * 0.12) << "OSR 64, 2 G";
    EXPECT_NEAR(measured_noise_counts(0x19), 6.0, 6.0 * 0.12) << "OSR 512, 8 G";
}

TEST_F(QmcSimTest, TemperatureIsAHundredLsbPerDegreePlusAnOffset) {
    sim.write_register(kControl1, kContinuous200Hz);
    now += 5ms;
    auto temperature = [&] {
        const auto t = block<2>(0x07);
        return le(t[0], t[1]);
    };
    EXPECT_EQ(temperature(), 2500);
    sim.set_temperature_c(31.5);
    sim.set_temperature_offset_counts(-700);
    EXPECT_EQ(temperature(), 2500) << "updated with the next data set";
    now += 5ms;
    EXPECT_EQ(temperature(), 3150 - 700);
}

TEST_F(QmcSimTest, InjectedFaultsUnplugReplugAndTheHook) {
    int hooks = 0;
    sim.set_before_transaction([&] { ++hooks; });
    sim.fail_next(2, EIO);
    for (int i = 0; i < 2; ++i) {
        try {
            reg(0x0D);
            FAIL() << "no injected fault";
        } catch (const i2c::BusError& error) {
            EXPECT_EQ(error.error_number(), EIO);
            EXPECT_THAT(error.what(), HasSubstr("reading 1 registers from 0x0d failed: Input/output error (errno 5)"));
        }
    }
    EXPECT_EQ(reg(0x0D), 0xFF);
    EXPECT_EQ(hooks, 3);
    sim.write_register(kControl1, kContinuous200Hz);
    sim.unplug();
    EXPECT_FALSE(sim.plugged());
    EXPECT_THROW(sim.write_register(kControl1, 0x00), i2c::BusError);
    now += 1s;
    sim.replug();
    EXPECT_THROW(reg(kControl1), i2c::BusError) << "NACKs during the power-on reset";
    now += 350us;
    EXPECT_EQ(reg(kControl1), 0x00) << "power-on defaults: standby";
    EXPECT_EQ(reg(kStatus), 0);
}

TEST_F(QmcSimTest, TheSameSeedAndClockGiveTheSameBytes) {
    SimQmc5883l twin(SensorModel({50.0, 65.0}, {}, 12000.0, 42), [this] { return now; });
    sim.set_noise_scale(1.0);
    for (auto* chip : {&sim, &twin}) chip->write_register(kControl1, kContinuous200Hz);
    for (int i = 0; i < 5; ++i) {
        now += 7ms;
        std::array<std::uint8_t, 9> a{}, b{};
        sim.read_registers(0x00, a);
        twin.read_registers(0x00, b);
        EXPECT_EQ(a, b);
    }
}

}  // namespace
}  // namespace magcald::sim
