#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/ini.hpp"

#include <fmt/format.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>


#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace magcald {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr const char* kValid =
    "# a comment\n"
    "[Calibration]\n"
    "Method=six-face\n"
    "Matrix=1.01 0.02 -0.01 0 0.98 0.03 0.001 0 1.05\n"
    "Offset=12.5 -3.25 40\n"
    "Gain=1090\n"
    "Chip=HMC5883L\n"
    "Date=2026-12-13T16:00:00Z\n"
    "FieldSpreadPercent=0.42\n"
    "MeanFieldUT=49.9\n"
    "AxisAnglesDeg=90.1 89.9 90\n"
    "VerticalFieldUT=-45.3\n"
    "NoiseUT=0.15\n"
    "Samples=1200\n";

std::string calibration_error_of(const std::string& text) {
    try {
        parse_calibration(text, "cal.conf");
    } catch (const ParseError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no ParseError for:\n" << text;
    return {};
}

// kValid with one line replaced (matched by its key prefix, e.g. "Matrix=").
std::string with_line(const std::string& key_prefix, const std::string& replacement) {
    std::string text = kValid;
    const std::size_t start = text.find(key_prefix);
    const std::size_t end = text.find('\n', start);
    return text.replace(start, end - start, replacement);
}

TEST(CalibrationFile, ParsesEveryKey) {
    const Calibration cal = parse_calibration(kValid, "cal.conf");
    EXPECT_EQ(cal.method, CalibrationMethod::SixFace);
    EXPECT_DOUBLE_EQ(cal.matrix(0, 1), 0.02);
    EXPECT_DOUBLE_EQ(cal.matrix(2, 0), 0.001);  // row-major
    EXPECT_DOUBLE_EQ(cal.matrix(2, 2), 1.05);
    EXPECT_EQ(cal.offset_ut, Eigen::Vector3d(12.5, -3.25, 40));
    EXPECT_EQ(cal.gain_lsb_per_gauss, 1090);
    EXPECT_EQ(cal.chip, ChipModel::Hmc5883l);
    EXPECT_EQ(cal.date, "2026-12-13T16:00:00Z");
    EXPECT_EQ(cal.quality.field_spread_percent, 0.42);
    EXPECT_EQ(cal.quality.mean_field_ut, 49.9);
    EXPECT_EQ(cal.quality.axis_angles_deg, (std::array<double, 3>{90.1, 89.9, 90}));
    EXPECT_EQ(cal.quality.vertical_field_ut, -45.3);
    EXPECT_EQ(cal.quality.noise_ut, 0.15);
    EXPECT_EQ(cal.quality.sample_count, 1200);
}

TEST(CalibrationFile, RoundTripsExactly) {
    Calibration cal;
    cal.method = CalibrationMethod::Seed;
    cal.matrix << 1.0 / 3.0, 0.1, -2e-7, 0.25, 0.9999999999999999, 0.3, -0.1, 0.2, 1.1;
    cal.offset_ut = Eigen::Vector3d(1.0 / 7.0, -123.456789012345, 0.0);
    cal.gain_lsb_per_gauss = 3000;
    cal.chip = ChipModel::Qmc5883l;  // not the default HMC5883L: the file must say it
    cal.date = "2026-01-02T03:04:05Z";
    cal.quality = Quality{0.123456789, 50.5, {90.0001, 89.5, 91.25}, -44.4, 0.0917, 37};
    const std::string text = format_calibration(cal);
    const Calibration back = parse_calibration(text, "formatted");
    EXPECT_EQ(back.method, cal.method);
    EXPECT_EQ(back.matrix, cal.matrix);  // bit-exact, not just close
    EXPECT_EQ(back.offset_ut, cal.offset_ut);
    EXPECT_EQ(back.gain_lsb_per_gauss, cal.gain_lsb_per_gauss);
    EXPECT_EQ(back.chip, cal.chip);
    EXPECT_EQ(back.date, cal.date);
    EXPECT_EQ(back.quality.field_spread_percent, cal.quality.field_spread_percent);
    EXPECT_EQ(back.quality.mean_field_ut, cal.quality.mean_field_ut);
    EXPECT_EQ(back.quality.axis_angles_deg, cal.quality.axis_angles_deg);
    EXPECT_EQ(back.quality.vertical_field_ut, cal.quality.vertical_field_ut);
    EXPECT_EQ(back.quality.noise_ut, cal.quality.noise_ut);
    EXPECT_EQ(back.quality.sample_count, cal.quality.sample_count);
}

TEST(CalibrationFile, FitQualityKeysRoundTrip) {
    Calibration cal;
    cal.method = CalibrationMethod::Hybrid;
    cal.quality.coverage_percent = 87.0;
    cal.quality.rejected_count = 4;
    cal.quality.expected_heading_error_deg = 0.0371;
    cal.quality.mount_rotation_deg = {0.5, -1.25, 2.0};
    const Calibration back = parse_calibration(format_calibration(cal), "formatted");
    EXPECT_EQ(back.method, CalibrationMethod::Hybrid);
    EXPECT_EQ(back.quality.coverage_percent, 87.0);
    EXPECT_EQ(back.quality.rejected_count, 4);
    EXPECT_EQ(back.quality.expected_heading_error_deg, 0.0371);
    EXPECT_EQ(back.quality.mount_rotation_deg, cal.quality.mount_rotation_deg);
    cal.method = CalibrationMethod::Ellipsoid;
    EXPECT_EQ(parse_calibration(format_calibration(cal), "formatted").method, CalibrationMethod::Ellipsoid);
}

TEST(CalibrationFile, WrittenFileExplainsItselfAndHasTheFormula) {
    const std::string text = format_calibration(Calibration{});
    EXPECT_EQ(text.rfind("# magcald calibration file", 0), 0u);
    EXPECT_THAT(text, HasSubstr("corrected = Matrix * (raw_uT - Offset)"));
    EXPECT_THAT(text, HasSubstr("raw_uT    = counts * 100 / Gain"));
    EXPECT_THAT(text, HasSubstr("\n[Calibration]\nMethod=identity\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\nGain=1090\n"));
}

TEST(CalibrationFile, OptionalKeysMayBeLeftOut) {
    const Calibration cal =
        parse_calibration("[Calibration]\nMethod=identity\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\nGain=1090\n", "c");
    EXPECT_EQ(cal.method, CalibrationMethod::Identity);
    EXPECT_EQ(cal.chip, ChipModel::Hmc5883l);
    EXPECT_TRUE(cal.date.empty());
    EXPECT_FALSE(cal.gyro_bias.has_value()) << "a file without the gyroscope's keys has no gyroscope bias";
    EXPECT_FALSE(cal.accel.has_value());
}

TEST(CalibrationFile, KeysAndSectionAreCaseInsensitiveAndCrlfIsFine) {
    const Calibration cal = parse_calibration(
        "[calibration]\r\nmethod=seed\r\nMATRIX = 1 0 0 0 1 0 0 0 1\r\noffset=1 2 3\r\ngain=820\r\n", "c");
    EXPECT_EQ(cal.method, CalibrationMethod::Seed);
    EXPECT_EQ(cal.offset_ut, Eigen::Vector3d(1, 2, 3));
    EXPECT_EQ(cal.gain_lsb_per_gauss, 820);
}

TEST(CalibrationFile, MissingRequiredKeysAreNamed) {
    EXPECT_THAT(calibration_error_of("[Calibration]\nMethod=seed\nGain=1090\n"),
                HasSubstr("cal.conf: missing required keys Matrix, Offset in section [Calibration]"));
    EXPECT_THAT(calibration_error_of(""), HasSubstr("missing required keys Method, Matrix, Offset, Gain"));
    // One key missing is one key.
    EXPECT_THAT(calibration_error_of("[Calibration]\nMethod=seed\nMatrix=1 0 0 0 1 0 0 0 1\nGain=1090\n"),
                HasSubstr("cal.conf: missing required key Offset in section [Calibration]"));
}

TEST(CalibrationFile, DuplicateKeyNamesKeyAndLine) {
    EXPECT_THAT(calibration_error_of(std::string(kValid) + "Offset=1 2 3\n"), HasSubstr("cal.conf:15: duplicate key 'Offset'"));
}

TEST(CalibrationFile, UnknownKeyNamesKeyAndLine) {
    EXPECT_THAT(calibration_error_of(with_line("Chip=", "Chipp=HMC5883L")),
                HasSubstr("cal.conf:7: unknown key 'Chipp' (known keys: Method, Matrix"));
}

TEST(CalibrationFile, KeyOutsideTheSectionIsRefused) {
    EXPECT_THAT(calibration_error_of("Method=seed\n"), HasSubstr("cal.conf:1: key 'Method' is outside any section"));
    EXPECT_THAT(calibration_error_of(std::string(kValid) + "[Other]\nMethod=seed\n"),
                HasSubstr("cal.conf:16: key 'Method' is in section [Other]"));
}

TEST(CalibrationFile, SyntaxErrorNamesTheLine) {
    EXPECT_THAT(calibration_error_of(with_line("Gain=", "Gain 1090")), HasSubstr("cal.conf:6: 'Gain 1090' is not a Key=value line, a [Section] header or a comment"));
}

TEST(CalibrationFile, IndentedContinuationLineIsAnErrorNotAValue) {
    // With multi-line values allowed inih would append this to Offset silently.
    EXPECT_THAT(calibration_error_of(with_line("Offset=", "Offset=1 2 3\n  4")), HasSubstr("cal.conf:6:"));
}

TEST(CalibrationFile, WrongNumberCountNamesKeyAndLine) {
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=1 0 0 0 1 0 0 0")),
                HasSubstr("cal.conf:4: Matrix: expected 9 numbers (3x3 row-major), got 8"));
    EXPECT_THAT(calibration_error_of(with_line("Offset=", "Offset=1 2")), HasSubstr("cal.conf:5: Offset: expected 3 numbers"));
    EXPECT_THAT(calibration_error_of(with_line("AxisAnglesDeg=", "AxisAnglesDeg=90 90")),
                HasSubstr("cal.conf:11: AxisAnglesDeg: expected 3 numbers"));
}

