// The simulated ADXL345 at register level, with raw reads and writes (no driver): reset values,
// standby, the data rate, DATA_READY, the formats and their rails, offsets, self-test, noise,
// faults.
#include "magcald/sim/sim_adxl345.hpp"

#include "magcald/sim/sensor_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <vector>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

// The data sheet's register addresses (Table 19), the test's own copy.
constexpr std::uint8_t kAdxlDevId = 0x00, kAdxlOfsX = 0x1E, kAdxlOfsZ = 0x20, kAdxlBwRate = 0x2C,
                       kAdxlPowerCtl = 0x2D, kAdxlIntSource = 0x30, kAdxlDataFormat = 0x31, kAdxlDataX0 = 0x32;
constexpr std::uint8_t kAdxlMeasure = 0x08, kAdxlDataReady = 0x80;

// A perfect, noiseless ADXL345 on a hand-driven clock, level and facing north.
class SimAdxl345Test : public ::testing::Test {
protected:
    explicit SimAdxl345Test(AccelErrors errors = {}) : adxl(AccelSensorModel(errors, 4), [this] { return now; }) {
        adxl.set_noise_scale(0.0);
    }

    std::uint8_t reg(std::uint8_t r) {
        std::array<std::uint8_t, 1> b{};
        adxl.read_registers(r, b);
        return b[0];
    }
    static std::int16_t adxl_le(std::uint8_t lsb, std::uint8_t msb) {
        return static_cast<std::int16_t>((msb << 8) | lsb);
    }
    std::array<std::int16_t, 3> data() {
        std::array<std::uint8_t, 6> b{};
        adxl.read_registers(kAdxlDataX0, b);
        return {adxl_le(b[0], b[1]), adxl_le(b[2], b[3]), adxl_le(b[4], b[5])};
    }
    // Measuring at 100 Hz in `format`, the next sample landed.
    std::array<std::int16_t, 3> measured(std::uint8_t format) {
        adxl.write_register(kAdxlDataFormat, format);
        adxl.write_register(kAdxlPowerCtl, kAdxlMeasure);
        now += 10ms;
        return data();
    }

    std::chrono::nanoseconds now{0};
    SimAdxl345 adxl;
};

TEST_F(SimAdxl345Test, PowersUpInStandbyWithTheDataSheetsResetValues) {
    EXPECT_EQ(reg(kAdxlDevId), 0xE5);
    EXPECT_EQ(reg(kAdxlBwRate), 0x0A) << "100 Hz";
    EXPECT_EQ(reg(kAdxlPowerCtl), 0x00) << "standby";
    EXPECT_EQ(reg(kAdxlDataFormat), 0x00) << "10-bit, +-2 g";
    EXPECT_EQ(reg(kAdxlIntSource), 0x02) << "WATERMARK only: no data ready";
    now += 1s;
    EXPECT_EQ(data(), (std::array<std::int16_t, 3>{0, 0, 0})) << "standby measures nothing";
    EXPECT_EQ(adxl.samples(), 0);
    adxl.write_register(kAdxlDevId, 0x12);
    EXPECT_EQ(reg(kAdxlDevId), 0xE5) << "read-only";
}

TEST_F(SimAdxl345Test, MeasureModeSamplesAtTheDataRateAndDataReadyFollowsTheReads) {
    adxl.write_register(kAdxlPowerCtl, kAdxlMeasure);
    EXPECT_EQ(adxl.sample_period(), 10ms);
    now += 9ms;
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, 0);
    now += 1ms;
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, kAdxlDataReady);
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, kAdxlDataReady) << "reading INT_SOURCE alone leaves it set";
    std::array<std::uint8_t, 8> burst{};
    adxl.read_registers(kAdxlIntSource, burst);  // INT_SOURCE, DATA_FORMAT, then the data
    EXPECT_EQ(burst[0] & kAdxlDataReady, kAdxlDataReady);
    EXPECT_EQ(adxl_le(burst[6], burst[7]), 256) << "level: +1 g on z at 256 LSB/g";
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, 0) << "cleared by reading the data";
    now += 5ms;
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, 0) << "no new sample yet";
    now += 5ms;
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, kAdxlDataReady);
    reg(0x37);  // one data byte is a data read too
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, 0);

    adxl.write_register(kAdxlPowerCtl, 0x00);  // standby: the data stay
    adxl.set_orientation(face_orientation(2, -1, 0));
    now += 1s;
    EXPECT_EQ(data()[2], 256);
    EXPECT_EQ(reg(kAdxlIntSource) & kAdxlDataReady, 0);
}

TEST_F(SimAdxl345Test, TheRateCodeSetsTheDataRate) {
    adxl.write_register(kAdxlBwRate, 0x0F);
    EXPECT_EQ(adxl.sample_period(), 312500ns) << "3200 Hz";
    adxl.write_register(kAdxlBwRate, 0x06);
    EXPECT_EQ(adxl.sample_period(), 160ms) << "6.25 Hz";
}

TEST_F(SimAdxl345Test, TheDataAreLittleEndian) {
    adxl.set_orientation(face_orientation(2, -1, 0));  // z = -1 g = -256 = 0xFF00
    measured(0x00);
    std::array<std::uint8_t, 6> b{};
    adxl.read_registers(kAdxlDataX0, b);
    EXPECT_EQ(b[4], 0x00);
    EXPECT_EQ(b[5], 0xFF);
}

