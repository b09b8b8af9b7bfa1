// The simulated MPU6050's gyroscope and temperature: register-exact rates by FS_SEL, the rails,
// the error model (scale, cross-axis, the shared misalignment, the bias and its temperature
// drift), the noise by DLPF bandwidth and its own stream, TEMP_OUT by variant and the warm-up,
// random_gyro_errors, and the control channel's temperature command.
#include "magcald/core/error.hpp"
#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_board.hpp"
#include "magcald/sim/sim_control.hpp"
#include "magcald/sim/sim_mpu6050.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;

// The register map's addresses (S7), the test's own copy.
constexpr std::uint8_t kGyroTestConfig = 0x1A, kGyroTestGyroConfig = 0x1B, kGyroTestSmplrtDiv = 0x19,
                       kGyroTestAccelXoutH = 0x3B, kGyroTestTempOutH = 0x41, kGyroTestGyroXoutH = 0x43,
                       kGyroTestPwrMgmt1 = 0x6B;
constexpr std::array<double, 4> kGyroTestLsbPerDps{131, 65.5, 32.8, 16.4};  // product specification

// A noiseless MPU6050 on a hand-driven clock with a chosen gyro, awake at 1 kHz (DLPF_CFG 3).
class SimGyroTest : public ::testing::Test {
protected:
    explicit SimGyroTest(GyroErrors gyro = {}, AccelErrors accel = {})
        : mpu(AccelSensorModel(accel, 3, gyro), [this] { return now; }) {
        mpu.set_noise_scale(0.0);
        mpu.write_register(kGyroTestPwrMgmt1, 0x01);
        mpu.write_register(kGyroTestConfig, 0x03);
        mpu.write_register(kGyroTestSmplrtDiv, 0x00);
        now += 1ms;
    }

    static std::int16_t gyro_test_be(std::uint8_t msb, std::uint8_t lsb) {
        return static_cast<std::int16_t>((msb << 8) | lsb);
    }
    std::array<std::int16_t, 3> words(std::uint8_t first) {
        std::array<std::uint8_t, 6> b{};
        mpu.read_registers(first, b);
        return {gyro_test_be(b[0], b[1]), gyro_test_be(b[2], b[3]), gyro_test_be(b[4], b[5])};
    }
    std::array<std::int16_t, 3> gyro() { return words(kGyroTestGyroXoutH); }
    std::int16_t temperature_raw() {
        std::array<std::uint8_t, 2> b{};
        mpu.read_registers(kGyroTestTempOutH, b);
        return gyro_test_be(b[0], b[1]);
    }
    // The register value of a rate at FS_SEL, by the specification's sensitivity.
    static std::array<std::int16_t, 3> expected_words(const Eigen::Vector3d& dps, int fs_sel) {
        const double lsb = kGyroTestLsbPerDps[static_cast<std::size_t>(fs_sel)];
        std::array<std::int16_t, 3> w{};
        for (int i = 0; i < 3; ++i)
            w[static_cast<std::size_t>(i)] =
                static_cast<std::int16_t>(std::clamp(std::round(dps[i] * lsb), -32768.0, 32767.0));
        return w;
    }

    std::chrono::nanoseconds now{0};
    SimMpu6050 mpu;
};

TEST_F(SimGyroTest, APerfectGyroReadsTheRateExactlyAtEveryFullScale) {
    EXPECT_EQ(gyro(), (std::array<std::int16_t, 3>{0, 0, 0})) << "still: a perfect gyro has no bias";
    // 40 deg/s about each axis in turn: a whole number of counts at every FS_SEL.
    const std::array<std::function<Eigen::Quaterniond(double)>, 3> turns{
        [](double s) { return euler_orientation(40.0 * s, 0, 0); },   // +x: right side going down
        [](double s) { return euler_orientation(0, -40.0 * s, 0); },  // +y: the nose going down
        [](double s) { return level_orientation(-40.0 * s); },        // +z: counter-clockwise from above
    };
    for (std::size_t axis = 0; axis < 3; ++axis) {
        mpu.set_motion(turns[axis]);
        for (int fs = 0; fs < 4; ++fs) {
            mpu.write_register(kGyroTestGyroConfig, static_cast<std::uint8_t>(fs << 3));
            now += 1ms;
            Eigen::Vector3d rate = Eigen::Vector3d::Zero();
            rate[static_cast<int>(axis)] = 40.0;
            EXPECT_EQ(gyro(), expected_words(rate, fs)) << "axis " << axis << " FS_SEL " << fs;
        }
    }
}