TEST(CalibrationFile, NonNumericAndNonFiniteValuesAreRefused) {
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=1 0 0 0 one 0 0 0 1")),
                HasSubstr("cal.conf:4: Matrix: value 5 'one' is not a finite number"));
    EXPECT_THAT(calibration_error_of(with_line("Offset=", "Offset=1 nan 3")), HasSubstr("Offset: value 2 'nan'"));
    EXPECT_THAT(calibration_error_of(with_line("Gain=", "Gain=inf")), HasSubstr("cal.conf:6: Gain: value 1 'inf'"));
    EXPECT_THAT(calibration_error_of(with_line("NoiseUT=", "NoiseUT=0.1x")), HasSubstr("cal.conf:13: NoiseUT"));
}

TEST(CalibrationFile, SingularMatrixIsRefused) {
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=1 0 0 0 1 0 1 0 0")),
                HasSubstr("cal.conf:4: Matrix: the matrix is singular or nearly so"));
}

// The accelerometer's matrix is refused when nearly singular, naming its smallest singular value.
TEST(CalibrationFile, ANearlySingularAccelerometerMatrixNamesItsSmallestSingularValue) {
    const std::string text = "[Calibration]\nMethod=six-face\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\nGain=1090\n"
                             "AccelChip=MPU6050\nAccelMatrix=1 0 0 0 0.25 0 0 0 2\nAccelOffsetG=0 0 0\n";
    EXPECT_THAT(calibration_error_of(text), HasSubstr("AccelMatrix: the matrix is singular or nearly so (smallest "
                                                       "singular value 0.25, minimum 0.5)"));
}

