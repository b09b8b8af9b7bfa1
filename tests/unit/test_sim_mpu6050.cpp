// The simulated MPU6050 at register level, with raw reads and writes (no driver): reset values,
// sleep, the sample schedule, range scaling and saturation, gravity and the gyro's signs against
// known geometry, self-test against the register map's formula, DEVICE_RESET, the bypass, faults.
#include "magcald/sim/sim_mpu6050.hpp"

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

// The register map's addresses (S7), the test's own copy.
constexpr std::uint8_t kMpuSmplrtDiv = 0x19, kMpuConfig = 0x1A, kMpuGyroConfig = 0x1B, kMpuAccelConfig = 0x1C,
                       kMpuIntPinCfg = 0x37, kMpuIntStatus = 0x3A, kMpuAccelXoutH = 0x3B, kMpuTempOutH = 0x41,
                       kMpuGyroXoutH = 0x43, kMpuUserCtrl = 0x6A, kMpuPwrMgmt1 = 0x6B, kMpuWhoAmI = 0x75;

// A perfect, noiseless MPU6050 on a hand-driven clock, level and facing north.
class SimMpu6050Test : public ::testing::Test {
protected:
    explicit SimMpu6050Test(AccelErrors errors = {}) : mpu(AccelSensorModel(errors, 3), [this] { return now; }) {
        mpu.set_noise_scale(0.0);
    }

    std::uint8_t reg(std::uint8_t r) {
        std::array<std::uint8_t, 1> b{};
        mpu.read_registers(r, b);
        return b[0];
    }
    static std::int16_t mpu_be(std::uint8_t msb, std::uint8_t lsb) {
        return static_cast<std::int16_t>((msb << 8) | lsb);
    }
    // Three big-endian words from `first` in one burst.
    std::array<std::int16_t, 3> triple(std::uint8_t first) {
        std::array<std::uint8_t, 6> b{};
        mpu.read_registers(first, b);
        return {mpu_be(b[0], b[1]), mpu_be(b[2], b[3]), mpu_be(b[4], b[5])};
    }
    std::array<std::int16_t, 3> accel() { return triple(kMpuAccelXoutH); }
    std::array<std::int16_t, 3> gyro() { return triple(kMpuGyroXoutH); }
    // Awake on the gyro's clock, 1 kHz (DLPF_CFG 3: 44 Hz), the next sample landed.
    void wake_at_1khz() {
        mpu.write_register(kMpuPwrMgmt1, 0x01);
        mpu.write_register(kMpuConfig, 0x03);
        mpu.write_register(kMpuSmplrtDiv, 0x00);
        now += 1ms;
    }

    std::chrono::nanoseconds now{0};
    SimMpu6050 mpu;
};

TEST_F(SimMpu6050Test, PowersUpAsleepWithTheRegisterMapsResetValues) {
    EXPECT_EQ(reg(kMpuWhoAmI), 0x68);
    EXPECT_EQ(reg(kMpuPwrMgmt1), 0x40) << "SLEEP";
    for (std::uint8_t r : {kMpuSmplrtDiv, kMpuConfig, kMpuGyroConfig, kMpuAccelConfig, kMpuIntPinCfg, kMpuUserCtrl})
        EXPECT_EQ(reg(r), 0) << "register " << int(r);
    EXPECT_TRUE(mpu.asleep());
    EXPECT_FALSE(mpu.bypass_open());
    now += 1s;
    EXPECT_EQ(accel(), (std::array<std::int16_t, 3>{0, 0, 0})) << "asleep: nothing measured";
    EXPECT_EQ(mpu.samples(), 0);
    EXPECT_EQ(reg(kMpuIntStatus), 0);
}

TEST_F(SimMpu6050Test, TheFamilysWhoAmIValues) {
    mpu.select_variant(AccelModel::Mpu6500);
    EXPECT_EQ(reg(kMpuWhoAmI), 0x70);
    EXPECT_EQ(mpu.chip(), AccelModel::Mpu6500);
    mpu.select_variant(AccelModel::Mpu9250);
    EXPECT_EQ(reg(kMpuWhoAmI), 0x71);
    mpu.write_register(kMpuWhoAmI, 0x12);
    EXPECT_EQ(reg(kMpuWhoAmI), 0x71) << "read-only";
    EXPECT_THROW(mpu.select_variant(AccelModel::Adxl345), ParseError);
}

