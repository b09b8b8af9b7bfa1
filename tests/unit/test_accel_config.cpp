// The daemon config's [Accelerometer] section.
#include "magcald/service/config.hpp"
#include "test_errors_support.hpp"

#include <fmt/core.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace magcald::service {
namespace {

TEST(AccelConfig, TheDefaultProbesAndRunsWithoutOneWhenNothingAnswers) {
    const DaemonConfig c = parse_config("", "test.conf");
    EXPECT_EQ(c.accel_choice.mode, chip::AccelChoice::Mode::Auto);
    EXPECT_EQ(c.accel_choice.model, std::nullopt);
    EXPECT_EQ(c.accel_choice.address, std::nullopt);
    EXPECT_EQ(c.accel_range_g, 2);
    EXPECT_EQ(c.accel_filter_hz, std::nullopt);
    EXPECT_EQ(c.tilt_hold_sec, 2.0);
    EXPECT_TRUE(c.accel_mount_matrix().isIdentity(1e-12));
    EXPECT_EQ(c.accel_settings().sample_rate_hz, c.sample_rate_hz) << "the accelerometer keeps the sample rate";
}

TEST(AccelConfig, EveryKeyIsRead) {
    const DaemonConfig c = parse_config("[Sensor]\nSampleRate=50\n[Accelerometer]\nChip=adxl345\nAddress=0x1d\n"
                                        "MountRotation=0 0 90\nRange=4\nFilter=25\nTiltHoldSec=0.5\n",
                                        "test.conf");
    EXPECT_EQ(c.accel_choice.mode, chip::AccelChoice::Mode::Fixed);
    EXPECT_EQ(c.accel_choice.model, AccelModel::Adxl345);
    EXPECT_EQ(c.accel_choice.address, 0x1d);
    EXPECT_EQ(c.accel_range_g, 4);
    EXPECT_EQ(c.accel_filter_hz, 25.0);
    EXPECT_EQ(c.tilt_hold_sec, 0.5);
    const chip::AccelSettings settings = c.accel_settings();
    EXPECT_EQ(settings.range_g, 4);
    EXPECT_EQ(settings.filter_hz, 25.0);
    EXPECT_EQ(settings.sample_rate_hz, 50.0);
    // Yaw 90: the accelerometer's x is the body's y (left).
    EXPECT_TRUE((c.accel_mount_matrix() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(AccelConfig, NoneAndTheMpuFamilyAreNamesToo) {
    EXPECT_EQ(parse_config("[Accelerometer]\nChip=none\n", "t").accel_choice.mode, chip::AccelChoice::Mode::None);
    const DaemonConfig mpu = parse_config("[Accelerometer]\nChip=MPU9250\n", "t");
    EXPECT_EQ(mpu.accel_choice.model, AccelModel::Mpu9250);
    EXPECT_EQ(parse_config("[Accelerometer]\nChip=Auto\n", "t").accel_choice.mode, chip::AccelChoice::Mode::Auto);
}

TEST(AccelConfig, BadValuesNameTheLineTheKeyAndWhatIsAllowed) {
    using test::config_error_of;
    EXPECT_EQ(config_error_of("[Accelerometer]\nChip=bmi160\n"),
              "test.conf:2: [Accelerometer] Chip=bmi160: unknown accelerometer (supported: auto, none, MPU6050, "
              "MPU6500, MPU9250, ADXL345)");
    EXPECT_EQ(config_error_of("[Accelerometer]\nRange=3\n"),
              "test.conf:2: [Accelerometer] Range=3: must be 2, 4, 8 or 16 (g)");
    EXPECT_EQ(config_error_of("[Accelerometer]\nFilter=0\n"),
              "test.conf:2: [Accelerometer] Filter=0: must be in [1, 500]");
    EXPECT_EQ(config_error_of("[Accelerometer]\nAddress=0x80\n"),
              "test.conf:2: [Accelerometer] Address=0x80: must be a 7-bit address in 0x08..0x77");
    EXPECT_EQ(config_error_of("[Accelerometer]\nGyro=on\n"),
              "test.conf:2: [Accelerometer] Gyro=on: unknown key in [Accelerometer] (expected Chip, Address, "
              "MountRotation, Range, Filter or TiltHoldSec)");
    EXPECT_EQ(config_error_of("[Accel]\nChip=auto\n"),
              "test.conf:2: [Accel] Chip=auto: unknown section (expected [Sensor], [Compass], [Location], "
              "[Accelerometer], [Gyroscope], [Service], [Nmea] or [Compat])");
}

TEST(GyroConfig, DefaultsFuseTheGyroscopeWhenThereIsOne) {
    const DaemonConfig config = parse_config("", "test.conf");
    ASSERT_TRUE(config.gyro_settings().has_value());
    EXPECT_EQ(config.gyro_settings()->range_dps, 500);
    EXPECT_EQ(config.gyro_settings()->sample_rate_hz, 100.0);
}

TEST(GyroConfig, KeysSetRangeRateAndTurnItOff) {
    const DaemonConfig config = parse_config("[Gyroscope]\nRange=1000\nRate=200\n", "test.conf");
    EXPECT_EQ(config.gyro_settings()->range_dps, 1000);
    EXPECT_EQ(config.gyro_settings()->sample_rate_hz, 200.0);
    EXPECT_FALSE(parse_config("[Gyroscope]\nEnabled=no\n", "test.conf").gyro_settings().has_value());
    EXPECT_TRUE(parse_config("[Gyroscope]\nEnabled=AUTO\n", "test.conf").gyro_settings().has_value());
}

TEST(AccelConfig, EveryRangeTheChipsHaveIsTakenAndNoOther) {
    for (int range : {2, 4, 8, 16})
        EXPECT_EQ(parse_config(fmt::format("[Accelerometer]\nRange={}\n", range), "t").accel_range_g, range);
    for (int range : {0, 1, 3, 6, 12, 32})
        EXPECT_THAT(test::config_error_of(fmt::format("[Accelerometer]\nRange={}\n", range)),
                    ::testing::HasSubstr("must be 2, 4, 8 or 16 (g)"))
            << range;
}

TEST(GyroConfig, EveryRangeTheGyroscopeHasIsTakenAndNoOther) {
    for (int range : {250, 500, 1000, 2000})
        EXPECT_EQ(parse_config(fmt::format("[Gyroscope]\nRange={}\n", range), "t").gyro_settings()->range_dps, range);
    EXPECT_THAT(test::config_error_of("[Gyroscope]\nRange=4000\n"), ::testing::HasSubstr("must be 250, 500, 1000 or 2000"));
}

TEST(GyroConfig, BadValuesAreNamed) {
    EXPECT_EQ(test::config_error_of("[Gyroscope]\nRange=300\n"),
              "test.conf:2: [Gyroscope] Range=300: must be 250, 500, 1000 or 2000 (deg/s)");
    EXPECT_EQ(test::config_error_of("[Gyroscope]\nRate=400\n"), "test.conf:2: [Gyroscope] Rate=400: must be in [50, 200]");
    EXPECT_EQ(test::config_error_of("[Gyroscope]\nEnabled=yes\n"), "test.conf:2: [Gyroscope] Enabled=yes: must be auto or no");
    EXPECT_EQ(test::config_error_of("[Gyroscope]\nBias=1\n"), "test.conf:2: [Gyroscope] Bias=1: unknown key in [Gyroscope] (expected Enabled, Range or Rate)");
}

}  // namespace
}  // namespace magcald::service