// Only a reflection (a negative determinant) is refused as one: a matrix that shrinks the
// readings (determinant 0.75 here) within the singular-value and entry limits is a correction.
TEST(CalibrationFile, AnAccelerometerMatrixThatShrinksIsTakenAndAReflectionIsNot) {
    const std::string base = "[Calibration]\nMethod=six-face\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\nGain=1090\n"
                             "AccelChip=MPU6050\nAccelOffsetG=0 0 0\n";
    const Calibration shrinking = parse_calibration(base + "AccelMatrix=1 0 0 0 0.5 0 0 0 1.5\n", "c");
    ASSERT_TRUE(shrinking.accel.has_value());
    EXPECT_DOUBLE_EQ(shrinking.accel->matrix.determinant(), 0.75);
    EXPECT_THAT(calibration_error_of(base + "AccelMatrix=1 0 0 0 1 0 0 0 -1\n"),
                HasSubstr("AccelMatrix: the matrix is a reflection (determinant < 0)"));
}

TEST(CalibrationFile, ImplausibleMatrixIsRefused) {
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=1 0 0 0 1 0 0 0 11")),
                HasSubstr("Matrix: the matrix has an entry of magnitude 11"));
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=5 0 0 0 5 0 0 0 0.2")),
                HasSubstr("condition number 25"));
}

TEST(CalibrationFile, ImplausibleOffsetIsRefused) {
    EXPECT_THAT(calibration_error_of(with_line("Offset=", "Offset=900 0 0")),
                HasSubstr("cal.conf:5: Offset: the offset (900 0 0 uT, magnitude 900.0 uT) exceeds"));
}

// Each limit holds at its value: a matrix whose condition number is exactly 20 (singular values
// 5, 5 and 0.25, binary fractions, so the ratio is exact), an entry of exactly 10, a smallest
// singular value of exactly 0.05 and an offset of exactly 800 uT are taken; a hair beyond each
// is refused.
TEST(CalibrationFile, TheMatrixAndOffsetLimitsHoldAtTheirValue) {
    EXPECT_DOUBLE_EQ(parse_calibration(with_line("Matrix=", "Matrix=5 0 0 0 5 0 0 0 0.25"), "c").matrix(2, 2), 0.25);
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=5.0001 0 0 0 5 0 0 0 0.25")),
                HasSubstr("condition number 20"));
    EXPECT_DOUBLE_EQ(parse_calibration(with_line("Matrix=", "Matrix=10 0 0 0 10 0 0 0 1"), "c").matrix(0, 0), 10.0);
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=10.001 0 0 0 10 0 0 0 1")),
                HasSubstr("an entry of magnitude 10.001"));
    // The smallest singular value may be 0.05 (a diagonal matrix's own entries), not under it.
    EXPECT_DOUBLE_EQ(parse_calibration(with_line("Matrix=", "Matrix=0.05 0 0 0 0.05 0 0 0 0.05"), "c").matrix(1, 1), 0.05);
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=0.05 0 0 0 0.05 0 0 0 0.0499999")),
                HasSubstr("the matrix is singular or nearly so (smallest singular value 0.0499999, minimum 0.05)"));
    EXPECT_DOUBLE_EQ(parse_calibration(with_line("Offset=", "Offset=0 -800 0"), "c").offset_ut.y(), -800.0);
    EXPECT_THAT(calibration_error_of(with_line("Offset=", "Offset=0 -800.01 0")),
                HasSubstr("magnitude 800.0 uT) exceeds"));
}