TEST_F(SimGyroTest, BeyondTheFullScaleTheRegisterSaturates) {
    mpu.write_register(kGyroTestGyroConfig, 0);  // +-250 deg/s
    mpu.set_motion([](double s) { return level_orientation(-300.0 * s); });
    now += 1ms;
    EXPECT_EQ(gyro()[2], 32767);
    mpu.set_motion([](double s) { return level_orientation(300.0 * s); });
    now += 1ms;
    EXPECT_EQ(gyro()[2], -32768);
    mpu.write_register(kGyroTestGyroConfig, 1 << 3);  // +-500: inside again
    now += 1ms;
    EXPECT_EQ(gyro()[2], expected_words({0, 0, -300}, 1)[2]);
}

// The error model's parts, each visible in the register.
GyroErrors gyro_test_errors() {
    GyroErrors errors;
    errors.scale << 1.02, 0.01, -0.015, 0.005, 0.97, 0.0, -0.01, 0.02, 1.01;
    errors.bias_dps = {1.0, -2.0, 3.0};
    errors.bias_tempco_dps_per_c = {0.02, -0.01, 0.03};
    return errors;
}

AccelErrors gyro_test_misaligned() {
    AccelErrors errors;
    errors.misalignment = Eigen::AngleAxisd(1.5 * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    return errors;
}

class SimGyroErrorsTest : public SimGyroTest {
protected:
    SimGyroErrorsTest() : SimGyroTest(gyro_test_errors(), gyro_test_misaligned()) {}
};

TEST_F(SimGyroErrorsTest, TheBiasDriftsWithTheTemperatureByItsCoefficient) {
    const GyroErrors e = gyro_test_errors();
    for (double celsius : {25.0, 45.0, -5.0}) {
        mpu.set_temperature_c(celsius);
        now += 1ms;
        const Eigen::Vector3d bias = e.bias_dps + e.bias_tempco_dps_per_c * (celsius - 25.0);
        EXPECT_EQ(gyro(), expected_words(bias, 0)) << celsius << " C";
    }
    mpu.set_temperature_c(25.0);
    now += 1ms;
    const auto at_25 = gyro();
    mpu.set_temperature_c(45.0);
    now += 1ms;
    const auto at_45 = gyro();
    EXPECT_EQ(at_45[2] - at_25[2], std::lround(0.03 * 20 * 131)) << "20 C warmer: 0.6 deg/s more on z";
}

TEST_F(SimGyroErrorsTest, TheRateGoesThroughTheSharedMisalignmentThenScaleAndCrossAxis) {
    mpu.set_temperature_c(25.0);
    mpu.write_register(kGyroTestGyroConfig, 1 << 3);  // +-500 deg/s
    mpu.set_motion([](double s) { return euler_orientation(30.0 * s, -20.0 * s, -50.0 * s); });
    now += 1ms;
    const Eigen::Vector3d body_rate = mpu.truth().angular_rate_dps;
    const Eigen::Vector3d expected =
        gyro_test_errors().scale * (gyro_test_misaligned().misalignment * body_rate) + gyro_test_errors().bias_dps;
    EXPECT_EQ(gyro(), expected_words(expected, 1));
    EXPECT_GT((expected - body_rate).norm(), 1.0) << "the errors are large enough to see";
}

TEST_F(SimGyroTest, TempOutFollowsTheTemperatureByTheVariantsFormula) {
    for (double celsius : {-20.0, 25.0, 36.53, 60.0}) {
        mpu.set_temperature_c(celsius);
        now += 1ms;
        const std::int16_t raw = temperature_raw();
        EXPECT_EQ(raw, std::lround((celsius - 36.53) * 340)) << celsius << " C";
        EXPECT_NEAR(raw / 340.0 + 36.53, celsius, 0.5 / 340) << "the register map's formula reads it back";
    }
    for (AccelModel variant : {AccelModel::Mpu6500, AccelModel::Mpu9250}) {
        mpu.select_variant(variant);
        mpu.write_register(kGyroTestPwrMgmt1, 0x01);
        mpu.set_temperature_c(40.0);
        now += 1ms;
        EXPECT_NEAR(temperature_raw() / 333.87 + 21, 40.0, 0.5 / 333.87) << "MPU6500 / MPU9250";
    }
}

TEST_F(SimGyroTest, TheDefaultTemperatureWarmsFrom25TowardsThirtyFiveOverTenMinutes) {
    const auto celsius_now = [&] {
        mpu.write_register(kGyroTestSmplrtDiv, 0);  // the schedule restarts: a sample 1 ms on
        now += 1ms;
        return temperature_raw() / 340.0 + 36.53;
    };
    EXPECT_NEAR(celsius_now(), 25.0, 0.01);
    now = 600s - 1ms;
    EXPECT_NEAR(celsius_now(), 35 - 10 / std::exp(1.0), 0.01) << "one time constant";
    now = 3600s - 1ms;
    EXPECT_NEAR(celsius_now(), 35 - 10 * std::exp(-6.0), 0.01);
    EXPECT_NEAR(mpu.temperature_c_at(1e6), 35.0, 1e-9);
}

class SimGyroDriftTest : public SimGyroTest {
protected:
    static GyroErrors drifting() {
        GyroErrors errors;
        errors.bias_dps = {0, 0, 2.0};
        errors.bias_tempco_dps_per_c = {0, 0, 0.03};
        return errors;
    }
    SimGyroDriftTest() : SimGyroTest(drifting()) {}
};

TEST_F(SimGyroDriftTest, DuringTheWarmUpTheBiasDrifts) {
    const std::int16_t cold = gyro()[2];
    EXPECT_EQ(cold, std::lround(2.0 * 131));
    now = 3600s;
    const double warm_c = SimMpu6050::warm_up_temperature_c(std::chrono::duration<double>(now).count());
    EXPECT_EQ(gyro()[2], std::lround((2.0 + 0.03 * (warm_c - 25)) * 131)) << "about 0.3 deg/s more after an hour";
}

// The standard deviation of gyro x (deg/s) over many samples at a DLPF setting.
class SimGyroNoiseTest : public SimGyroTest {
protected:
    static GyroErrors noisy() {
        GyroErrors errors;
        errors.noise_density_dps_per_rt_hz = 0.005;
        return errors;
    }
    SimGyroNoiseTest() : SimGyroTest(noisy()) { mpu.set_noise_scale(1.0); }

    double x_noise_dps(std::uint8_t dlpf) {
        mpu.write_register(kGyroTestConfig, dlpf);
        std::vector<double> x;
        for (int i = 0; i < 2000; ++i) {
            now += 2ms;
            x.push_back(gyro()[0] / 131.0);
        }
        double mean = 0, variance = 0;
        for (double v : x) mean += v / static_cast<double>(x.size());
        for (double v : x) variance += (v - mean) * (v - mean) / static_cast<double>(x.size() - 1);
        return std::sqrt(variance);
    }
};

TEST_F(SimGyroNoiseTest, TheNoiseIsItsDensityOverTheGyrosBandwidth) {
    // 0.005 deg/s/sqrt(Hz) over 1.57 x 98 Hz: 0.062 deg/s (the specification: 0.05 at DLPF_CFG 2).
    EXPECT_NEAR(x_noise_dps(2), 0.005 * std::sqrt(1.57 * 98), 0.062 * 0.08);
    // 5 Hz: 0.014 deg/s, 1.8 counts; the rounding adds 1/12 count^2.
    const double at_5hz = std::hypot(0.005 * std::sqrt(1.57 * 5), std::sqrt(1.0 / 12) / 131);
    EXPECT_NEAR(x_noise_dps(6), at_5hz, at_5hz * 0.08);
}

TEST_F(SimGyroNoiseTest, TheNoiseScaleSilencesItAndTheAccelerometersStreamIsItsOwn) {
    mpu.set_noise_scale(0.0);
    std::vector<std::array<std::int16_t, 3>> quiet;
    for (int i = 0; i < 20; ++i) {
        now += 1ms;
        quiet.push_back(gyro());
    }
    for (const auto& w : quiet) EXPECT_EQ(w, (std::array<std::int16_t, 3>{0, 0, 0}));

    // Two parts with the same seed and the same accelerometer noise, one with a noisy gyro: the
    // accelerometer reads the same, sample for sample.
    AccelErrors accel;
    accel.noise_g = 0.0033;
    std::chrono::nanoseconds t{0};
    SimMpu6050 plain(AccelSensorModel(accel, 9), [&] { return t; });
    SimMpu6050 with_gyro(AccelSensorModel(accel, 9, noisy()), [&] { return t; });
    for (SimMpu6050* part : {&plain, &with_gyro}) {
        part->write_register(kGyroTestPwrMgmt1, 0x01);
        part->write_register(kGyroTestSmplrtDiv, 0x00);
    }
    int gyro_moved = 0;
    for (int i = 0; i < 50; ++i) {
        t += 1ms;
        std::array<std::uint8_t, 14> a{}, b{};
        plain.read_registers(kGyroTestAccelXoutH, a);
        with_gyro.read_registers(kGyroTestAccelXoutH, b);
        EXPECT_TRUE(std::equal(a.begin(), a.begin() + 6, b.begin())) << "sample " << i;
        gyro_moved += a[8] != b[8] || a[9] != b[9];
    }
    EXPECT_GT(gyro_moved, 25) << "the gyro itself is noisy";
}

TEST(SimGyroRandom, RandomErrorsStayWithinTheirSpecAndUseIt) {
    std::mt19937_64 rng(5);
    const RandomGyroSpec spec;
    double largest_bias = 0, largest_tempco = 0;
    for (int i = 0; i < 300; ++i) {
        const GyroErrors e = random_gyro_errors(spec, rng);
        for (int r = 0; r < 3; ++r) {
            EXPECT_LE(std::abs(e.bias_dps[r]), 3.0);
            EXPECT_LE(std::abs(e.bias_tempco_dps_per_c[r]), 0.03);
            largest_bias = std::max(largest_bias, std::abs(e.bias_dps[r]));
            largest_tempco = std::max(largest_tempco, std::abs(e.bias_tempco_dps_per_c[r]));
            for (int c = 0; c < 3; ++c)
                EXPECT_LE(std::abs(e.scale(r, c) - (r == c ? 1.0 : 0.0)), r == c ? 0.03 : 0.02);
        }
        EXPECT_EQ(e.noise_density_dps_per_rt_hz, 0.005);
    }
    EXPECT_GT(largest_bias, 2.7);
    EXPECT_GT(largest_tempco, 0.027);
    std::mt19937_64 first(5), second(5);
    EXPECT_EQ(random_gyro_errors(spec, first).bias_dps, random_gyro_errors(spec, second).bias_dps)
        << "a seed draws one part";
}

TEST(SimGyroControl, TheTemperatureCommandSetsTheChipsTemperature) {
    std::chrono::nanoseconds now{0};
    auto board = std::make_shared<SimBoard>(SensorModel({50, 65}, {}, 1090, 7), [&] { return now; },
                                            *simulated_board("sim:gy87"), "test board");
    SimController control(*board);
    const auto celsius = [&] {
        auto mpu = board->open(SimMpu6050::kAddress);
        mpu->write_register(kGyroTestPwrMgmt1, 0x01);
        now += 2ms;
        std::array<std::uint8_t, 2> b{};
        mpu->read_registers(kGyroTestTempOutH, b);
        return static_cast<std::int16_t>((b[0] << 8) | b[1]) / 340.0 + 36.53;
    };
    now = 1200s;
    control.apply("temperature 50");
    EXPECT_NEAR(celsius(), 50, 0.01);
    control.apply("temperature -12.5");
    EXPECT_NEAR(celsius(), -12.5, 0.01);
    control.apply("temperature warmup");
    EXPECT_NEAR(celsius(), SimMpu6050::warm_up_temperature_c(1200.004), 0.01) << "the warm-up from power-on";
    for (const char* bad : {"temperature", "temperature 90", "temperature -41", "temperature hot", "temperature 1 2",
                            "temperature nan"})
        EXPECT_THROW(control.apply(bad), ParseError) << bad;

    SimHmc5883l lone(SensorModel({50, 65}, {}, 1090, 7), [&] { return now; });
    SimController lone_control(lone);
    EXPECT_THROW(lone_control.apply("temperature 30"), ParseError) << "no accelerometer, no chip temperature";
}

}  // namespace
}  // namespace magcald::sim
