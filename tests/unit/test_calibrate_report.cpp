#include "magcald/cli/calibrate_report.hpp"
#include "magcald/core/fit_quality.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace magcald::cli {
namespace {

Calibration with_quality(double spread_percent, double vertical_ut = -45.32, double field_ut = 50.0) {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    cal.quality.field_spread_percent = spread_percent;
    cal.quality.mean_field_ut = field_ut;
    cal.quality.vertical_field_ut = vertical_ut;
    cal.quality.noise_ut = 0.18;
    cal.quality.sample_count = 2000;
    return cal;
}

// As a fit leaves it: its own uncertainty, then the estimate finished over no face rows.
Calibration fitted(double spread_percent, double uncertainty_deg = 0.0) {
    Calibration cal = with_quality(spread_percent);
    cal.quality.expected_heading_error_deg = uncertainty_deg;
    finish_heading_error_estimate(cal, Samples{}, std::nullopt);
    return cal;
}

TEST(CalibrateVerdict, ASmallFieldSpreadIsGood) {
    const auto v = judge_calibration(fitted(0.5));
    EXPECT_EQ(v.level, Verdict::Level::Good);
    EXPECT_NEAR(v.predicted_heading_rms_deg, 0.199, 0.002);  // sqrt(0.5 %^2 - 0.36 %^2) rad in degrees
    EXPECT_NEAR(v.horizontal_field_ut, 21.13, 0.05);  // 50 uT at 65 degrees
    EXPECT_NEAR(v.jitter_deg, 0.49, 0.01);
}

TEST(CalibrateVerdict, NoiseAloneDoesNotCountAsDistortion) {
    EXPECT_DOUBLE_EQ(judge_calibration(fitted(0.3)).distortion_heading_rms_deg, 0.0);
}

// The spread cannot show every error (a fit uncertain along the vertical, say): the fit's own
// uncertainty is added to it, as an independent error, and the verdict follows the sum.
TEST(CalibrateVerdict, TheFitsOwnUncertaintyCountsTowardTheEstimateAndTheVerdict) {
    auto v = judge_calibration(fitted(0.5, 0.3));  // distortion 0.199 deg
    EXPECT_NEAR(v.predicted_heading_rms_deg, std::hypot(0.199, 0.3), 0.002);
    ASSERT_FALSE(v.reasons.empty());
    EXPECT_EQ(v.reasons.front(),
              "Expected heading error about 0.36 degrees RMS: 0.30 from the fit's own uncertainty, 0.20 from the "
              "corrected field strength varying by 0.50 %, under 0.01 from the faces' circles disagreeing.");
    EXPECT_EQ(judge_calibration(fitted(0.5, 2.0)).level, Verdict::Level::Acceptable);  // small spread, yet unsure
    EXPECT_EQ(judge_calibration(fitted(0.5, 3.5)).level, Verdict::Level::Redo);
}

// A calibration read back from its file has only the total: the verdict follows it and says so.
TEST(CalibrateVerdict, ACalibrationFromItsFileIsJudgedByItsRecordedEstimate) {
    Calibration cal = with_quality(0.5);
    cal.quality.expected_heading_error_deg = 1.7;
    const auto v = judge_calibration(cal);
    EXPECT_EQ(v.level, Verdict::Level::Acceptable);
    EXPECT_DOUBLE_EQ(v.predicted_heading_rms_deg, 1.7);
    ASSERT_FALSE(v.reasons.empty());
    EXPECT_EQ(v.reasons.front(), "The calibration expects about 1.70 degrees of heading error (RMS over level headings).");
}

TEST(CalibrateVerdict, NeverAbout0_00) {
    EXPECT_EQ(format_heading_error(0.0), "under 0.01");
    EXPECT_EQ(format_heading_error(0.0049), "under 0.01");
    EXPECT_EQ(format_heading_error(0.005), "0.01");
    EXPECT_EQ(format_heading_error(1.234), "1.23");
    EXPECT_EQ(format_heading_error(std::numeric_limits<double>::infinity()), "unknown");
    const Calibration cal = with_quality(0.3);  // spread all noise, no uncertainty recorded
    const std::string report = format_report(cal, judge_calibration(cal));
    EXPECT_EQ(report.find(" 0.00 degrees"), std::string::npos) << report;
    EXPECT_EQ(report.find("leaves 0.00"), std::string::npos) << report;
    EXPECT_EQ(report.find("about 0.00"), std::string::npos) << report;
    EXPECT_NE(report.find("Heading:       under 0.01 deg RMS error expected"), std::string::npos) << report;
    EXPECT_EQ(about_heading_error(0.42), "about 0.42");
    EXPECT_EQ(about_heading_error(0.001), "under 0.01");
}

TEST(CalibrateVerdict, TheSpreadOfAFivePercentGainMismatchIsAcceptable) {
    // 5 % X/Y mismatch: |H| varies +-2.5 %, about 1.8 % RMS, heading error about 1 degree RMS.
    const auto v = judge_calibration(fitted(3.0));
    EXPECT_EQ(v.level, Verdict::Level::Acceptable);
    EXPECT_GT(v.reasons.size(), 1u);
}

TEST(CalibrateVerdict, TheEllipsoidNeedsNoVerticalButNamesTheTiltItCannotSee) {
    Calibration cal = with_quality(0.5, /*vertical_ut=*/0.0);  // no gravity reference: no vertical
    cal.method = CalibrationMethod::Ellipsoid;
    cal.quality.coverage_percent = 91;
    cal.quality.rejected_count = 3;
    cal.quality.expected_heading_error_deg = 0.04;
    finish_heading_error_estimate(cal, Samples{}, std::nullopt);
    const auto v = judge_calibration(cal);
    EXPECT_EQ(v.level, Verdict::Level::Good);
    EXPECT_NEAR(v.horizontal_field_ut, 25.0, 0.01) << "50 uT at the assumed 60 degrees";
    ASSERT_EQ(v.reasons.size(), 2u);
    EXPECT_EQ(v.reasons[0].find("faces"), std::string::npos) << "no faces to disagree: " << v.reasons[0];
    EXPECT_NE(v.reasons[1].find("a tilt of e degrees costs about e tan(inclination) degrees"), std::string::npos);
    const std::string report = format_report(cal, v);
    EXPECT_NE(report.find("Field:         50.00 uT (no gravity reference: the vertical is unknown)"), std::string::npos)
        << report;
    EXPECT_NE(report.find("Coverage:      91 % of the direction sphere, 3 readings rejected, 0.04 deg"), std::string::npos);
    EXPECT_EQ(report.find("Mounting:"), std::string::npos);

    cal.method = CalibrationMethod::SixFace;  // the same figures from a face method: the vertical is required
    EXPECT_EQ(judge_calibration(cal).level, Verdict::Level::Redo);
}

TEST(CalibrateVerdict, HybridReportsTheMountingRotation) {
    Calibration cal = with_quality(0.4);
    cal.method = CalibrationMethod::Hybrid;
    cal.quality.mount_rotation_deg = {0.6, -0.8, 0.0};
    const std::string report = format_report(cal, judge_calibration(cal));
    EXPECT_NE(report.find("Mounting:      the sensor is turned 1.00 deg in the body (rotation vector 0.60 -0.80 0.00 deg)"),
              std::string::npos)
        << report;
}

// Issue 26: a fit that turns the sensor over (a half turn in the body) with the vertical field
// up is what a mirrored calibration looks like north of the magnetic equator. Without the place
// to check the sign it is not GOOD: the verdict says what it suspects and how to check it.
TEST(CalibrateVerdict, TurnedOverWithTheVerticalUpAndNoPlaceIsRedoAndSaysHowToCheck) {
    Calibration cal = fitted(0.4);
    cal.method = CalibrationMethod::Hybrid;
    cal.quality.vertical_field_ut = 45.32;
    cal.quality.mount_rotation_deg = {1.0, 179.0, -0.5};
    const Verdict v = judge_calibration(cal);
    EXPECT_EQ(v.level, Verdict::Level::Redo);
    ASSERT_EQ(v.reasons.size(), 1u);
    EXPECT_NE(v.reasons[0].find("turned 179 degrees in the body and the vertical field points up"), std::string::npos)
        << v.reasons[0];
    EXPECT_NE(v.reasons[0].find("Give the place (--latitude and --longitude"), std::string::npos) << v.reasons[0];

    Calibration down = cal;  // an upside-down board north of the equator: the field dips down
    down.quality.vertical_field_ut = -45.32;
    EXPECT_EQ(judge_calibration(down).level, Verdict::Level::Good);
    Calibration tilted = cal;  // a board mounted at 30 degrees: only the up-field's own warning
    tilted.quality.mount_rotation_deg = {30.0, 0.0, 0.0};
    const Verdict t = judge_calibration(tilted);
    EXPECT_EQ(t.level, Verdict::Level::Good);
    ASSERT_EQ(t.reasons.size(), 2u);
    EXPECT_NE(t.reasons[1].find("points up in the corrected readings"), std::string::npos) << t.reasons[1];
    Calibration known = cal;  // with the place the sign is checked instead (here: agrees, south)
    known.quality.estimate_parts.vertical_sign = Quality::EstimateParts::VerticalSign::Agrees;
    EXPECT_EQ(judge_calibration(known).level, Verdict::Level::Good);
}

TEST(CalibrateVerdict, ALargeSpreadMeansRedo) {
    EXPECT_EQ(judge_calibration(fitted(8.0)).level, Verdict::Level::Redo);
}

TEST(CalibrateVerdict, AWeakVerticalFieldMeansRedoAndSaysWhy) {
    const auto v = judge_calibration(with_quality(0.4, -4.0));
    EXPECT_EQ(v.level, Verdict::Level::Redo);
    ASSERT_FALSE(v.reasons.empty());
    EXPECT_NE(v.reasons.front().find("vertical"), std::string::npos);
}

TEST(CalibrateVerdict, SkewedAxesPointToAMislabelledFace) {
    auto cal = with_quality(0.4);
    cal.quality.axis_angles_deg = {90.5, 62.0, 89.0};
    const auto v = judge_calibration(cal);
    EXPECT_EQ(v.level, Verdict::Level::Redo);
    EXPECT_NE(v.reasons.front().find("wrong side up"), std::string::npos);
}

TEST(CalibrateVerdict, ReportShowsMatrixOffsetAndVerdict) {
    auto cal = with_quality(0.5);
    cal.offset_ut = {9.25, -4.5, 2.75};
    const std::string text = format_report(cal, judge_calibration(cal));
    EXPECT_NE(text.find("9.250 -4.500 2.750"), std::string::npos) << text;
    EXPECT_NE(text.find("GOOD"), std::string::npos) << text;
    EXPECT_NE(text.find("[  1.00000   0.00000   0.00000]"), std::string::npos) << text;
}

}  // namespace
}  // namespace magcald::cli