TEST(CalibrationFile, BadGainMethodAndQualityAreRefused) {
    EXPECT_THAT(calibration_error_of(with_line("Gain=", "Gain=-1090")), HasSubstr("cal.conf:6: Gain: -1090 is outside 10 to 100000 LSB per gauss: not a plausible gain"));
    EXPECT_THAT(calibration_error_of(with_line("Method=", "Method=magneto")),
                HasSubstr("cal.conf:3: Method: unknown method 'magneto' (expected one of identity, seed, six-face, "
                          "ellipsoid, hybrid, gravity)"));
    EXPECT_THAT(calibration_error_of(with_line("Samples=", "Samples=12.5")), HasSubstr("cal.conf:14: Samples: 12.5 is not a whole number of samples"));
    EXPECT_THAT(calibration_error_of(with_line("NoiseUT=", "NoiseUT=-0.1")), HasSubstr("NoiseUT: -0.1 is outside 0 to 100 uT: not a plausible noise"));
    EXPECT_THAT(calibration_error_of(with_line("AxisAnglesDeg=", "AxisAnglesDeg=90 190 90")),
                HasSubstr("AxisAnglesDeg: value 2 (190) is outside 0 to 180 degrees"));
    // Every one of the three is checked, the first and the last too.
    EXPECT_THAT(calibration_error_of(with_line("AxisAnglesDeg=", "AxisAnglesDeg=-1 90 90")),
                HasSubstr("AxisAnglesDeg: value 1 (-1) is outside 0 to 180 degrees"));
    EXPECT_THAT(calibration_error_of(with_line("AxisAnglesDeg=", "AxisAnglesDeg=90 90 181")),
                HasSubstr("AxisAnglesDeg: value 3 (181) is outside 0 to 180 degrees"));
}

// The chip is read, not left at the default (the HMC5883L, which kValid names).
TEST(CalibrationFile, TheChipNamedIsTheChipRead) {
    EXPECT_EQ(parse_calibration(with_line("Chip=", "Chip=QMC5883L"), "cal.conf").chip, ChipModel::Qmc5883l);
    EXPECT_EQ(parse_calibration(with_line("Chip=", "Chip=qmc5883l"), "cal.conf").chip, ChipModel::Qmc5883l);
}

TEST(CalibrationFile, FirstErrorIsReported) {
    std::string text = with_line("Method=", "Method=bogus");
    text = text.replace(text.find("Gain=1090"), 9, "Gain=zero");
    EXPECT_THAT(calibration_error_of(text), HasSubstr("cal.conf:3: Method"));
}

// inih (which this parser used) split a line longer than its buffer and read the rest as a
// new line, so a 64 KiB comment could carry a mirrored Matrix=. Now the line is refused whole.
TEST(CalibrationFile, ALongCommentCannotCarryAHiddenKey) {
    const std::string hidden = "# " + std::string(64 * 1024, ' ') + "Matrix=-1 0 0 0 1 0 0 0 1\n";
    const std::string text = std::string(kValid) + hidden;
    try {
        parse_calibration(text, "c.conf");
        FAIL() << "accepted a 64 KiB line";
    } catch (const ParseError& e) {
        EXPECT_THAT(e.what(), HasSubstr("c.conf:"));
        EXPECT_THAT(e.what(), HasSubstr("bytes long; at most 4096 are allowed"));
    }
}

// Calibrations that would load but give wrong headings (issue: implausible calibrations).
TEST(CalibrationFile, AReflectionIsRefusedBecauseItMirrorsTheHeading) {
    EXPECT_THAT(calibration_error_of(with_line("Matrix=", "Matrix=-1 0 0 0 1 0 0 0 1")),
                HasSubstr("cal.conf:4: Matrix: the matrix is a reflection (determinant -1 < 0): it would mirror the "
                          "heading"));
    EXPECT_THROW(validate_calibration_values(-Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()), ParseError);
}

// An entry of 10 is the most a plausible matrix holds (a tenth of the field's size read); more
// is refused naming the entry.
TEST(CalibrationFile, MatrixEntriesUpToTenAreTakenBeyondAreRefused) {
    EXPECT_NO_THROW(validate_calibration_values(10.0 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()));
    EXPECT_THAT([] { validate_calibration_values(10.001 * Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()); },
                ::testing::ThrowsMessage<ParseError>(HasSubstr("an entry of magnitude 10.001; entries beyond 10")));
}

