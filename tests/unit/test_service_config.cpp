// The daemon's config parser.
#include "magcald/core/error.hpp"
#include "magcald/service/config.hpp"

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include <cmath>

namespace magcald::service {
namespace {

using ::testing::HasSubstr;

std::string parse_error(const std::string& text) {
    try {
        parse_config(text, "test.conf");
    } catch (const ParseError& e) {
        return e.what();
    }
    return "no error";
}

TEST(ServiceConfig, EmptyTextGivesTheDocumentedDefaults) {
    const DaemonConfig c = parse_config("", "test.conf");
    EXPECT_EQ(c.device, "/dev/i2c-1");
    EXPECT_EQ(c.address, 0x1E);
    EXPECT_EQ(c.chip, ChipModel::Hmc5883l);
    EXPECT_EQ(c.gain_lsb_per_gauss(), 1090.0);
    EXPECT_EQ(c.averaging, chip::Hmc5883l::Averaging::X8);
    EXPECT_EQ(c.sample_rate_hz, 15.0);
    EXPECT_EQ(c.declination_deg, 0.0);
    EXPECT_EQ(c.signal_rate_hz, 10.0);
    EXPECT_EQ(c.calibration_path, default_calibration_path());
    EXPECT_TRUE(c.mount_matrix().isIdentity(1e-12));
}

TEST(ServiceConfig, EveryKeyIsRead) {
    const DaemonConfig c = parse_config(
        "# comment\n[Sensor]\nDevice=/dev/i2c-3\nAddress=0x1f\nChip=hmc5883l\nGain=440\nAveraging=2\n"
        "SampleRate=75\nMountRotation=0 180 90\n[Compass]\nDeclination=-3.5 ; inline\n"
        "[Service]\nSignalRate=2\nCalibrationPath=/tmp/x.conf\n",
        "test.conf");
    EXPECT_EQ(c.device, "/dev/i2c-3");
    EXPECT_EQ(c.address, 0x1F);
    EXPECT_EQ(c.chip, ChipModel::Hmc5883l);
    EXPECT_EQ(c.gain_lsb_per_gauss(), 440.0);
    EXPECT_EQ(c.gain, chip::Hmc5883l::Gain::Ga4_0);
    EXPECT_EQ(c.averaging, chip::Hmc5883l::Averaging::X2);
    EXPECT_EQ(c.sample_rate_hz, 75.0);
    EXPECT_EQ(c.declination_deg, -3.5);
    EXPECT_EQ(c.signal_rate_hz, 2.0);
    EXPECT_EQ(c.calibration_path, "/tmp/x.conf");
    // Yaw 90 after pitch 180: sensor x -> body -y... checked on a vector.
    const Eigen::Vector3d x = c.mount_matrix() * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(x.x(), 0, 1e-12);
    EXPECT_NEAR(x.y(), -1, 1e-12);
    EXPECT_NEAR(x.z(), 0, 1e-12);
}

TEST(ServiceConfig, BadValuesNameTheFileLineAndKey) {
    EXPECT_EQ(parse_error("[Sensor]\nSampleRate=0\n"),
              "test.conf:2: [Sensor] SampleRate=0: must be at least 0.1 and at most 75 (Hz, the chip's fastest rate)");
    EXPECT_THAT(parse_error("\n[Sensor]\nGain=1000\n"), HasSubstr("test.conf:3: [Sensor] Gain=1000: must be one of"));
    EXPECT_THAT(parse_error("[Sensor]\nAddress=0x80\n"), HasSubstr(":2: [Sensor] Address=0x80: must be a 7-bit"));
    EXPECT_THAT(parse_error("[Sensor]\nAddress=zz\n"), HasSubstr("not an address"));
    EXPECT_THAT(parse_error("[Sensor]\nAveraging=3\n"), HasSubstr("must be 1, 2, 4 or 8"));
    EXPECT_THAT(parse_error("[Sensor]\nChip=QMC5883X\n"), HasSubstr("unknown chip (supported: HMC5883L)"));
    EXPECT_THAT(parse_error("[Sensor]\nMountRotation=1 2\n"), HasSubstr("three angles"));
    EXPECT_THAT(parse_error("[Sensor]\nMountRotation=1 2 3 4\n"), HasSubstr("three angles"));
    EXPECT_THAT(parse_error("[Sensor]\nDevice=\n"), HasSubstr("needs a device path"));
    EXPECT_THAT(parse_error("[Compass]\nDeclination=nan\n"), HasSubstr("Declination=nan: not a finite number"));
    EXPECT_THAT(parse_error("[Compass]\nDeclination=200\n"), HasSubstr("must be in [-180, 180]"));
    EXPECT_THAT(parse_error("[Compass]\nDeclination=1x\n"), HasSubstr("not a number"));
    EXPECT_THAT(parse_error("[Service]\nSignalRate=0\n"), HasSubstr("must be in [0.1, 1000]"));
    EXPECT_THAT(parse_error("[Service]\nCalibrationPath=rel.conf\n"), HasSubstr("must be an absolute path"));
}

TEST(ServiceConfig, UnknownKeysSectionsDuplicatesAndJunkAreErrors) {
    EXPECT_EQ(parse_error("[Sensor]\nRate=15\n"), "test.conf:2: [Sensor] Rate=15: unknown key in [Sensor]");
    EXPECT_THAT(parse_error("[Daemon]\nX=1\n"), HasSubstr("test.conf:2: [Daemon] X=1: unknown section"));
    EXPECT_THAT(parse_error("Device=/dev/i2c-1\n"), HasSubstr("test.conf:1: [] Device=/dev/i2c-1: unknown section"));
    EXPECT_EQ(parse_error("[Compass]\nDeclination=1\n[Compass]\nDeclination=2\n"),
              "test.conf:4: [Compass] Declination=2: set twice");
    EXPECT_THAT(parse_error("[Sensor]\njunk line\n"),
                HasSubstr("test.conf:2: 'junk line' is not a Key=value line, a [Section] header or a comment"));
    // An indented line is a key of its own, never a continuation of the value above it.
    const DaemonConfig indented = parse_config("[Sensor]\nSampleRate=15\n  Averaging=2\n", "test.conf");
    EXPECT_EQ(indented.sample_rate_hz, 15.0);
    EXPECT_EQ(indented.averaging, chip::Hmc5883l::Averaging::X2);
}

// inih split a line longer than its 200-byte buffer and read the rest as a line of its own: a
// long comment could carry a live key. The whole line is one comment now.
TEST(ServiceConfig, ALongCommentStaysAComment) {
    const DaemonConfig c =
        parse_config("[Sensor]\n# " + std::string(300, 'x') + "SampleRate=75\nAveraging=2\n", "test.conf");
    EXPECT_EQ(c.sample_rate_hz, 15.0) << "the SampleRate at the end of the comment is not live";
    EXPECT_EQ(c.averaging, chip::Hmc5883l::Averaging::X2);
    EXPECT_THAT(parse_error("[Sensor]\n# " + std::string(5000, 'x') + "\n"),
                HasSubstr("test.conf:2: line is 5002 bytes long; at most 4096 are allowed"));
}

TEST(ServiceConfig, ANulByteOrCrOnlyLinesAreErrors) {
    EXPECT_THAT(parse_error(std::string("[Sensor]\nDevice=/dev/i2c-1\0x\n", 29)),
                HasSubstr("test.conf:2: contains a NUL byte"));
    EXPECT_THAT(parse_error("[Sensor]\rSampleRate=10\r"), HasSubstr("lines end in CR only"));
}

// A tiny rate overflowed the sample period (undefined behaviour); now it is refused.
TEST(ServiceConfig, ASampleRateTooSmallForAPeriodIsRefused) {
    EXPECT_THAT(parse_error("[Sensor]\nSampleRate=1e-300\n"), HasSubstr("must be at least 0.1 and at most 75"));
    EXPECT_EQ(parse_config("[Sensor]\nSampleRate=0.1\n", "t").sample_rate_hz, 0.1);
}

TEST(ServiceConfig, LoadConfigMissingFileIsDefaultsOnlyWhenAllowed) {
    EXPECT_EQ(load_config("/nonexistent/magcald.conf", true).sample_rate_hz, 15.0);
    EXPECT_THROW(load_config("/nonexistent/magcald.conf", false), Error);
}

}  // namespace
}  // namespace magcald::service

namespace magcald::service {
namespace {

// The unit's StateDirectory= is where systemd lets the daemon write, under /var/lib whatever the
// install prefix; calibrate and the daemon default to the same file there (a /usr/local build
// once defaulted to /usr/local/var/lib/..., which the daemon could not write).
TEST(ServiceConfigPaths, TheDefaultCalibrationIsInTheUnitsStateDirectory) {
    std::ifstream unit(std::string(MAGCALD_TEST_DATA_DIR) + "/../../systemd/magcald.service");
    ASSERT_TRUE(unit) << "systemd/magcald.service";
    std::string line;
    std::string state_directory;
    while (std::getline(unit, line)) {
        if (line.starts_with("StateDirectory=")) state_directory = line.substr(std::string("StateDirectory=").size());
    }
    ASSERT_FALSE(state_directory.empty());
    EXPECT_EQ(default_calibration_path(), "/var/lib/" + state_directory + "/calibration.conf");
}

}  // namespace
}  // namespace magcald::service