TEST_F(SimMpu6050Test, AwakeItSamplesAtTheLatestSamplePeriodBoundary) {
    mpu.write_register(kMpuPwrMgmt1, 0x01);
    mpu.write_register(kMpuConfig, 0x03);      // DLPF 44 Hz: the gyro's rate is 1 kHz
    mpu.write_register(kMpuSmplrtDiv, 9);      // 1 kHz / 10 = 100 Hz
    EXPECT_EQ(mpu.sample_period(), 10ms);
    now += 9ms;
    EXPECT_EQ(accel()[2], 0) << "the first sample lands one period after the schedule starts";
    EXPECT_EQ(reg(kMpuIntStatus), 0);
    now += 1ms;
    EXPECT_EQ(accel(), (std::array<std::int16_t, 3>{0, 0, 16384})) << "level at +-2 g: +1 g on z";
    EXPECT_EQ(reg(kMpuIntStatus), 0x01) << "DATA_RDY_INT";
    EXPECT_EQ(reg(kMpuIntStatus), 0x00) << "cleared by reading INT_STATUS";
    now += 55ms;  // five more boundaries
    EXPECT_EQ(reg(kMpuIntStatus), 0x01);
    EXPECT_EQ(mpu.samples(), 6);

    // DLPF_CFG 0: the gyro runs at 8 kHz, so the sample rate is 8 kHz / (1 + div).
    mpu.write_register(kMpuConfig, 0x00);
    mpu.write_register(kMpuSmplrtDiv, 7);
    EXPECT_EQ(mpu.sample_period(), 1ms);
}

TEST_F(SimMpu6050Test, AsleepTheDataRegistersHoldTheirLastValue) {
    wake_at_1khz();
    EXPECT_EQ(accel()[2], 16384);
    mpu.write_register(kMpuPwrMgmt1, 0x41);  // back to sleep
    mpu.set_orientation(euler_orientation(0, 90, 0));  // nose straight up: x would read +1 g
    now += 1s;
    EXPECT_EQ(accel(), (std::array<std::int16_t, 3>{0, 0, 16384}));
    mpu.write_register(kMpuPwrMgmt1, 0x01);
    now += 1ms;
    const auto up = accel();
    EXPECT_EQ(up[0], 16384) << "awake again: the new pose";
    EXPECT_NEAR(up[2], 0, 1);
}

// Gravity against the tilt.md section 4 conventions (body x forward, y left, z up): the specific
// force is +1 g up, so a tilted axis reads the sine of its elevation.
TEST_F(SimMpu6050Test, GravityFollowsThePose) {
    wake_at_1khz();
    const double half = 0.5 * 16384, cos30 = std::cos(30 * M_PI / 180) * 16384;
    mpu.set_orientation(euler_orientation(0, 30, 0));  // nose up 30
    now += 1ms;
    auto a = accel();
    EXPECT_NEAR(a[0], half, 1);
    EXPECT_NEAR(a[1], 0, 1);
    EXPECT_NEAR(a[2], cos30, 1);
    mpu.set_orientation(euler_orientation(30, 0, 0));  // right side down 30
    now += 1ms;
    a = accel();
    EXPECT_NEAR(a[0], 0, 1);
    EXPECT_NEAR(a[1], half, 1);
    EXPECT_NEAR(a[2], cos30, 1);
    mpu.set_orientation(euler_orientation(0, 0, 123));  // a heading changes nothing
    now += 1ms;
    EXPECT_EQ(accel(), (std::array<std::int16_t, 3>{0, 0, 16384}));
    mpu.set_orientation(face_orientation(2, -1, 0));  // upside down
    now += 1ms;
    EXPECT_EQ(accel()[2], -16384);
}