TEST(CalibrationFile, IdentityMeansTheIdentityMatrixAndNoOffset) {
    const std::string identity_method = with_line("Method=", "Method=identity");
    EXPECT_THAT(calibration_error_of(identity_method), HasSubstr("cal.conf: Method is identity but the matrix or offset is not"));
    std::string clean = "[Calibration]\nMethod=identity\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\nGain=1090\n";
    EXPECT_EQ(parse_calibration(clean, "c").method, CalibrationMethod::Identity);
    // Either alone is enough to refuse it: an offset with the identity matrix, a matrix with no offset.
    const std::string offset_only = "[Calibration]\nMethod=identity\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 5\nGain=1090\n";
    EXPECT_THAT(calibration_error_of(offset_only), HasSubstr("Method is identity but the matrix or offset is not"));
    const std::string matrix_only = "[Calibration]\nMethod=identity\nMatrix=1 0 0 0 1.5 0 0 0 1\nOffset=0 0 0\nGain=1090\n";
    EXPECT_THAT(calibration_error_of(matrix_only), HasSubstr("Method is identity but the matrix or offset is not"));
}

TEST(CalibrationFile, AGainFarFromAnyChipsIsRefused) {
    EXPECT_THAT(calibration_error_of(with_line("Gain=", "Gain=1e-300")),
                HasSubstr("cal.conf:6: Gain: 1e-300 is outside 10 to 100000 LSB per gauss: not a plausible gain"));
    EXPECT_THAT(calibration_error_of(with_line("Gain=", "Gain=200000")), HasSubstr("not a plausible gain"));
    EXPECT_EQ(parse_calibration(with_line("Gain=", "Gain=12000"), "c").gain_lsb_per_gauss, 12000.0);
}

// MeanFieldUT had no range: SetCalibration's details MeanFieldUT=1e-300 made the disturbance
// 5e303 and the state disturbed forever. Every numeric key has a range (kCalibrationValueRanges),
// checked in the file and in SetCalibration's details alike.
TEST(CalibrationFile, AMeanFieldFarFromAnyEarthsIsRefused) {
    EXPECT_THAT(calibration_error_of(with_line("MeanFieldUT=", "MeanFieldUT=1e-300")),
                HasSubstr("cal.conf:10: MeanFieldUT: 1e-300 is outside 1 to 1000 uT (or 0: not measured): not a "
                          "plausible mean field strength"));
    EXPECT_THAT(calibration_error_of(with_line("MeanFieldUT=", "MeanFieldUT=5000")),
                HasSubstr("MeanFieldUT: 5000 is outside 1 to 1000 uT"));
    EXPECT_EQ(parse_calibration(with_line("MeanFieldUT=", "MeanFieldUT=0"), "c").quality.mean_field_ut, 0.0)
        << "0: not measured (SetCalibration without quality figures, the identity)";
    EXPECT_EQ(parse_calibration(with_line("MeanFieldUT=", "MeanFieldUT=22.5"), "c").quality.mean_field_ut, 22.5);
    const std::vector<double> matrix{1, 0, 0, 0, 1, 0, 0, 0, 1};
    const std::vector<double> offset{0, 0, 0};
    const std::vector<CalibrationKey> keys{{"MeanFieldUT", "1e-300"}};
    EXPECT_THAT([&] { calibration_from_parts(matrix, offset, "six-face", keys); },
                ::testing::ThrowsMessage<ParseError>(HasSubstr("MeanFieldUT: 1e-300 is outside 1 to 1000 uT")));
}

