// The gyroscope's bias `magcald calibrate` stored (GyroChip, GyroBias, GyroBiasTemperatureC, in
// the chip's axes) seeds the daemon's attitude filter: GyroBias (body frame) starts at it, turned
// by the accelerometer's mount, at start-up and when a calibration is applied (SIGHUP), before
// any rest window could have replaced it (the simulated board turns: no rest). A bias measured
// on another accelerometer family is not used, and said. Real daemon, real dbus-daemon.
#include "dbus_harness.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/compass.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

// The GyroBias property through busctl ("(ddd) X Y Z"); NaN until the filter publishes one.
Eigen::Vector3d gyro_bias_property(const DaemonFixture& f) {
    const CommandResult r = run_command(f.busctl() + " get-property " + kObject + " GyroBias");
    Eigen::Vector3d v = Eigen::Vector3d::Constant(std::nan(""));
    std::istringstream in(r.out);
    std::string signature;
    if (r.exit_code == 0 && in >> signature && signature == "(ddd)") {
        std::string x, y, z;
        in >> x >> y >> z;
        v = Eigen::Vector3d(std::stod(x), std::stod(y), std::stod(z));  // stod reads "nan" too
    }
    return v;
}

std::string calibration_with_gyro_bias(AccelModel model, const Eigen::Vector3d& bias_dps) {
    Calibration cal;
    cal.method = CalibrationMethod::Hybrid;
    cal.date = "2026-01-02T03:04:05Z";
    cal.gyro_bias = GyroBias{.model = model, .bias_dps = bias_dps, .temperature_c = 30.0};
    return format_calibration(cal);
}

// The first GyroBias the filter publishes (finite), within `timeout`.
std::optional<Eigen::Vector3d> first_published_bias(const DaemonFixture& f, std::chrono::milliseconds timeout) {
    std::optional<Eigen::Vector3d> found;
    eventually(
        [&] {
            const Eigen::Vector3d v = gyro_bias_property(f);
            if (v.allFinite()) found = v;
            return found.has_value();
        },
        timeout);
    return found;
}

TEST(DbusGyroBias, TheStoredBiasSeedsTheFilterInTheBodyFrameAtStartUpAndOnReload) {
    // The accelerometer declared turned a quarter about z: the chip's axes are not the body's.
    DaemonFixture f(
        [] {
            DaemonOptions options = sim_options("[Sensor]\nSampleRate=50\n[Accelerometer]\nMountRotation=0 0 90\n",
                                                {"spin 20"});
            options.device = "sim:gy87";
            return options;
        }());
    f.stop();
    // Far from the simulated chip's own (a few deg/s): only the seed can give it.
    const Eigen::Vector3d stored(10.0, -12.0, 7.0);
    write_text(f.calibration_path(), calibration_with_gyro_bias(AccelModel::Mpu6050, stored));
    f.start();

    CompassSettings settings;
    settings.accel_mount = mount_rotation_matrix(Eigen::Vector3d(0, 0, 90));
    const Eigen::Vector3d expected = body_angular_rate(stored, settings);
    ASSERT_NEAR(expected.x(), 12.0, 1e-9) << "the conversion itself: the chip's y along the body's -x";
    ASSERT_NEAR(expected.y(), 10.0, 1e-9);
    const std::optional<Eigen::Vector3d> first = first_published_bias(f, 10s);
    ASSERT_TRUE(first.has_value()) << f.daemon_log();
    // Fusion holds its offset in floats.
    EXPECT_LT((*first - expected).norm(), 1e-4) << first->transpose() << " against " << expected.transpose();
    EXPECT_THAT(f.daemon_log(), HasSubstr("gyroscope bias from the calibration: 10.000 -12.000 7.000 deg/s (MPU6050 "
                                          "axes, measured at 30.0 C), 12.000 10.000 7.000 deg/s in the body frame"));

    // A new calibration applied (SIGHUP) seeds the running filter again.
    const Eigen::Vector3d again(-4.0, 2.5, -9.0);
    write_text(f.calibration_path(), calibration_with_gyro_bias(AccelModel::Mpu6050, again));
    f.reload();
    const Eigen::Vector3d expected_again = body_angular_rate(again, settings);
    EXPECT_TRUE(eventually([&] { return (gyro_bias_property(f) - expected_again).norm() < 1e-4; }, 5s))
        << gyro_bias_property(f).transpose() << " against " << expected_again.transpose();
}

// Without the keys the filter starts from zero, as before (the board turns: nothing learnt).
TEST(DbusGyroBias, WithoutAStoredBiasTheFilterStartsFromZero) {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=50\n", {"spin 20"});
    options.device = "sim:gy87";
    DaemonFixture f(options);
    const std::optional<Eigen::Vector3d> first = first_published_bias(f, 10s);
    ASSERT_TRUE(first.has_value()) << f.daemon_log();
    EXPECT_LT(first->norm(), 1e-6);
    EXPECT_EQ(f.daemon_log().find("gyroscope bias from the calibration"), std::string::npos);
}

// A bias measured on an MPU is not an ADXL345's (which has no gyroscope): refused, said.
TEST(DbusGyroBias, ABiasFromAnotherAccelerometerFamilyIsNotUsedAndSaid) {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=50\n");
    options.device = "sim:gy85";
    DaemonFixture f(options);
    f.stop();
    write_text(f.calibration_path(), calibration_with_gyro_bias(AccelModel::Mpu6050, Eigen::Vector3d(1, 2, 3)));
    f.start();
    EXPECT_TRUE(eventually(
        [&] {
            return f.daemon_log().find("the gyroscope bias in " + f.calibration_path() +
                                       " was measured on an MPU6050, but the accelerometer found is an ADXL345: not "
                                       "used") != std::string::npos;
        },
        10s))
        << f.daemon_log();
}

}  // namespace
}  // namespace magcald::testing