TEST_F(SimMpu6050Test, AfsSelScalesAndTheRailsSaturate) {
    wake_at_1khz();
    mpu.set_orientation(euler_orientation(0, 30, 0));  // x = +0.5 g
    const std::array<int, 4> expected{8192, 4096, 2048, 1024};
    for (int afs = 0; afs < 4; ++afs) {
        mpu.write_register(kMpuAccelConfig, static_cast<std::uint8_t>(afs << 3));
        now += 1ms;
        EXPECT_NEAR(accel()[0], expected[static_cast<std::size_t>(afs)], 1) << "AFS_SEL " << afs;
    }
    mpu.set_orientation(Eigen::Quaterniond::Identity());
    mpu.set_acceleration([](double) { return Eigen::Vector3d(3.0, 0, 0); });  // 3 g forward
    mpu.write_register(kMpuAccelConfig, 0x00);
    now += 1ms;
    EXPECT_EQ(accel()[0], 32767) << "3 g on a +-2 g range: the top rail";
    mpu.write_register(kMpuAccelConfig, 0x08);
    now += 1ms;
    EXPECT_EQ(accel()[0], 3 * 8192) << "inside +-4 g";
    mpu.set_acceleration([](double) { return Eigen::Vector3d(-3.0, 0, 0); });
    mpu.write_register(kMpuAccelConfig, 0x00);
    now += 1ms;
    EXPECT_EQ(accel()[0], -32768) << "the bottom rail";
}

// A body turning clockwise seen from above (heading increasing) turns negatively about z up.
TEST_F(SimMpu6050Test, TheGyroReadsTheBodyFramesAngularRateWithItsSign) {
    wake_at_1khz();
    EXPECT_EQ(gyro(), (std::array<std::int16_t, 3>{0, 0, 0})) << "still";
    mpu.set_motion([](double s) { return level_orientation(90.0 * s); });  // heading +90 deg/s
    now += 1ms;
    auto w = gyro();
    EXPECT_NEAR(w[0], 0, 1);
    EXPECT_NEAR(w[1], 0, 1);
    EXPECT_NEAR(w[2], -90 * 131.0, 2);
    mpu.write_register(kMpuGyroConfig, 3 << 3);  // +-2000 deg/s: 16.4 LSB per deg/s
    now += 1ms;
    EXPECT_NEAR(gyro()[2], -90 * 16.4, 1);

    // Rolling right side down (left side up) turns positively about x forward.
    mpu.write_register(kMpuGyroConfig, 0);
    mpu.set_motion([](double s) { return euler_orientation(20.0 * s, 0, 0); });
    now += 1ms;
    w = gyro();
    EXPECT_NEAR(w[0], 20 * 131.0, 2);
    EXPECT_NEAR(w[2], 0, 1);
    // The nose rising is a negative turn about y left (a positive one takes x toward -z: nose down).
    mpu.set_motion([](double s) { return euler_orientation(0, 10.0 * s, 0); });
    now += 1ms;
    EXPECT_NEAR(gyro()[1], -10 * 131.0, 2);
}

TEST_F(SimMpu6050Test, TheTemperatureIsAbout25C) {
    wake_at_1khz();
    std::array<std::uint8_t, 2> t{};
    mpu.read_registers(kMpuTempOutH, t);
    EXPECT_NEAR(mpu_be(t[0], t[1]) / 340.0 + 36.53, 25.0, 0.01);
}

// The factory trim of the register map's section 4.1, the test's own copy.
double mpu_test_factory_trim(int code) {
    return code == 0 ? 0.0 : 4096 * 0.34 * std::pow(0.92 / 0.34, (code - 1) / 30.0);
}