// Each key of the table, just outside its range, in the file and through SetCalibration's
// parts: refused naming the key, the value and the range; its bounds themselves are taken.
TEST(CalibrationFile, EveryNumericKeyIsCheckedAgainstItsRange) {
    const std::vector<double> matrix{1, 0, 0, 0, 1, 0, 0, 0, 1};
    const std::vector<double> offset{1, 2, 3};
    const std::string accel = "AccelChip=MPU6050\nAccelMatrix=1 0 0 0 1 0 0 0 1\nAccelOffsetG=0 0 0\n";
    for (const CalibrationValueRange& range : kCalibrationValueRanges) {
        SCOPED_TRACE(std::string(range.key));
        const bool triple = range.key == "AxisAnglesDeg" || range.key == "MountRotationDeg" || range.key == "GyroBias";
        const auto value_text = [&](double v) {
            return triple ? fmt::format("{} {} {}", range.key == "AxisAnglesDeg" ? 90.0 : 0.0, v,
                                        range.key == "AxisAnglesDeg" ? 90.0 : 0.0)
                          : fmt::format("{}", v);
        };
        // What else the key needs beside it (a place, an accelerometer).
        std::string companions;
        if (range.key == "Latitude") companions = "Longitude=4\n";
        if (range.key == "Longitude" || range.key == "AltitudeKm") companions = "Latitude=52\n";
        if (range.key == "AltitudeKm") companions += "Longitude=4\n";
        if (range.key == "AccelExpectedTiltErrorDeg") companions = accel;
        if (range.key == "GyroBias") companions = "GyroChip=MPU6050\nGyroBiasTemperatureC=25\n";
        if (range.key == "GyroBiasTemperatureC") companions = "GyroChip=MPU6050\nGyroBias=0 0 0\n";
        const auto file_with = [&](double v) {
            std::string text = "[Calibration]\nMethod=six-face\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=1 2 3\n" + companions;
            if (range.key != "Gain") text += "Gain=1090\n";
            return text + fmt::format("{}={}\n", range.key, value_text(v));
        };
        const double beyond = range.high + std::max(1.0, std::abs(range.high));
        const std::string range_text = fmt::format("is outside {} to {} {}", range.low, range.high, range.unit);
        EXPECT_THAT(calibration_error_of(file_with(beyond)),
                    AllOf(HasSubstr(fmt::format("{}: ", range.key)), HasSubstr(fmt::format("{}", beyond)),
                          HasSubstr(range_text)));
        // Below the range (for a figure where 0 means "not measured": between 0 and the range).
        const double below = range.zero_means_unknown ? range.low / 2 : range.low - std::max(1.0, std::abs(range.low));
        EXPECT_THAT(calibration_error_of(file_with(below)), HasSubstr(range_text));
        EXPECT_NO_THROW(parse_calibration(file_with(range.low), "c"));
        EXPECT_NO_THROW(parse_calibration(file_with(range.high), "c"));
        if (range.key == "Gain") continue;  // not the caller's to set
        std::vector<CalibrationKey> keys;
        for (const IniEntry& entry : parse_ini(companions, "companions")) keys.push_back({std::string(entry.key), std::string(entry.value)});
        keys.push_back({std::string(range.key), value_text(beyond)});
        EXPECT_THAT([&] { calibration_from_parts(matrix, offset, "six-face", keys); },
                    ::testing::ThrowsMessage<ParseError>(AllOf(HasSubstr(fmt::format("{}: ", range.key)), HasSubstr(range_text))));
    }
}

// SetCalibration builds its calibration with the file's rules, from parts and file keys.
TEST(CalibrationFile, FromPartsUsesTheFileRulesAndTakesTheDetailsBack) {
    Calibration cal = parse_calibration(kValid, "c");
    const std::vector<double> matrix{1.01, 0.02, -0.01, 0, 0.98, 0.03, 0.001, 0, 1.05};
    const std::vector<double> offset{12.5, -3.25, 40};
    const Calibration back = calibration_from_parts(matrix, offset, "six-face", calibration_detail_keys(cal));
    EXPECT_EQ(back.matrix, cal.matrix);
    EXPECT_EQ(back.offset_ut, cal.offset_ut);
    EXPECT_EQ(back.method, CalibrationMethod::SixFace);
    EXPECT_EQ(back.date, "2026-12-13T16:00:00Z");
    EXPECT_EQ(back.quality.field_spread_percent, 0.42);
    EXPECT_EQ(back.quality.sample_count, 1200);
    EXPECT_EQ(back.quality.axis_angles_deg, cal.quality.axis_angles_deg);

    auto error_of = [&](std::vector<double> m, std::vector<double> o, const char* method,
                        std::vector<CalibrationKey> keys) -> std::string {
        try {
            calibration_from_parts(m, o, method, keys);
        } catch (const ParseError& e) {
            return e.what();
        }
        return "(accepted)";
    };
    EXPECT_EQ(error_of({1, 0, 0}, offset, "seed", {}), "the matrix needs 9 numbers (row-major), got 3");
    EXPECT_EQ(error_of(matrix, {1}, "seed", {}), "the offset needs 3 numbers (uT), got 1");
    EXPECT_THAT(error_of(matrix, offset, "magneto", {}), HasSubstr("unknown method 'magneto'"));
    EXPECT_THAT(error_of(matrix, offset, "seed", {{"Gain", "230"}}), HasSubstr("Gain is not the caller's to set"));
    EXPECT_THAT(error_of(matrix, offset, "seed", {{"Chip", "HMC5883L"}}), HasSubstr("Chip is not the caller's to set"));
    EXPECT_THAT(error_of(matrix, offset, "seed", {{"NoiseUT", "-1"}}), HasSubstr("NoiseUT: -1 is outside 0 to 100 uT"));
    EXPECT_THAT(error_of(matrix, offset, "seed", {{"Matrix", "1 0 0 0 1 0 0 0 1"}}), HasSubstr("duplicate key 'Matrix'"));
    EXPECT_THAT(error_of(matrix, offset, "seed", {{"Colour", "red"}}), HasSubstr("unknown key 'Colour'"));
    EXPECT_THAT(error_of({-1, 0, 0, 0, 1, 0, 0, 0, 1}, offset, "seed", {}), HasSubstr("reflection"));
    EXPECT_THAT(error_of(matrix, offset, "identity", {}), HasSubstr("Method is identity but"));
}

