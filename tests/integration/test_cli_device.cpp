// `magcald read` and `magcald selftest` on the simulated chip ("sim") and on missing devices.
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/core/calibration_file.hpp"

#include <gmock/gmock.h>

#include <sstream>

namespace magcald::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

class CliDevice : public CliTest {
protected:
    // Environment for a simulator told `commands` (see sim/sim_control.hpp) before it starts.
    std::vector<std::string> sim_env(const std::string& commands) {
        return {"MAGCALD_SIM_CONTROL=" + write("control", commands), "MAGCALD_SIM_SEED=3"};
    }
};

std::vector<double> numbers_of(const std::string& line) {
    std::istringstream in(line);
    std::vector<double> numbers;
    double value = 0;
    while (in >> value) numbers.push_back(value);
    return numbers;
}

TEST_F(CliDevice, ReadPrintsRawCountsAndMicrotesla) {
    const ProcessResult r = run_magcald({"read", "--device", "sim", "--count", "3", "--interval-ms", "1"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 4u) << r.out;
    EXPECT_EQ(lines[0], "  raw_x   raw_y   raw_z      x_uT      y_uT      z_uT");
    for (std::size_t i = 1; i < lines.size(); ++i) {
        const std::vector<double> n = numbers_of(lines[i]);
        ASSERT_EQ(n.size(), 6u) << lines[i];
        for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(n[3 + axis], n[axis] * 100.0 / 1090.0, 0.001) << lines[i];
        const double field = std::hypot(n[3], n[4], n[5]);
        EXPECT_GT(field, 35.0);  // a 50 uT field through a few percent of sensor error
        EXPECT_LT(field, 65.0);
    }
}

TEST_F(CliDevice, ReadAtAnotherGainScalesTheCounts) {
    const ProcessResult r = run_magcald({"read", "--device", "sim", "--count", "1", "--gain", "390"},
                                        sim_env("heading 0\n"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<double> n = numbers_of(lines_of(r.out).at(1));
    ASSERT_EQ(n.size(), 6u);
    EXPECT_NEAR(n[3], n[0] * 100.0 / 390.0, 0.001);
    EXPECT_GT(std::hypot(n[3], n[4], n[5]), 35.0);  // still uT, whatever the gain
}

TEST_F(CliDevice, ReadWithCalibrationAddsCorrectedFieldAndHeading) {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;  // an offset is a calibration, not identity
    cal.offset_ut = Eigen::Vector3d(1, 2, 3);
    const std::string cal_path = write("cal.conf", format_calibration(cal));
    const ProcessResult r = run_magcald({"read", "--device", "sim", "--count", "2", "--calibration", cal_path},
                                        sim_env("heading 0\n"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 3u) << r.out;
    EXPECT_EQ(lines[0], "  raw_x   raw_y   raw_z      x_uT      y_uT      z_uT  cal_x_uT  cal_y_uT  cal_z_uT  heading");
    const std::vector<double> n = numbers_of(lines[1]);
    ASSERT_EQ(n.size(), 10u) << lines[1];
    EXPECT_NEAR(n[6], n[3] - 1, 0.002);
    EXPECT_NEAR(n[7], n[4] - 2, 0.002);
    EXPECT_NEAR(n[8], n[5] - 3, 0.002);
    double heading = std::atan2(n[7], n[6]) * 180.0 / 3.141592653589793;
    if (heading < 0) heading += 360.0;
    EXPECT_NEAR(std::abs(heading_difference(n[9], heading)), 0.0, 0.05);
}

TEST_F(CliDevice, SaturatedReadingsAreShownAsSuchNotAsValues) {
    const ProcessResult r = run_magcald({"read", "--device", "sim", "--count", "2"}, sim_env("saturate on\n"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 3u) << r.out;
    EXPECT_EQ(lines[1], "  -4096   -4096   -4096 saturated: an axis over-ranged (field beyond the range at 1090 LSB/G; "
                        "try a lower gain)");
}

TEST_F(CliDevice, WrongChipIsAClearErrorAndExit1) {
    const ProcessResult r = run_magcald({"read", "--device", "sim"}, sim_env("id 58 59 5a\n"));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_EQ(r.out, "");
    EXPECT_THAT(r.err, StartsWith("magcald: no supported magnetometer found (Chip=auto); tried HMC5883L at 0x1e: "));
    EXPECT_THAT(r.err, HasSubstr("read 58 59 5a"));
    EXPECT_THAT(r.err, HasSubstr("QMC5883L at 0x0d: "));
}

TEST_F(CliDevice, ReadFindsAQmc5883lBoardAndAFixedChipIsHeldToIt) {
    // A board carrying a QMC5883L: auto finds it at 0x0d, after 0x1e stayed silent.
    ProcessResult r = run_magcald({"read", "--device", "sim:qmc5883l", "--count", "2"}, sim_env(""));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.err, HasSubstr("QMC5883L on sim (simulated board, seed 3) address 0x0d: range 2 G (12000 LSB/G)"));
    r = run_magcald({"read", "--device", "sim:qmc5883l", "--chip", "hmc5883l", "--count", "1"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("no supported magnetometer found (Chip=HMC5883L); tried HMC5883L at 0x1e"));
    r = run_magcald({"read", "--device", "sim", "--chip", "qmc5883x"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--chip qmc5883x: unknown chip (supported: auto, HMC5883L, QMC5883L)"));
    r = run_magcald({"selftest", "--device", "sim:qmc5883l"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("has no self-test"));
}

TEST_F(CliDevice, MissingDeviceNamesThePathAndExit1) {
    const ProcessResult r = run_magcald({"read", "--device", path("i2c-77")});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, StartsWith("magcald: "));
    EXPECT_THAT(r.err, HasSubstr(path("i2c-77")));
    EXPECT_THAT(r.err, HasSubstr("No such file or directory"));
    EXPECT_EQ(run_magcald({"selftest", "--device", path("i2c-77")}).exit_code, 1);
}

// A simulated device name that names no board: one error, the device's, once (it was also
// printed before as a failure to open "the I2C bypass of the MPU", which there is none of).
TEST_F(CliDevice, AnUnknownSimulatedBoardIsOneErrorNamingIt) {
    const ProcessResult r = run_magcald({"read", "--device", "sim:bogus", "--count", "1"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_EQ(r.err, "magcald: the simulated device \"sim:bogus\" names an unknown chip or board (use sim, "
                     "sim:hmc5883l, sim:qmc5883l, sim:gy271, sim:gy87 or sim:gy85)\n");
    EXPECT_EQ(r.out, "");
}

TEST_F(CliDevice, NothingAtTheAddressIsAClearError) {
    const ProcessResult r = run_magcald({"selftest", "--device", "sim", "--address", "0x0d"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("0x0d"));
}

TEST_F(CliDevice, ReadWithBadCalibrationFileFailsBeforeTouchingTheChip) {
    const ProcessResult r =
        run_magcald({"read", "--device", "sim", "--calibration", write("cal.conf", "[Calibration]\nMethod=seed\n")});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("missing required keys Matrix, Offset, Gain"));
}

TEST_F(CliDevice, SelftestPassesOnAHealthyChip) {
    const ProcessResult r = run_magcald({"selftest", "--device", "sim"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 6u) << r.out;
    EXPECT_EQ(lines[0], "self-test at gain code 5 (390 LSB/G): pass limits 243..575 counts (positive bias), "
                        "-575..-243 (negative bias)");
    EXPECT_EQ(lines[1], "axis  positive  negative");
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const std::vector<double> n = numbers_of(lines[2 + axis].substr(4));
        ASSERT_EQ(n.size(), 2u) << lines[2 + axis];
        EXPECT_GE(n[0], 243);
        EXPECT_LE(n[0], 575);
        EXPECT_LE(n[1], -243);
        EXPECT_GE(n[1], -575);
    }
    EXPECT_THAT(lines[5], StartsWith("PASS: "));
}

TEST_F(CliDevice, SelftestFailsWhenTheChipSaturates) {
    const ProcessResult r = run_magcald({"selftest", "--device", "sim"}, sim_env("saturate on\n"));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, HasSubstr("\nFAIL: "));
    EXPECT_THAT(r.out, HasSubstr("-4096"));
    EXPECT_EQ(r.err, "");  // the verdict is printed once, on stdout
}

// A GY-87: the magnetometer behind the MPU6050's bypass, and both chips' self-tests, each
// under its name.
TEST_F(CliDevice, SelftestOnAGy87OpensTheBypassAndTestsBothChips) {
    const ProcessResult r = run_magcald({"selftest", "--device", "sim:gy87"});
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_THAT(r.err, HasSubstr("the I2C bypass of the MPU6050 at 0x68 is on"));
    EXPECT_THAT(r.out, HasSubstr("HMC5883L:\n"));
    EXPECT_THAT(r.out, HasSubstr("MPU6050:\n"));
    EXPECT_THAT(r.out, HasSubstr("PASS: MPU6050 self-test passed at +-8 g"));
    const ProcessResult plain = run_magcald({"selftest", "--device", "sim:gy87", "--accel", "none"});
    EXPECT_EQ(plain.exit_code, 0) << plain.err;
    EXPECT_THAT(plain.out, Not(HasSubstr("MPU6050"))) << "--accel none: the magnetometer's test only";
}

// A GY-85: the ADXL345 read with the magnetometer, pitch and roll, and the tilt-compensated heading.
TEST_F(CliDevice, ReadOnAGy85PrintsTheAccelerometerPitchRollAndBothHeadings) {
    const std::string cal = write("cal.conf", "[Calibration]\nMethod=six-face\nMatrix=1 0 0 0 1 0 0 0 1\n"
                                              "Offset=0 0 0\nGain=1090\n");
    const ProcessResult r =
        run_magcald({"read", "--device", "sim:gy85", "--count", "2", "--calibration", cal}, sim_env("orient 0 30 0\n"));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.err, HasSubstr("ADXL345 on "));
    EXPECT_THAT(r.err, HasSubstr("(uncalibrated)"));
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 3u) << r.out;
    EXPECT_THAT(lines[0], HasSubstr("acc_x_g"));
    EXPECT_THAT(lines[0], HasSubstr("pitch"));
    EXPECT_THAT(lines[0], HasSubstr("tilt_hdg"));
    // Nose up 30 degrees: the uncalibrated ADXL345 reads a pitch within its errors (a few degrees).
    const std::vector<double> n = numbers_of(lines[1]);
    ASSERT_EQ(n.size(), 16u) << lines[1];
    EXPECT_NEAR(n[13], 30.0, 6.0) << lines[1];
    EXPECT_NEAR(n[14], 0.0, 6.0) << lines[1];
}

}  // namespace
}  // namespace magcald::test