TEST_F(SimMpu6050Test, SelfTestResponseMatchesTheFactoryTrimOfItsCodes) {
    std::array<std::uint8_t, 4> codes{};
    mpu.read_registers(0x0D, codes);
    // The high three bits in 7:5 of 0x0D..0x0F, the low two of X Y Z in 5:4 3:2 1:0 of 0x10.
    const std::array<int, 3> n{((codes[0] >> 5) << 2) | ((codes[3] >> 4) & 3),
                               ((codes[1] >> 5) << 2) | ((codes[3] >> 2) & 3),
                               ((codes[2] >> 5) << 2) | (codes[3] & 3)};
    for (int code : n) {
        EXPECT_GT(code, 0) << "a plausible code: FT is 0 for code 0";
        EXPECT_LT(code, 32);
    }
    wake_at_1khz();
    mpu.set_orientation(euler_orientation(10, -20, 30));  // any pose: the response is a difference
    mpu.write_register(kMpuAccelConfig, 0x10);            // +-8 g
    now += 1ms;
    const auto off = accel();
    mpu.write_register(kMpuAccelConfig, 0xF0);  // XA_ST YA_ST ZA_ST at +-8 g
    now += 1ms;
    const auto on = accel();
    for (std::size_t i = 0; i < 3; ++i) {
        const double ft = mpu_test_factory_trim(n[i]);
        EXPECT_NEAR(on[i] - off[i], ft, 1.0) << "axis " << i;
        EXPECT_GT(ft, 0.34 * 4096 - 1);
        EXPECT_LT(ft, 0.92 * 4096 + 1);
    }
}

class SimMpu6050ScaledTest : public SimMpu6050Test {
protected:
    static AccelErrors mpu_test_scaled() {
        AccelErrors errors;
        errors.scale = Eigen::Vector3d(1.03, 0.97, 1.03).asDiagonal();
        return errors;
    }
    SimMpu6050ScaledTest() : SimMpu6050Test(mpu_test_scaled()) {}
};

TEST_F(SimMpu6050ScaledTest, SelfTestOfAPartWithScaleErrorsStillPasses) {
    wake_at_1khz();
    mpu.write_register(kMpuAccelConfig, 0x10);
    now += 1ms;
    const auto off = accel();
    mpu.write_register(kMpuAccelConfig, 0xF0);
    now += 1ms;
    const auto on = accel();
    for (std::size_t i = 0; i < 3; ++i) {
        const double ft = mpu_test_factory_trim(SimMpu6050::kAccelTestCodes[i]);
        const double deviation = (on[i] - off[i] - ft) / ft;
        EXPECT_NEAR(std::abs(deviation), 0.03, 0.002) << "the response goes through the scale error";
        EXPECT_LT(std::abs(deviation), 0.14) << "the pass band";
    }
}

TEST_F(SimMpu6050Test, DeviceResetPutsEveryRegisterBackAndClosesTheBypass) {
    std::array<std::uint8_t, 4> codes{};
    mpu.read_registers(0x0D, codes);
    wake_at_1khz();
    mpu.write_register(kMpuAccelConfig, 0x18);
    mpu.write_register(kMpuIntPinCfg, 0x02);
    EXPECT_TRUE(mpu.bypass_open());
    ASSERT_NE(accel()[2], 0);
    mpu.write_register(kMpuPwrMgmt1, 0x80);
    EXPECT_EQ(reg(kMpuPwrMgmt1), 0x40) << "DEVICE_RESET clears itself; asleep";
    for (std::uint8_t r : {kMpuConfig, kMpuSmplrtDiv, kMpuAccelConfig, kMpuIntPinCfg, kMpuUserCtrl})
        EXPECT_EQ(reg(r), 0) << "register " << int(r);
    EXPECT_EQ(accel(), (std::array<std::int16_t, 3>{0, 0, 0}));
    EXPECT_FALSE(mpu.bypass_open());
    std::array<std::uint8_t, 4> after{};
    mpu.read_registers(0x0D, after);
    EXPECT_EQ(after, codes) << "factory trim survives";
}

