#include "magcald/core/fit.hpp"
#include "magcald/core/units.hpp"
#include "test_fit_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace magcald;
using magcald::test::FaceTilts;
using magcald::test::level_heading_error;
using magcald::test::random_model;
using magcald::test::random_tilts;
using magcald::test::record_seed;
using magcald::test::record_whole_turns;

TEST(FitSixFace, RemovesAllLinearErrorsFromWholeTurns) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const sim::SensorModel model = random_model(seed);
        sim::SensorModel recorder = model;
        const Calibration cal = fit_six_face(record_whole_turns(recorder, 72));
        EXPECT_EQ(cal.method, CalibrationMethod::SixFace);
        // What is left is the noise's (72 readings a face at 2 counts): 0.07-0.19 degrees over
        // these seeds on amd64; seed 1 gives 0.21 on aarch64 and armhf (tools/cross-test.sh),
        // whose libm turns the same seed into other readings. A quarter above the worst seen.
        EXPECT_LT(level_heading_error(cal, model).rms_deg, 0.25) << "seed " << seed;
        EXPECT_LT(cal.quality.field_spread_percent, 0.5);
        EXPECT_EQ(cal.quality.sample_count, 6 * 72);
        // Residuals in two directions of each of 72 readings on 6 faces, 8 unknowns per face:
        // 6 (2 * 72 - 8) degrees of freedom, relative standard error 1/sqrt(2 dof) = 2.5 %; four.
        const double noise_ut = std::hypot(2.0, 0.2887) * 100.0 / 1090.0;
        EXPECT_NEAR(cal.quality.noise_ut, noise_ut, 4.0 * noise_ut / std::sqrt(2.0 * 6 * (2 * 72 - 8))) << "seed " << seed;
    }
}

TEST(FitSixFace, OffsetMatchesTruthAndCorrectedFieldKeepsItsSize) {
    const sim::SensorModel model = random_model(11, 72.0, 0.0);
    sim::SensorModel recorder = model;
    const Calibration cal = fit_six_face(record_whole_turns(recorder, 72));
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 0.02) << cal.offset_ut.transpose();
    // One common scale: the corrected field is the true field times the mean column length of
    // the sensor's distortion A, and so is the vertical field. Only whole-count rounding (0.29
    // count, 0.026 uT per reading) blurs it: a thousandth of the field is many times that.
    const Eigen::Matrix3d& a = model.errors().distortion;
    const double mean_column = (a.col(0).norm() + a.col(1).norm() + a.col(2).norm()) / 3.0;
    EXPECT_NEAR(cal.quality.mean_field_ut, 50.0 * mean_column, 0.05);
    EXPECT_NEAR(cal.quality.vertical_field_ut, model.field().vertical_ut() * mean_column, 0.05);
}

TEST(FitSixFace, AxisLinesOffsetIgnoresTiltedSurfacesMidpointsDoNot) {
    // Tilting a face's surface changes how much vertical field it sees, moving its centre along
    // its axis line; the midpoints (eq. 2.3) move, the point nearest to the lines does not.
    const sim::SensorModel model = random_model(12, 72.0, 0.0);
    const FaceTilts tilts = random_tilts(12, 2.0);
    sim::SensorModel recorder = model;
    const Samples samples = record_whole_turns(recorder, 72, tilts);
    FitOptions midpoints;
    midpoints.six_face_offset = SixFaceOffset::Midpoints;
    const Calibration lines_cal = fit_six_face(samples);
    const Calibration mid_cal = fit_six_face(samples, midpoints);
    const double lines_error = (lines_cal.offset_ut - model.errors().offset_ut).norm();
    const double mid_error = (mid_cal.offset_ut - model.errors().offset_ut).norm();
    EXPECT_LT(lines_error, 0.02);
    EXPECT_GT(mid_error, 3.0 * lines_error);
}

TEST(FitSixFace, WholeTurnsMakeTheSecondPositionsPrecisionIrrelevant) {
    // Seed with the second position 3 degrees off: centres miss by R sin(1.5 deg).
    const sim::SensorModel model = random_model(21);
    sim::SensorModel recorder = model;
    const Calibration seed = fit_seed(record_seed(recorder, 20, 3.0));
    recorder = model;
    const Calibration six = fit_six_face(record_whole_turns(recorder, 72));
    EXPECT_GT(level_heading_error(seed, model).rms_deg, 3.0 * level_heading_error(six, model).rms_deg);
}