TEST_F(SimAdxl345Test, TenBitRangesScaleAndFullResolutionKeeps256LsbPerG) {
    adxl.set_orientation(euler_orientation(0, 30, 0));  // nose up 30: x = +0.5 g
    const std::array<int, 4> ten_bit{128, 64, 32, 16};
    for (std::uint8_t range = 0; range < 4; ++range) {
        EXPECT_EQ(measured(range)[0], ten_bit[range]) << "10-bit, range " << int(range);
        EXPECT_EQ(measured(static_cast<std::uint8_t>(0x08 | range))[0], 128) << "full resolution, range " << int(range);
    }
    adxl.set_orientation(euler_orientation(30, 0, 0));  // right side down 30: y = +0.5 g
    EXPECT_EQ(measured(0x08)[1], 128);
}

TEST_F(SimAdxl345Test, ValuesClipAtTheRailsOfTheirWidth) {
    adxl.set_acceleration([](double) { return Eigen::Vector3d(3.0, -3.0, 0); });
    auto d = measured(0x00);  // 10-bit +-2 g
    EXPECT_EQ(d[0], 511);
    EXPECT_EQ(d[1], -512);
    adxl.set_acceleration([](double) { return Eigen::Vector3d(5.0, -5.0, 0); });
    d = measured(0x09);  // full resolution +-4 g: 11 bits
    EXPECT_EQ(d[0], 1023);
    EXPECT_EQ(d[1], -1024);
    d = measured(0x0B);  // full resolution +-16 g: 13 bits, 5 g inside
    EXPECT_EQ(d[0], 5 * 256);
    EXPECT_EQ(d[1], -5 * 256);
}

TEST_F(SimAdxl345Test, JustifyLeftAlignsTheValue) {
    EXPECT_EQ(measured(0x04)[2], 256 * 64) << "10 bits at the top of 16";
    EXPECT_EQ(measured(0x0B | 0x04)[2], 256 * 8) << "13 bits at the top of 16";
}

TEST_F(SimAdxl345Test, OffsetRegistersAddAt15Point6MgPerLsb) {
    adxl.write_register(kAdxlOfsX, 10);    // +0.156 g
    adxl.write_register(kAdxlOfsZ, 0xF0);  // -16: -0.2496 g
    const auto d = measured(0x08);
    EXPECT_EQ(d[0], std::lround(0.156 * 256));
    EXPECT_EQ(d[2], std::lround((1 - 0.2496) * 256));
    EXPECT_EQ(reg(kAdxlOfsZ), 0xF0);
}

TEST_F(SimAdxl345Test, SelfTestDeflectsWithinTheDataSheetsLimits) {
    adxl.set_orientation(euler_orientation(15, -25, 40));
    const auto off = measured(0x0B);  // +-16 g full resolution, as the data sheet tests
    const auto on = measured(0x8B);
    const int x = on[0] - off[0], y = on[1] - off[1], z = on[2] - off[2];
    EXPECT_GE(x, 50);  // Table 15, LSB at 256 LSB/g
    EXPECT_LE(x, 540);
    EXPECT_GE(y, -540);
    EXPECT_LE(y, -50);
    EXPECT_GE(z, 75);
    EXPECT_LE(z, 875);
}

class SimAdxl345NoiseTest : public SimAdxl345Test {
protected:
    static AccelErrors adxl_test_noisy() {
        AccelErrors errors;
        errors.noise_g = 0.0033;
        return errors;
    }
    SimAdxl345NoiseTest() : SimAdxl345Test(adxl_test_noisy()) { adxl.set_noise_scale(1.0); }
};

TEST_F(SimAdxl345NoiseTest, NoiseFollowsTheBandwidthOfTheDataRate) {
    adxl.write_register(kAdxlBwRate, 0x0F);  // 3200 Hz: a 1600 Hz bandwidth
    adxl.write_register(kAdxlDataFormat, 0x08);
    adxl.write_register(kAdxlPowerCtl, kAdxlMeasure);
    std::vector<double> x;
    for (int i = 0; i < 400; ++i) {
        now += 1ms;
        x.push_back(data()[0] / 256.0);
    }
    double mean = 0, variance = 0;
    for (double v : x) mean += v / static_cast<double>(x.size());
    for (double v : x) variance += (v - mean) * (v - mean) / static_cast<double>(x.size() - 1);
    const double expected = 0.0033 * std::sqrt(1600.0 / 44.0);  // plus a count's rounding, small
    EXPECT_NEAR(std::sqrt(variance), expected, expected * 0.12);
}

TEST_F(SimAdxl345Test, FaultsUnplugAndReplug) {
    adxl.fail_next(2, ETIMEDOUT);
    EXPECT_THROW(reg(kAdxlDevId), i2c::BusError);
    try {
        adxl.write_register(kAdxlPowerCtl, kAdxlMeasure);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), ETIMEDOUT);
        EXPECT_THAT(error.what(), HasSubstr("writing 0x08 to register 0x2d failed"));
    }
    EXPECT_EQ(reg(kAdxlPowerCtl), 0) << "the failed write did not land";
    measured(0x0B);
    adxl.unplug(EREMOTEIO);
    try {
        data();
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
    }
    adxl.replug();
    EXPECT_EQ(reg(kAdxlPowerCtl), 0x00) << "a power cycle: standby";
    EXPECT_EQ(reg(kAdxlDataFormat), 0x00);
    EXPECT_EQ(data(), (std::array<std::int16_t, 3>{0, 0, 0}));
}

}  // namespace
}  // namespace magcald::sim