TEST(CalibrationFile, ValidateValuesIsUsableOnItsOwn) {
    EXPECT_NO_THROW(validate_calibration_values(Eigen::Matrix3d::Identity(), Eigen::Vector3d(10, 20, -30)));
    EXPECT_NO_THROW(validate_calibration_values(Eigen::Vector3d(-1, -1, 1).asDiagonal().toDenseMatrix(),
                                                Eigen::Vector3d::Zero()))
        << "a rotation by 180 degrees about z is a proper rotation";
    EXPECT_THROW(validate_calibration_values(Eigen::Matrix3d::Zero(), Eigen::Vector3d::Zero()), ParseError);
    Eigen::Matrix3d nan_matrix = Eigen::Matrix3d::Identity();
    nan_matrix(1, 1) = std::nan("");
    EXPECT_THROW(validate_calibration_values(nan_matrix, Eigen::Vector3d::Zero()), ParseError);
    EXPECT_THROW(validate_calibration_values(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, INFINITY)), ParseError);
}

// Found by the D-Bus fuzz target (tests/fuzz/dbus_arguments/date_with_trailing_space.txt):
// Date was free text. A trailing space was trimmed when the file was read back, so the
// calibration changed on its way through the file; and a line break, which a D-Bus string
// can carry, wrote a key of its own into the file SetCalibration saves.
TEST(CalibrationFile, DateIsAUtcTimeAndNothingElse) {
    EXPECT_THAT(calibration_error_of(with_line("Date=", "Date=yesterday")), HasSubstr("cal.conf:8: Date: 'yesterday' is not a UTC time"));
    EXPECT_THAT(calibration_error_of(with_line("Date=", "Date=2026-13-13T16:00:00Z")), HasSubstr("is not a UTC time"));
    const std::vector<double> m{1, 0, 0, 0, 1, 0, 0, 0, 1};
    const std::vector<double> o{0, 0, 0};
    const auto from_parts_error = [&](const std::string& date) {
        const std::vector<CalibrationKey> keys{{"Date", date}};
        try {
            calibration_from_parts(m, o, "six-face", keys);
        } catch (const ParseError& e) {
            return std::string(e.what());
        }
        return std::string("taken");
    };
    EXPECT_THAT(from_parts_error("2026-12-13T16:00:00Z "), HasSubstr("is not a UTC time"));
    EXPECT_THAT(from_parts_error("2026-12-13T16:00:00Z\nMatrix=-1 0 0 0 1 0 0 0 1"),
                HasSubstr("'2026-12-13T16:00:00Z\\x0aMatrix=-1 0 0 0 1 0 0 0 1' is not a UTC time"));
    EXPECT_EQ(from_parts_error("2026-12-13T16:00:00Z"), "taken");
}

constexpr const char* kGyroKeys = "GyroChip=MPU6500\nGyroBias=1.25 -3.5 0.0625\nGyroBiasTemperatureC=31.5\n";

TEST(CalibrationFile, TheGyroscopesBiasIsReadWithItsChipAndTemperature) {
    const Calibration cal = parse_calibration(std::string(kValid) + kGyroKeys, "cal.conf");
    ASSERT_TRUE(cal.gyro_bias.has_value());
    EXPECT_EQ(cal.gyro_bias->model, AccelModel::Mpu6500);
    EXPECT_EQ(cal.gyro_bias->bias_dps, Eigen::Vector3d(1.25, -3.5, 0.0625)) << "x y z in the chip's axes, as written";
    EXPECT_EQ(cal.gyro_bias->temperature_c, 31.5);
    EXPECT_FALSE(cal.accel.has_value()) << "a gyroscope bias needs no accelerometer calibration beside it";
}

TEST(CalibrationFile, TheGyroscopesBiasRoundTripsExactlyBesideTheAccelerometers) {
    Calibration cal;
    cal.method = CalibrationMethod::Hybrid;
    cal.accel = AccelCalibration{};
    cal.accel->model = AccelModel::Mpu6050;
    cal.accel->offset_g = Eigen::Vector3d(0.01, -0.02, 0.03);
    cal.gyro_bias = GyroBias{.model = AccelModel::Mpu9250,
                             .bias_dps = Eigen::Vector3d(1.0 / 3.0, -19.999999999999996, 2e-9),
                             .temperature_c = 26.123456789012344};
    const std::string text = format_calibration(cal);
    EXPECT_THAT(text, HasSubstr("GyroChip=MPU9250\nGyroBias=0.3333333333333333 -19.999999999999996 2e-09\n"
                                "GyroBiasTemperatureC=26.123456789012344\n"));
    EXPECT_THAT(text, HasSubstr("#   GyroBias            the gyroscope's mean reading while the board was held still"));
    const Calibration back = parse_calibration(text, "formatted");
    ASSERT_TRUE(back.gyro_bias.has_value());
    EXPECT_EQ(back.gyro_bias->model, AccelModel::Mpu9250);
    EXPECT_EQ(back.gyro_bias->bias_dps, cal.gyro_bias->bias_dps);  // bit-exact
    EXPECT_EQ(back.gyro_bias->temperature_c, cal.gyro_bias->temperature_c);
    ASSERT_TRUE(back.accel.has_value());
    EXPECT_EQ(back.accel->offset_g, cal.accel->offset_g);
    // The accelerometer's matrix too, every entry in its place (a fit's is lower triangular).
    Calibration lower = cal;
    lower.accel->matrix << 1.02, 0.0, 0.0, 0.015, 0.98, 0.0, -0.01, 0.02, 1.01;
    EXPECT_EQ(parse_calibration(format_calibration(lower), "formatted").accel->matrix, lower.accel->matrix);
    // SetCalibration's details carry it too, and rebuild the same calibration.
    const std::vector<double> matrix{1, 0, 0, 0, 1, 0, 0, 0, 1};
    const std::vector<double> offset{0, 0, 0};
    const Calibration rebuilt = calibration_from_parts(matrix, offset, "hybrid", calibration_detail_keys(cal));
    ASSERT_TRUE(rebuilt.gyro_bias.has_value());
    EXPECT_EQ(rebuilt.gyro_bias->bias_dps, cal.gyro_bias->bias_dps);
    EXPECT_EQ(rebuilt.gyro_bias->temperature_c, cal.gyro_bias->temperature_c);
    EXPECT_EQ(format_calibration(Calibration{}).find("GyroBias="), std::string::npos) << "none: no keys written";
}