TEST(FitSixFace, PositionsWithTurnValuesUseOppositePairs) {
    // Four positions per face, no noise: two pairs 180 apart give the centre exactly.
    const sim::SensorModel model = random_model(31, 72.0, 0.0);
    sim::SensorModel recorder = model;
    Samples samples;
    for (Face face : kAllFaces)
        for (double turn : {0.0, 90.0, 180.0, 270.0}) {
            recorder.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
            samples.push_back({recorder.ideal_counts(), face, turn});
        }
    const Calibration cal = fit_six_face(samples);
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 1e-9);
    EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-6);
    EXPECT_EQ(cal.quality.sample_count, 24);
}

TEST(FitSixFace, SouthernHemisphereDoesNotFlipTheHeading) {
    for (double inclination : {-72.0, -40.0}) {
        const sim::SensorModel model = random_model(41, inclination);
        sim::SensorModel recorder = model;
        const Calibration cal = fit_six_face(record_whole_turns(recorder, 72));
        EXPECT_GT(cal.quality.vertical_field_ut, 0.0);
        EXPECT_LT(level_heading_error(cal, model).rms_deg, 0.3) << "inclination " << inclination;
    }
}

TEST(FitSixFace, SensorMountedTurnedByNinetyDegreesIsStillRecovered) {
    // Sensor X along body y, sensor Y along body -x: column signs disagree, det does not.
    sim::ErrorBudget budget;
    budget.mount_rotation_deg = Eigen::Vector3d(0.0, 0.0, 90.0);
    sim::SensorErrors errors;
    errors.distortion = sim::make_distortion(budget);
    const sim::SensorModel model(sim::WorldField{50.0, 65.0}, errors, 1090.0, 3);
    sim::SensorModel recorder = model;
    const Calibration cal = fit_six_face(record_whole_turns(recorder, 36));
    EXPECT_LT(level_heading_error(cal, model).max_deg, 0.2);
}

TEST(FitDispatch, MethodNamesRoundTrip) {
    EXPECT_EQ(method_name(CalibrationMethod::Seed), "seed");
    EXPECT_EQ(method_name(CalibrationMethod::SixFace), "six-face");
    EXPECT_EQ(parse_method("seed"), CalibrationMethod::Seed);
    EXPECT_EQ(parse_method("six-face"), CalibrationMethod::SixFace);
    EXPECT_FALSE(parse_method("sixface").has_value());
    const sim::SensorModel model = random_model(51);
    sim::SensorModel recorder = model;
    const Samples samples = record_seed(recorder, 5);
    EXPECT_EQ(fit(CalibrationMethod::Seed, samples).method, CalibrationMethod::Seed);
    EXPECT_EQ(fit(CalibrationMethod::SixFace, samples).method, CalibrationMethod::SixFace);
}

// The spread is the field strength's standard deviation over its mean, whatever the unit: a
// field read in gauss-sized numbers (0.45 and 0.55 uT here) spreads by its 10 %.
TEST(EvaluateQuality, TheSpreadIsRelativeWhateverTheFieldsSize) {
    Calibration cal;
    cal.gain_lsb_per_gauss = 1000.0;  // 10 counts per uT
    Samples samples;
    for (double field_ut : {0.45, 0.55, 0.45, 0.55})
        samples.push_back({Eigen::Vector3d(0.0, 0.0, 10.0 * field_ut), Face::PlusZ, std::nullopt});
    const Quality q = evaluate_quality(cal, samples);
    EXPECT_NEAR(q.mean_field_ut, 0.5, 1e-12);
    EXPECT_NEAR(q.field_spread_percent, 10.0, 1e-9);
}

// One reading is a field strength too: its own, with no spread, in one cell of the sphere.
TEST(EvaluateQuality, OneReadingIsItsOwnStrength) {
    Calibration cal;
    cal.gain_lsb_per_gauss = 1000.0;  // 10 counts per uT
    const Quality q = evaluate_quality(cal, {{Eigen::Vector3d(300.0, 0.0, -400.0), Face::PlusZ, std::nullopt}});
    EXPECT_EQ(q.sample_count, 1);
    EXPECT_NEAR(q.mean_field_ut, 50.0, 1e-12);
    EXPECT_EQ(q.field_spread_percent, 0.0);
    EXPECT_EQ(q.coverage_percent, 1.0) << "one cell of the sphere's 100";
}