TEST_F(SimMpu6050Test, TheBypassOpensOnlyAwakeWithBypassEnabledAndTheMasterOff) {
    mpu.write_register(kMpuIntPinCfg, 0x02);
    EXPECT_FALSE(mpu.bypass_open()) << "asleep: closed (the strict reading of an UNCONFIRMED fact)";
    mpu.write_register(kMpuPwrMgmt1, 0x01);
    EXPECT_TRUE(mpu.bypass_open());
    mpu.write_register(kMpuUserCtrl, 0x20);  // I2C_MST_EN
    EXPECT_FALSE(mpu.bypass_open());
    EXPECT_EQ(reg(kMpuUserCtrl), 0x20);
    mpu.write_register(kMpuUserCtrl, 0x07);  // the reset bits only: they clear themselves
    EXPECT_EQ(reg(kMpuUserCtrl), 0x00);
    EXPECT_TRUE(mpu.bypass_open());
    mpu.write_register(kMpuIntPinCfg, 0x00);
    EXPECT_FALSE(mpu.bypass_open());
}

TEST_F(SimMpu6050Test, ABurstReadAutoIncrementsAndSmbusShapesAgree) {
    wake_at_1khz();
    mpu.set_orientation(euler_orientation(10, 20, 0));
    now += 1ms;
    std::array<std::uint8_t, 14> burst{};
    mpu.read_registers(kMpuAccelXoutH, burst);
    for (std::size_t i = 0; i < burst.size(); ++i)
        EXPECT_EQ(burst[i], mpu.peek(static_cast<std::uint8_t>(kMpuAccelXoutH + i)));
    mpu.set_pointer(kMpuAccelXoutH);
    EXPECT_EQ(mpu.read_byte(), burst[0]);
    EXPECT_EQ(mpu.read_byte(), burst[1]) << "the pointer moved on";
}

TEST_F(SimMpu6050Test, FaultsUnplugAndReplug) {
    mpu.fail_next(1, EIO);
    try {
        reg(kMpuWhoAmI);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EIO);
        EXPECT_THAT(error.what(), HasSubstr("reading 1 registers from 0x75 failed"));
        EXPECT_THAT(error.what(), HasSubstr("injected fault"));
    }
    EXPECT_EQ(reg(kMpuWhoAmI), 0x68) << "one fault only";
    wake_at_1khz();
    mpu.write_register(kMpuIntPinCfg, 0x02);
    mpu.unplug();
    EXPECT_FALSE(mpu.plugged());
    EXPECT_FALSE(mpu.bypass_open());
    try {
        mpu.write_register(kMpuPwrMgmt1, 0x01);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), ENXIO);
    }
    mpu.replug();
    EXPECT_EQ(reg(kMpuPwrMgmt1), 0x40) << "a power cycle";
    EXPECT_EQ(reg(kMpuIntPinCfg), 0x00);
}

// The standard deviation of X (g) over 400 samples at a DLPF setting, with the model's noise.
class SimMpu6050NoiseTest : public SimMpu6050Test {
protected:
    static AccelErrors mpu_test_noisy() {
        AccelErrors errors;
        errors.noise_g = 0.0033;
        return errors;
    }
    SimMpu6050NoiseTest() : SimMpu6050Test(mpu_test_noisy()) { mpu.set_noise_scale(1.0); }

    double x_noise_g(std::uint8_t dlpf) {
        mpu.write_register(kMpuPwrMgmt1, 0x01);
        mpu.write_register(kMpuConfig, dlpf);
        std::vector<double> x;
        for (int i = 0; i < 400; ++i) {
            now += 5ms;
            x.push_back(accel()[0] / 16384.0);
        }
        double mean = 0, variance = 0;
        for (double v : x) mean += v / static_cast<double>(x.size());
        for (double v : x) variance += (v - mean) * (v - mean) / static_cast<double>(x.size() - 1);
        return std::sqrt(variance);
    }
};

TEST_F(SimMpu6050NoiseTest, NoiseScalesWithTheSquareRootOfTheBandwidth) {
    EXPECT_NEAR(x_noise_g(3), 0.0033, 0.0033 * 0.12) << "44 Hz: the model's 3.3 mg";
    EXPECT_NEAR(x_noise_g(6), 0.0033 * std::sqrt(5.0 / 44.0), 0.0011 * 0.15) << "5 Hz: tilt.md's 1.1 mg";
}

}  // namespace
}  // namespace magcald::sim