TEST(CalibrationFile, ABadGyroscopeBiasIsRefusedNamingTheKeyAndTheValue) {
    const auto error_with = [](const std::string& gyro_lines) {
        return calibration_error_of(std::string(kValid) + gyro_lines);
    };
    EXPECT_THAT(error_with("GyroBias=1 2 3\n"),
                HasSubstr("cal.conf: a gyroscope bias needs GyroChip, GyroBias and GyroBiasTemperatureC together"));
    EXPECT_THAT(error_with("GyroChip=MPU6050\nGyroBias=1 2 3\n"), HasSubstr("needs GyroChip, GyroBias and "
                                                                         "GyroBiasTemperatureC together"));
    EXPECT_THAT(error_with("GyroChip=ADXL345\nGyroBias=1 2 3\nGyroBiasTemperatureC=25\n"),
                HasSubstr("cal.conf:15: GyroChip: the ADXL345 has no gyroscope"));
    EXPECT_THAT(error_with("GyroChip=L3G4200D\nGyroBias=1 2 3\nGyroBiasTemperatureC=25\n"),
                HasSubstr("GyroChip: unknown inertial chip 'L3G4200D' (known: MPU6050, MPU6500, MPU9250, ADXL345)"));
    EXPECT_THAT(error_with("GyroChip=MPU6050\nGyroBias=1 60 3\nGyroBiasTemperatureC=25\n"),
                HasSubstr("cal.conf:16: GyroBias: value 2 (60) is outside -50 to 50 deg/s: not a plausible gyroscope "
                          "bias"));
    EXPECT_THAT(error_with("GyroChip=MPU6050\nGyroBias=1 nan 3\nGyroBiasTemperatureC=25\n"),
                HasSubstr("GyroBias: value 2 'nan' is not a finite number"));
    EXPECT_THAT(error_with("GyroChip=MPU6050\nGyroBias=1 2\nGyroBiasTemperatureC=25\n"),
                HasSubstr("GyroBias: expected 3 numbers (x y z in deg/s, the chip's axes), got 2"));
    EXPECT_THAT(error_with("GyroChip=MPU6050\nGyroBias=1 2 3\nGyroBiasTemperatureC=120\n"),
                HasSubstr("cal.conf:17: GyroBiasTemperatureC: 120 is outside -40 to 85 C: not a plausible chip "
                          "temperature"));
    EXPECT_THAT(error_with("GyroChip=MPU6050\nGyroBias=1 2 3\nGyroBiasTemperatureC=inf\n"),
                HasSubstr("GyroBiasTemperatureC: value 1 'inf' is not a finite number"));
}

}  // namespace
}  // namespace magcald

namespace magcald {
namespace {

// The accelerometer's offset may reach 0.5 g and no further (its own limit, not in the range
// table: it is a vector's length).
TEST(CalibrationFileAccel, AnOffsetOfExactlyHalfAGIsTakenAndMoreIsRefused) {
    const auto file_with_offset = [](const std::string& offset) {
        return "[Calibration]\nMethod=six-face\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=1 2 3\nGain=1090\n"
               "AccelChip=MPU6050\nAccelMatrix=1 0 0 0 1 0 0 0 1\nAccelOffsetG=" + offset + "\n";
    };
    const Calibration at = parse_calibration(file_with_offset("0.3 0.4 0"), "cal.conf");
    ASSERT_TRUE(at.accel);
    EXPECT_NEAR(at.accel->offset_g.norm(), 0.5, 1e-12);
    EXPECT_THAT(calibration_error_of(file_with_offset("0.3 0.4 0.01")),
                HasSubstr("an offset of 0.500 g is not a plausible zero-g offset (at most 0.5 g)"));
}

}  // namespace
}  // namespace magcald