// Readings that the calibration takes to zero (each at the offset itself) have no strength
// and no spread: 0 %, not a division by their zero mean.
TEST(EvaluateQuality, ReadingsCorrectedToZeroHaveNoSpread) {
    Calibration cal;
    cal.gain_lsb_per_gauss = 100.0;  // one count a uT: the readings correct to exactly 0 on every machine
    cal.offset_ut = Eigen::Vector3d(30.0, 0.0, -40.0);
    const Samples at_offset(3, Sample{Eigen::Vector3d(30.0, 0.0, -40.0), Face::PlusZ, std::nullopt});
    const Quality q = evaluate_quality(cal, at_offset);
    EXPECT_EQ(q.sample_count, 3);
    EXPECT_EQ(q.mean_field_ut, 0.0);
    EXPECT_EQ(q.field_spread_percent, 0.0);
}

TEST(EvaluateQuality, IdentityOnAPerfectFieldHasNoSpread) {
    Calibration cal;
    cal.gain_lsb_per_gauss = 1000.0;  // 10 counts per uT
    Samples samples;
    for (int i = 0; i < 36; ++i) {
        const double a = i * 10.0 * 3.141592653589793 / 180.0;
        samples.push_back({Eigen::Vector3d(300.0 * std::cos(a), 300.0 * std::sin(a), -400.0), Face::PlusZ, std::nullopt});
    }
    samples.push_back({Eigen::Vector3d(-4096.0, 0.0, 0.0), Face::PlusZ, std::nullopt});  // skipped
    const Quality q = evaluate_quality(cal, samples);
    EXPECT_EQ(q.sample_count, 36);
    EXPECT_NEAR(q.mean_field_ut, 50.0, 1e-9);
    EXPECT_NEAR(q.field_spread_percent, 0.0, 1e-6);
    for (double angle : q.axis_angles_deg) EXPECT_NEAR(angle, 90.0, 1e-9);
}

TEST(FitSixFace, ColumnScaleRefinementRemovesTiltedSurfaceGainErrors) {
    // 3-degree surface tilts change each face's vertical field by up to H * 3 deg, so the axis
    // vectors' lengths disagree by several tenths of a percent; constant field strength fixes it.
    double refined_sum = 0.0, plain_sum = 0.0;
    FitOptions plain;
    plain.refine_axis_scales = false;
    for (std::uint64_t seed = 60; seed < 70; ++seed) {
        const sim::SensorModel model = random_model(seed, 72.0, 0.0);
        sim::SensorModel recorder = model;
        const Samples samples = record_whole_turns(recorder, 72, random_tilts(seed, 3.0));
        const Calibration refined = fit_six_face(samples);
        refined_sum += level_heading_error(refined, model).rms_deg;
        plain_sum += level_heading_error(fit_six_face(samples, plain), model).rms_deg;
        EXPECT_LT(refined.quality.field_spread_percent, fit_six_face(samples, plain).quality.field_spread_percent);
    }
    EXPECT_LT(refined_sum, 0.5 * plain_sum) << "refined " << refined_sum / 10 << " plain " << plain_sum / 10;
}

// Twelve face readings (the paper's recording, one a position) are the fewest the column scales
// are refined from (three unknowns and the field's constant strength): on tilted faces the
// refined fit's field strength spreads less than the plain one's, as with whole turns.
TEST(FitSixFace, TwelveFaceReadingsAreEnoughToRefineTheColumnScales) {
    FitOptions plain;
    plain.refine_axis_scales = false;
    for (std::uint64_t seed = 60; seed < 65; ++seed) {
        sim::SensorModel model = random_model(seed, 72.0, 0.0);
        const Samples samples = record_seed(model, 1, 0.0, random_tilts(seed, 3.0));
        ASSERT_EQ(samples.size(), 12u);
        EXPECT_LT(fit_six_face(samples).quality.field_spread_percent,
                  0.8 * fit_six_face(samples, plain).quality.field_spread_percent)
            << "seed " << seed;
    }
}

// The figures a fit records: sample_count is the readings the centres used (the seed's
// positions 0 and 180, not the readings at 90 degrees it leaves out); the axis angles are those
// between the corrected axes, cal.matrix^-1's columns, here 80 degrees between x and y.
TEST(FitSixFace, TheSampleCountIsTheReadingsUsedAndTheAxisAnglesAreTheMatrixs) {
    sim::SensorModel model = random_model(61, 72.0, 0.0);
    Samples samples = record_seed(model, 3);
    for (Face face : kAllFaces) {
        model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 90.0));
        samples.push_back({model.sample_counts(), face, 90.0});
    }
    const Calibration seed = fit_seed(samples);
    EXPECT_EQ(seed.quality.sample_count, 36) << "six faces, two positions, three readings each";

    Calibration sheared;
    Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
    axes.col(1) = Eigen::Vector3d(std::cos(80.0 * kDegToRad), std::sin(80.0 * kDegToRad), 0.0);
    sheared.matrix = axes.inverse();
    const Quality q = evaluate_quality(sheared, samples);
    EXPECT_NEAR(q.axis_angles_deg[0], 80.0, 1e-9) << "x and y";
    EXPECT_NEAR(q.axis_angles_deg[1], 90.0, 1e-9) << "y and z";
    EXPECT_NEAR(q.axis_angles_deg[2], 90.0, 1e-9) << "z and x";
}

// The gain is what turns the counts into microtesla: every face fit records the one it read the
// counts with (a QMC5883L's 3000 LSB/G here), and the same counts read at that gain give the same
// axes and the offset in the ratio of the gains.
TEST(FitSixFace, TheFaceFitsRecordTheGainTheCountsWereReadWith) {
    sim::SensorModel recorder = random_model(8);
    const Samples samples = record_seed(recorder, 5);
    FitOptions qmc;
    qmc.gain_lsb_per_gauss = 3000.0;
    for (const CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace}) {
        const Calibration hmc = fit(method, samples);
        const Calibration read_as_qmc = fit(method, samples, qmc);
        EXPECT_EQ(read_as_qmc.gain_lsb_per_gauss, 3000.0) << method_name(method);
        EXPECT_LT((read_as_qmc.offset_ut - hmc.offset_ut * 1090.0 / 3000.0).norm(), 1e-9 * hmc.offset_ut.norm())
            << method_name(method);
        EXPECT_LT((read_as_qmc.matrix - hmc.matrix).cwiseAbs().maxCoeff(), 1e-9) << method_name(method);
    }
}

// Where the readings barely tell the column scales apart the fit keeps the axis vectors'
// lengths rather than solve for them: here every reading's x and y are equally large but for a
// part in 10^6 (two readings a face, 180 degrees apart), made by a y scale 1.1 times the x's.
// The field's constant strength then fixes the x and y scales' split only to some part in
// 10^12 of the normal matrix, a split a solve would take from the rounding. The fit leaves it.
TEST(FitSixFace, ReadingsThatBarelyTellTheColumnScalesApartLeaveThemAlone) {
    const double v = 30.0, field_sq = 3000.0, y_scale = 1.1;
    Samples samples;
    const auto add_pair = [&samples](Face face, const Eigen::Vector3d& vertical, const Eigen::Vector3d& horizontal) {
        samples.push_back({(vertical + horizontal) * 10.0, face, 0.0});
        samples.push_back({(vertical - horizontal) * 10.0, face, 180.0});
    };
    int k = 0;
    const auto ratio = [&k] { return 1.0 + 1e-6 * ((k++ % 3) - 1.0); };  // y over x: 1 - 1e-6, 1, 1 + 1e-6
    for (const double sign : {1.0, -1.0}) {
        const double rho = ratio();  // z up: x^2 (1 + (1.1 rho)^2) = field_sq - v^2
        const double x = std::sqrt((field_sq - v * v) / (1.0 + y_scale * y_scale * rho * rho));
        add_pair(sign > 0 ? Face::PlusZ : Face::MinusZ, {0, 0, sign * v}, {x, x * rho, 0});
        const double rx = ratio();  // x up: y = v rho, z^2 = field_sq - v^2 - (1.1 v rho)^2
        add_pair(sign > 0 ? Face::PlusX : Face::MinusX, {sign * v, 0, 0},
                 {0, v * rx, std::sqrt(field_sq - v * v - y_scale * y_scale * v * v * rx * rx)});
        const double ry = ratio();  // y up: x = v rho, z^2 = field_sq - (v rho)^2 - (1.1 v)^2
        add_pair(sign > 0 ? Face::PlusY : Face::MinusY, {0, sign * v, 0},
                 {v * ry, 0, std::sqrt(field_sq - v * v * ry * ry - y_scale * y_scale * v * v)});
    }
    FitOptions options;
    options.gain_lsb_per_gauss = 1000.0;  // ten counts a uT
    const Calibration cal = fit_six_face(samples, options);
    const Eigen::Vector3d lengths = cal.matrix.colwise().norm().transpose();
    EXPECT_NEAR(lengths.minCoeff() / lengths.maxCoeff(), 1.0, 1e-6) << lengths.transpose();
}
