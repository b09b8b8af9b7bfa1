#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_hybrid.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/units.hpp"
#include "test_errors_support.hpp"
#include "test_fit_support.hpp"
#include "test_free_rotation_support.hpp"
#include "test_least_squares_support.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>

using namespace magcald;
using magcald::test::FaceTilts;
using magcald::test::fit_error_of;
using magcald::test::jacobian_error_against_differences;
using magcald::test::joined;
using magcald::test::level_heading_error;
using magcald::test::random_tilts;
using magcald::test::random_sensor_model;
using magcald::test::reading_sigma_ut;
using magcald::test::record_free;
using magcald::test::record_seed;
using magcald::test::record_whole_turns;
using ::testing::AllOf;
using ::testing::HasSubstr;

namespace {

// Free rows and whole turns of `per_face` readings, noise-free or not.
Samples free_and_turns(sim::SensorModel& recorder, int per_face, std::uint64_t seed, bool noisy = true) {
    Samples samples = record_free(recorder, 600, seed, noisy);
    for (Face face : kAllFaces)
        for (int i = 0; i < per_face; ++i) {
            recorder.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 3.0 + 360.0 * i / per_face));
            samples.push_back({noisy ? recorder.sample_counts() : recorder.ideal_counts(), face, std::nullopt});
        }
    return samples;
}

// A stray reading: `counts` of `model` pushed twice as far from its offset, a field twice the
// others' (a magnet near), which the robust fits reject.
Eigen::Vector3d stray_of(const sim::SensorModel& model, const Eigen::Vector3d& counts) {
    const Eigen::Vector3d offset_counts = model.errors().offset_ut * (kDefaultGainLsbPerGauss / 100.0);
    return offset_counts + 2.0 * (counts - offset_counts);
}

Eigen::Vector3d reported_mount(const Calibration& cal) {
    return {cal.quality.mount_rotation_deg[0], cal.quality.mount_rotation_deg[1], cal.quality.mount_rotation_deg[2]};
}

}  // namespace

// A position pair's midpoint weighs as a reading would: one reading's noise over the midpoint's
// uncertainty across the axis (the figures worked by hand).
TEST(FitHybridPairWeight, IsTheReadingsNoiseOverTheMidpointsUncertainty) {
    using hybrid_detail::pair_weight;
    // No horizontal field, so no turn error: the mean of n readings, a weight of sqrt(n)
    // whatever the noise.
    EXPECT_NEAR(pair_weight(0.2, 16, 0.0), 4.0, 1e-12);
    EXPECT_NEAR(pair_weight(3.0, 16, 0.0), 4.0, 1e-12);
    // sigma 0.2 uT over 20 readings, H = 20 uT and a 2 degree miss: 0.2 / sqrt(0.002 + 0.3491^2).
    EXPECT_NEAR(pair_weight(0.2, 20, 20.0), 0.568312628, 1e-8);
    // The turn's share dominates in a strong horizontal field: the weight falls as 1/H.
    EXPECT_NEAR(pair_weight(0.2, 20, 40.0) / pair_weight(0.2, 20, 20.0), 0.5, 0.01);
}

// A pair's residuals are its weighted midpoint across the face's up axis, both axes in order,
// and their Jacobian rows are d = midpoint - o under the row of M they come from and -M's row
// under the offset.
TEST(FitHybridPairResiduals, AreTheWeightedMidpointAcrossTheUpAxis) {
    Eigen::Matrix3d m;
    m << 1.0, 0.1, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0;
    const Eigen::Vector3d o(0.5, 0.5, 0.5), midpoint(1.5, 2.5, 3.5);  // d = (1, 2, 3)
    const std::array<std::pair<Face, std::array<int, 2>>, 3> faces{
        {{Face::PlusX, {1, 2}}, {Face::MinusY, {0, 2}}, {Face::PlusZ, {0, 1}}}};
    for (const auto& [face, across] : faces) {
        const hybrid_detail::PositionPair pair{face, midpoint, 10, 2.0};
        Eigen::VectorXd r = Eigen::VectorXd::Constant(4, -99.0);
        Jacobian j = Jacobian::Zero(4, 12);
        Eigen::Index k = 1;
        hybrid_detail::add_pair_residuals(pair, m, o, r, &j, k);
        EXPECT_EQ(k, 3) << face_name(face);
        const Eigen::Vector3d c = m * Eigen::Vector3d(1, 2, 3);
        EXPECT_EQ(r[0], -99.0);
        EXPECT_NEAR(r[1], 2.0 * c[across[0]], 1e-12) << face_name(face);
        EXPECT_NEAR(r[2], 2.0 * c[across[1]], 1e-12) << face_name(face);
        EXPECT_EQ(r[3], -99.0);
        for (int n = 0; n < 2; ++n) {
            const int row = across[static_cast<std::size_t>(n)];
            Eigen::Matrix<double, 1, 12> expected = Eigen::Matrix<double, 1, 12>::Zero();
            expected.segment<3>(3 * row) = 2.0 * Eigen::RowVector3d(1, 2, 3);
            expected.tail<3>() = -2.0 * m.row(row);
            EXPECT_LT((j.row(1 + n) - expected).norm(), 1e-12) << face_name(face) << " residual " << n;
        }
    }
}

// The joint problem's Jacobian over free rows, face rows of whole turns on three faces and the
// labelled positions of three more (so pairs too), against central differences at a start off
// the truth in every parameter.
TEST(FitHybridProblem, ItsJacobianIsItsResidualsDerivative) {
    sim::SensorModel recorder = random_sensor_model(3, 65.0);
    Samples samples = record_free(recorder, 300, 3);
    const Samples turns = record_whole_turns(recorder, 12);
    const Samples positions = record_seed(recorder, 2);
    for (const Sample& s : turns)
        if (s.face && face_axis(*s.face) != 2) samples.push_back(s);
    for (const Sample& s : positions)
        if (s.face && face_axis(*s.face) == 2) samples.push_back(s);
    const LeastSquaresProblem problem = hybrid_detail::joint_problem_of(samples, 1090.0, 50.0, 1.7);
    Eigen::VectorXd start(18);
    start << 1.02, 0.03, -0.01, 0.02, 0.97, 0.04, -0.03, 0.01, 1.05,  // M
        4.0, -6.0, 9.0,                                                 // o
        -40.0, 42.0, -44.0, 41.0, -43.0, 45.0;                          // V per face
    EXPECT_LT(jacobian_error_against_differences(problem, start), 1e-7);
    // At the fit's own calibration the free rows' residuals are the readings' noise, in uT.
    const Calibration cal = fit_hybrid(samples);
    Eigen::VectorXd at_fit = start;
    for (int row = 0; row < 3; ++row) at_fit.segment<3>(3 * row) = cal.matrix.row(row).transpose();
    at_fit.segment<3>(9) = cal.offset_ut;
    Eigen::VectorXd fitted;
    hybrid_detail::joint_problem_of(samples, 1090.0, cal.quality.mean_field_ut, 1.7).evaluate(at_fit, fitted, nullptr);
    EXPECT_LT(fitted.head(300).cwiseAbs().maxCoeff(), 1.0);
    // A V only for the faces that have rows: without the -z face's, 17 parameters.
    Samples five_faces = samples;
    std::erase_if(five_faces, [](const Sample& s) { return s.face == Face::MinusZ; });
    Jacobian five;
    Eigen::VectorXd five_residuals;
    hybrid_detail::joint_problem_of(five_faces, 1090.0, 50.0, 1.7).evaluate(start.head(17), five_residuals, &five);
    EXPECT_EQ(five.cols(), 17);
    // A face of a single row has its V too (one row is a face's rows, however few).
    Samples one_row = five_faces;
    const auto first_minus_z = std::find_if(samples.begin(), samples.end(), [](const Sample& s) { return s.face == Face::MinusZ; });
    ASSERT_NE(first_minus_z, samples.end());
    one_row.push_back(*first_minus_z);
    Jacobian six;
    Eigen::VectorXd six_residuals;
    hybrid_detail::joint_problem_of(one_row, 1090.0, 50.0, 1.7).evaluate(start, six_residuals, &six);
    EXPECT_EQ(six.cols(), 18);
    Eigen::VectorXd residuals;
    problem.evaluate(start, residuals, nullptr);
    EXPECT_EQ(residuals.size(), 300 + 2 * (4 * 12 + 2 * 4) + 2 * 2) << "a free row one, a face row two, a pair two";
}

// Only rows with a face and a turn label are positions: the rows of a whole turn pair with
// nothing, though each face also has a labelled position at 180 (an unlabelled row is not a
// position at 0).
TEST(FitHybridProblem, RowsWithoutATurnLabelMakeNoPair) {
    sim::SensorModel recorder = random_sensor_model(3, 65.0);
    Samples samples = joined(record_free(recorder, 40, 3), record_whole_turns(recorder, 12));
    for (const Sample& s : record_seed(recorder, 2))
        if (s.turn_deg == 180.0) samples.push_back(s);
    Eigen::VectorXd residuals;
    hybrid_detail::joint_problem_of(samples, 1090.0, 50.0, 1.0).evaluate(Eigen::VectorXd::Zero(18), residuals, nullptr);
    EXPECT_EQ(residuals.size(), 40 + 2 * (6 * 12 + 6 * 2)) << "free rows one residual, face rows two, no pairs";
}

// Whose each residual is: a free row one, a face row two (both its own), a pair two of its own,
// numbered after the rows, so that rejecting a pair rejects the pair and not some row.
TEST(FitHybridProblem, EachPairsResidualsAreItsOwnReading) {
    sim::SensorModel recorder = random_sensor_model(3, 65.0);
    const Samples samples = joined(record_free(recorder, 40, 3), record_seed(recorder, 2));
    const LeastSquaresProblem problem = hybrid_detail::joint_problem_of(samples, 1090.0, 50.0, 1.0);
    const int rows = static_cast<int>(samples.size()), pairs = 6;  // a face's positions 0 and 180: one pair
    ASSERT_EQ(problem.reading_count, rows + pairs);
    std::vector<int> expected;
    for (int i = 0; i < rows; ++i)
        for (int n = samples[static_cast<std::size_t>(i)].face ? 2 : 1; n > 0; --n) expected.push_back(i);
    for (int k = 0; k < pairs; ++k) expected.insert(expected.end(), {rows + k, rows + k});
    EXPECT_EQ(problem.reading_of_residual, expected);
}

// Labels exactly the tolerance apart (0 and 0.5 degrees) are one position: each face's labels
// 0, 0.5 and 180 make one pair (two residuals), not two pairs.
TEST(FitHybridProblem, LabelsTheToleranceApartAreOnePosition) {
    sim::SensorModel recorder = random_sensor_model(3, 65.0);
    Samples samples = joined(record_free(recorder, 40, 3), record_seed(recorder, 2));
    std::array<bool, 6> moved{};
    for (Sample& s : samples)
        if (s.face && s.turn_deg == 0.0 && !moved[static_cast<std::size_t>(*s.face)]) {
            s.turn_deg = kPositionToleranceDeg;
            moved[static_cast<std::size_t>(*s.face)] = true;
        }
    Eigen::VectorXd residuals;
    hybrid_detail::joint_problem_of(samples, 1090.0, 50.0, 1.0).evaluate(Eigen::VectorXd::Zero(18), residuals, nullptr);
    EXPECT_EQ(residuals.size(), 40 + 2 * (6 * 2 * 2) + 6 * 2) << "free rows one residual, face rows two, a pair two";
}

// The covariance form on a covariance whose answer is known (M = I, so d = b): row y of M four
// times as uncertain as row x, and M's z entry of row x correlated (0.5) with the x offset.
// Then g^T C g = (b_y^2 F^2 + 4 b_x^2 F^2 + H^2 - 2 rho b_y^2 V) / H^4, whose mean over the level
// headings is (2.5 F^2 + 1 - rho V) / H^2.
TEST(FitHybridCovariance, IsTheHeadingsLinearFormOverTheCovariance) {
    const double horizontal = 21.0, vertical = -45.0, sigma = 0.02, rho = 0.5;
    Eigen::MatrixXd covariance = Eigen::MatrixXd::Identity(12, 12);
    for (int i = 3; i < 6; ++i) covariance(i, i) = 4.0;
    covariance(2, 9) = covariance(9, 2) = rho;
    const double field_sq = horizontal * horizontal + vertical * vertical;
    const double expected =
        kRadToDeg * sigma * std::sqrt((2.5 * field_sq + 1.0 - rho * vertical) / (horizontal * horizontal));
    EXPECT_NEAR(hybrid_detail::covariance_heading_error_deg(covariance.inverse(), sigma, Eigen::Matrix3d::Identity(),
                                                            horizontal, vertical),
                expected, 1e-9 * expected);
    EXPECT_TRUE(std::isinf(hybrid_detail::covariance_heading_error_deg(covariance.inverse(), sigma,
                                                                       Eigen::Matrix3d::Identity(), 0.0, vertical)));
    // Any horizontal field above zero has its figure, under 1 uT too (a field a hundred times
    // weaker, the same formula).
    const double weak_h = horizontal / 100.0, weak_v = vertical / 100.0;
    const double weak_expected = kRadToDeg * sigma *
                                 std::sqrt((2.5 * (weak_h * weak_h + weak_v * weak_v) + 1.0 - rho * weak_v) / (weak_h * weak_h));
    EXPECT_NEAR(hybrid_detail::covariance_heading_error_deg(covariance.inverse(), sigma, Eigen::Matrix3d::Identity(),
                                                            weak_h, weak_v),
                weak_expected, 1e-9 * weak_expected);
}

TEST(FitHybrid, NoiseFreeRowsGiveTheFullCalibrationExactly) {
    const sim::SensorModel model = random_sensor_model(1, 65.0);
    sim::SensorModel recorder = model;
    const Calibration cal = fit_hybrid(free_and_turns(recorder, 36, 1, false));
    EXPECT_EQ(cal.method, CalibrationMethod::Hybrid);
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 1e-6);
    // M A is k times the identity: gains, axes, soft iron and the mounting rotation all removed.
    const Eigen::Matrix3d ma = cal.matrix * model.errors().distortion;
    EXPECT_LT((ma / ma(0, 0) - Eigen::Matrix3d::Identity()).norm(), 1e-8);
    EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-5);
    const Eigen::Vector3d truth = mount_rotation_deg(model.errors().distortion.inverse());
    EXPECT_LT((reported_mount(cal) - truth).norm(), 1e-6);
    EXPECT_NEAR(cal.quality.vertical_field_ut, model.field().vertical_ut(), 1e-6 * 50.0 + 0.03 * 50.0);
}

// A field under 1 uT is a field like any other: the same noisy counts read at a gain 92 times
// as high (0.55 uT) give the same matrix and the offset in its own units, as the fit is
// linear in the unit (its floors, 1e-9 of the field and a count's rounding, scale with it).
TEST(FitHybrid, AFieldUnderOneMicroteslaFitsAsTheSameFieldInLargerUnits) {
    sim::SensorModel recorder = random_sensor_model(1, 65.0);
    const Samples samples = free_and_turns(recorder, 36, 1);
    FitOptions weak;
    weak.gain_lsb_per_gauss = 100000.0;
    const Calibration usual = fit_hybrid(samples), small = fit_hybrid(samples, weak);
    EXPECT_LT(small.quality.mean_field_ut, 1.0);
    EXPECT_LT((small.matrix - usual.matrix).norm(), 1e-9 * usual.matrix.norm());
    EXPECT_LT((small.offset_ut - usual.offset_ut * 1090.0 / 100000.0).norm(), 1e-9 * usual.offset_ut.norm());
}

// Two positions a face instead of whole turns: each pair's midpoint (the mean of each position's
// readings) lies on the face's axis, so noise-free rows still give the truth to rounding.
TEST(FitHybrid, NoiseFreeTwoPositionsAFaceGiveTheFullCalibrationExactly) {
    const sim::SensorModel model = random_sensor_model(2, 65.0);
    sim::SensorModel recorder = model;
    const Samples free_rows = record_free(recorder, 600, 2, false);
    const Calibration cal = fit_hybrid(joined(free_rows, record_seed(recorder, 5, 0.0, test::no_tilts(), false)));
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 1e-6);
    const Eigen::Matrix3d ma = cal.matrix * model.errors().distortion;
    EXPECT_LT((ma / ma(0, 0) - Eigen::Matrix3d::Identity()).norm(), 1e-8);
    EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-5);
}

TEST(FitHybrid, WholeTurnsOnTiltedSurfacesStayWithinTheNoiseBound) {
    // Tilted surfaces change each face's vertical component, which the fit carries per face,
    // so only noise is left: allow 4 times the noise-limited bound for these very readings
    // (fit_quality.hpp; a fit that knew every orientation could reach 1 times).
    const FaceTilts tilts = random_tilts(2, 1.0);
    for (std::uint64_t seed = 2; seed <= 6; ++seed) {
        const sim::SensorModel model = random_sensor_model(seed, 72.0);
        sim::SensorModel recorder = model;
        Samples samples = record_free(recorder, 600, seed);
        const Samples turns = record_whole_turns(recorder, 72, tilts);
        std::vector<Eigen::Vector3d> truth_fields;
        sim::SensorModel probe = model;
        std::mt19937_64 rng(seed);
        for (int i = 0; i < 600; ++i) {
            probe.set_orientation(magcald::test::random_orientation(rng));
            truth_fields.push_back(probe.body_field_ut());
        }
        for (Face face : kAllFaces)
            for (int i = 0; i < 72; ++i) {
                probe.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 7.0 + 5.0 * i,
                                                            tilts[static_cast<std::size_t>(face)]));
                truth_fields.push_back(probe.body_field_ut());
            }
        const double bound = expected_heading_error_deg(truth_fields, reading_sigma_ut(2.0), model.field().horizontal_ut(),
                                                        model.field().vertical_ut());
        const Calibration cal = fit_hybrid(joined(samples, turns));
        EXPECT_LT(level_heading_error(cal, model).rms_deg, 4.0 * bound) << "seed " << seed << ", bound " << bound;
    }
}

TEST(FitHybrid, ReportsTheMountingRotation) {
    // A sensor whose only error is a 3-degree mount about x and 2 about z; 2 counts of noise.
    // The rotation's uncertainty is about the heading's, well under 0.05 degrees here.
    sim::ErrorBudget budget;
    budget.mount_rotation_deg = Eigen::Vector3d(3.0, 0.0, 2.0);
    sim::SensorErrors errors;
    errors.distortion = sim::make_distortion(budget);
    errors.noise_counts = 2.0;
    const sim::SensorModel model(sim::WorldField{50.0, 60.0}, errors, 1090.0, 3);
    sim::SensorModel recorder = model;
    const Calibration cal = fit_hybrid(free_and_turns(recorder, 72, 3));
    EXPECT_LT((reported_mount(cal) - budget.mount_rotation_deg).norm(), 0.05) << reported_mount(cal).transpose();
}

TEST(FitHybrid, TwoPositionsAFaceBeatSixFaceWhenTheTurnsAreImprecise) {
    // The second position 3 degrees off 180 moves six-face's centres by H sin(1.5 deg); at 10
    // degrees inclination (H = 49 uT, V = 8.7 uT) that tilts its axes by degrees. The hybrid
    // takes offset and shape from the free rows and pins the rotation mostly with the rows.
    std::vector<double> hybrid, six_face;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const sim::SensorModel model = random_sensor_model(seed, 10.0);
        sim::SensorModel recorder = model;
        const Samples free_rows = record_free(recorder, 600, seed);
        const Samples faces = record_seed(recorder, 20, seed % 2 ? 3.0 : -3.0);
        hybrid.push_back(level_heading_error(fit_hybrid(joined(free_rows, faces)), model).rms_deg);
        six_face.push_back(level_heading_error(fit_six_face(faces), model).rms_deg);
    }
    std::sort(hybrid.begin(), hybrid.end());
    std::sort(six_face.begin(), six_face.end());
    EXPECT_LT(hybrid[2], 0.5 * six_face[2]) << "medians " << hybrid[2] << " vs " << six_face[2];
}

TEST(FitHybrid, ExpectedHeadingErrorTracksTheMeasuredOne) {
    // From the joint fit's covariance: it must follow the protocol, not be a constant. Two
    // positions a face (rotation pinned by midpoints under the assumed turn imprecision) must
    // expect more error than whole turns, and each estimate must be within a factor of 2.5 of
    // the median error measured over the same sensors.
    const auto medians = [](bool whole_turns) {
        std::vector<double> measured, expected;
        for (std::uint64_t seed = 1; seed <= 7; ++seed) {
            const sim::SensorModel model = random_sensor_model(seed, 45.0);
            sim::SensorModel recorder = model;
            const Samples faces = whole_turns ? record_whole_turns(recorder, 72) : record_seed(recorder, 20, seed % 2 ? 2.0 : -2.0);
            const Calibration cal = fit_hybrid(joined(record_free(recorder, 600, seed), faces));
            measured.push_back(level_heading_error(cal, model).rms_deg);
            expected.push_back(cal.quality.expected_heading_error_deg);
        }
        std::sort(measured.begin(), measured.end());
        std::sort(expected.begin(), expected.end());
        return std::pair{measured[3], expected[3]};
    };
    const auto [turns_measured, turns_expected] = medians(true);
    const auto [pairs_measured, pairs_expected] = medians(false);
    const std::string figures = "turns " + std::to_string(turns_measured) + " measured, " + std::to_string(turns_expected) +
                                " expected; pairs " + std::to_string(pairs_measured) + " measured, " +
                                std::to_string(pairs_expected) + " expected";
    EXPECT_GT(pairs_expected, 2.0 * turns_expected) << figures;
    EXPECT_LT(std::max(turns_measured / turns_expected, turns_expected / turns_measured), 2.5) << figures;
    EXPECT_LT(std::max(pairs_measured / pairs_expected, pairs_expected / pairs_measured), 2.5) << figures;
}

TEST(FitHybrid, RejectsAndCountsOutliers) {
    const sim::SensorModel model = random_sensor_model(8, 65.0);
    sim::SensorModel recorder = model;
    Samples samples = free_and_turns(recorder, 36, 8);
    // 12 readings 20 % too strong (a magnet passing), free and face rows alike: visible to
    // the field-strength residual, each far beyond 5 sigma.
    const Eigen::Vector3d offset_counts = model.errors().offset_ut * 10.9;
    for (int i = 0; i < 12; ++i) {
        Eigen::Vector3d& raw = samples[static_cast<std::size_t>(70 * i + 3)].raw;
        raw = offset_counts + 1.2 * (raw - offset_counts);
    }
    const Calibration cal = fit_hybrid(samples);
    EXPECT_GE(cal.quality.rejected_count, 12);
    EXPECT_LE(cal.quality.rejected_count, 15);
    EXPECT_LT(level_heading_error(cal, model).rms_deg, 0.15);
}

// A face whose every reading was taken with a magnet near (twice as strong): the ellipsoid
// stage rejects them all (its start for that face's vertical part is then none), so does the
// joint fit, and the refusal names that face (not "the face rows do not pin the
// rotation ... record all six faces", the singular normal matrix's, when all six were recorded).
// The face recorded again beside them, the fit goes on and rejects the spoilt readings only.
TEST(FitHybridRefusals, AFaceWhoseEveryRowIsAnOutlierIsNamed) {
    const sim::SensorModel model = random_sensor_model(8, 65.0);
    sim::SensorModel recorder = model;
    Samples samples = free_and_turns(recorder, 36, 8, false);
    int spoilt = 0;
    for (Sample& s : samples)
        if (s.face == Face::MinusY) {
            s.raw = stray_of(model, s.raw);
            ++spoilt;
        }
    ASSERT_EQ(spoilt, 36);
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples); }),
                HasSubstr("hybrid: every reading of face -y up (36 of them) was rejected as an outlier, off the field "
                          "the other readings show: the field changed while that face was recorded (iron or a magnet "
                          "nearby); record it again"));
    for (int i = 0; i < 36; ++i) {
        recorder.set_orientation(sim::face_orientation(1, -1, 5.0 + 10.0 * i));
        samples.push_back({recorder.ideal_counts(), Face::MinusY, std::nullopt});
    }
    const Calibration cal = fit_hybrid(samples);
    EXPECT_EQ(cal.quality.rejected_count, 36);
    EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-5);
}

// Faces of very unequal reading counts (one face 200 readings, the others 4 each): the start's
// rotation weighs each face's mean alike, and noise-free rows still give the truth.
TEST(FitHybrid, FacesOfUnequalReadingCountsStillGiveTheTruth) {
    const sim::SensorModel model = random_sensor_model(3, 65.0);
    sim::SensorModel recorder = model;
    Samples samples = record_free(recorder, 600, 3, false);
    for (Face face : kAllFaces) {
        const int per_face = face == Face::PlusX ? 200 : 4;
        for (int i = 0; i < per_face; ++i) {
            recorder.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 3.0 + 360.0 * i / per_face));
            samples.push_back({recorder.ideal_counts(), face, std::nullopt});
        }
    }
    const Calibration cal = fit_hybrid(samples);
    const Eigen::Matrix3d ma = cal.matrix * model.errors().distortion;
    EXPECT_LT((ma / ma(0, 0) - Eigen::Matrix3d::Identity()).norm(), 1e-8);
    EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-5);
}

// The uncertainty the hybrid states is its own problem's covariance, sigma^2 N^-1, with each
// position pair weighed by the ellipsoid stage's noise and the horizontal field of the faces'
// start, H = sqrt(F^2 - V^2) (F the field, V the faces' mean vertical part): worked out again here
// from the joint problem at the fit's parameters, on noise-free rows (two positions a face, five
// readings each, so pairs of ten), where the start's V is the fit's. Also at a dip of 89.6
// degrees, H 0.35 uT, where a pair's turn part (H times 2 degrees, halved) is under its noise part
// and the weight still follows H: there each face has a stray reading too (its field twice the
// others', rejected), as its two positions alone span too little to count as turned.
TEST(FitHybrid, TheUncertaintyIsTheCovarianceOfItsOwnProblem) {
    for (const double dip_deg : {65.0, 89.6}) {
        const sim::SensorModel model = random_sensor_model(2, dip_deg);
        sim::SensorModel recorder = model;
        const Samples inliers =
            joined(record_free(recorder, 600, 2, false), record_seed(recorder, 5, 0.0, test::no_tilts(), false));
        Samples samples = inliers;
        if (dip_deg > 89.0) {
            for (Face face : kAllFaces) {
                recorder.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 90.0));
                samples.push_back({stray_of(model, recorder.ideal_counts()), face, std::nullopt});
            }
        }
        const Calibration cal = fit_hybrid(samples);
        EXPECT_EQ(cal.quality.rejected_count, static_cast<int>(samples.size() - inliers.size()));
        std::vector<Eigen::Vector3d> points_ut;
        for (const Sample& s : samples) points_ut.push_back(s.raw * (100.0 / kDefaultGainLsbPerGauss));
        const EllipsoidShape shape =
            fit_ellipsoid_shape(points_ut, kQuantisationNoiseCounts * 100.0 / kDefaultGainLsbPerGauss, FitOptions{});
        const double field = shape.field_ut, vertical = cal.quality.vertical_field_ut;
        const double horizontal = std::sqrt(field * field - vertical * vertical), sigma = cal.quality.noise_ut;
        SCOPED_TRACE(::testing::Message() << "dip " << dip_deg << ", H " << horizontal << " uT");
        ASSERT_NEAR(horizontal / field, model.field().horizontal_ut() / model.field().total_ut, 1e-6);
        const LeastSquaresProblem problem = hybrid_detail::joint_problem_of(  // the rows the fit kept
            inliers, kDefaultGainLsbPerGauss, field, hybrid_detail::pair_weight(shape.sigma_ut, 10, horizontal));
        Eigen::VectorXd at_fit(18);
        for (int row = 0; row < 3; ++row) at_fit.segment<3>(3 * row) = cal.matrix.row(row).transpose();
        at_fit.segment<3>(9) = cal.offset_ut;
        at_fit.tail<6>().setConstant(vertical);  // level faces: every face's vertical part is the field's
        Eigen::VectorXd residuals;
        Jacobian j;
        problem.evaluate(at_fit, residuals, &j);
        const double expected =
            hybrid_detail::covariance_heading_error_deg(j.transpose() * j, sigma, cal.matrix, horizontal, vertical);
        EXPECT_NEAR(cal.quality.estimate_parts.uncertainty_deg, expected, 1e-5 * expected);
    }
}

// A face whose rows the ellipsoid stage leaves a single inlier still counts for the start's
// rotation: here the y axis's only face, +y, has one good reading and one stray (its field twice
// the others'), the x and z faces whole turns. Without it the start would see faces on two axes,
// which cannot tell a field dipping down from one dipping up, and could start mirrored. The fit
// is the truth for either dip.
TEST(FitHybrid, AFaceLeftOneInlierCountsForTheStart) {
    for (const double dip_deg : {65.0, -65.0}) {
        SCOPED_TRACE(::testing::Message() << "dip " << dip_deg);
        const sim::SensorModel model = random_sensor_model(4, dip_deg);
        sim::SensorModel recorder = model;
        Samples samples = free_and_turns(recorder, 36, 4, false);
        std::erase_if(samples, [](const Sample& s) { return s.face && face_axis(*s.face) == 1; });
        recorder.set_orientation(sim::face_orientation(1, 1, 10.0));
        samples.push_back({recorder.ideal_counts(), Face::PlusY, std::nullopt});
        recorder.set_orientation(sim::face_orientation(1, 1, 190.0));
        samples.push_back({stray_of(model, recorder.ideal_counts()), Face::PlusY, std::nullopt});
        const Calibration cal = fit_hybrid(samples);
        EXPECT_EQ(cal.quality.rejected_count, 1);
        EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-5);
        EXPECT_NEAR(cal.quality.vertical_field_ut / cal.quality.mean_field_ut,
                    model.field().vertical_ut() / model.field().total_ut, 1e-6);
    }
}

// The noise the fit states is never under a billionth of the field: noise-free readings of some
// 10^9 counts (a field read a million times larger, at the HMC5883L's gain, whose only
// saturation mark is -4096), where a count's rounding is some 3e-10 of the field, state that
// floor, not the rounding's smaller one. (No chip reads so many counts: the rounding's floor is
// the larger one for every reading a chip gives.)
TEST(FitHybrid, NoiseFreeReadingsOfAThousandMillionCountsStateABillionthOfTheFieldAsTheirNoise) {
    sim::SensorModel recorder = random_sensor_model(1, 65.0);
    Samples samples = free_and_turns(recorder, 36, 1, false);
    for (Sample& s : samples) s.raw *= 2e6;
    const Calibration cal = fit_hybrid(samples);
    const double field = cal.quality.mean_field_ut;
    ASSERT_LT(kQuantisationNoiseCounts * 100.0 / kDefaultGainLsbPerGauss, 0.5e-9 * field);
    EXPECT_NEAR(cal.quality.noise_ut, 1e-9 * field, 1e-12 * field);
}

TEST(FitHybridRefusals, NeedsBothKindsOfRows) {
    sim::SensorModel recorder = random_sensor_model(9);
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(record_whole_turns(recorder, 36)); }),
                AllOf(HasSubstr("hybrid needs both kinds of rows"), HasSubstr("0 free-rotation rows")));
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(record_free(recorder, 300, 9)); }), HasSubstr("and 0 face rows"));
}

TEST(FitHybridRefusals, FacesOnOneAxisOnly) {
    sim::SensorModel recorder = random_sensor_model(10);
    Samples samples = free_and_turns(recorder, 36, 10);
    std::erase_if(samples, [](const Sample& s) { return s.face && face_axis(*s.face) != 2; });
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples); }), AllOf(HasSubstr("1 body axis"), HasSubstr("at least two axes")));
}

// Faces on two axes and no place given: the refusal names the two axes and the missing third,
// for each of the three pairs.
TEST(FitHybridRefusals, FacesOnTwoAxesOnlyNameTheMissingAxis) {
    const std::array<const char*, 3> letters{"x", "y", "z"};
    for (int missing = 0; missing < 3; ++missing) {
        sim::SensorModel recorder = random_sensor_model(13);
        Samples samples = free_and_turns(recorder, 36, 13);
        std::erase_if(samples, [&](const Sample& s) { return s.face && face_axis(*s.face) == missing; });
        const int first = missing == 0 ? 1 : 0, second = missing == 2 ? 1 : 2;
        EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples); }),
                    AllOf(HasSubstr(fmt::format("the faces lie on the {} and {} axes only", letters[first],
                                                letters[second])),
                          HasSubstr(fmt::format("record a face on the {0} axis (+{0} or -{0})", letters[missing]))));
    }
}

// With faces on two axes only the place's dip decides the vertical's sign, from 5 degrees on:
// at exactly 5 the fit is made, at 4.9 it refuses.
TEST(FitHybridRefusals, FacesOnTwoAxesAreDecidedByADipOfFiveDegreesOrMore) {
    sim::SensorModel recorder = random_sensor_model(13);
    Samples samples = free_and_turns(recorder, 36, 13);
    std::erase_if(samples, [](const Sample& s) { return s.face && face_axis(*s.face) == 2; });
    FitOptions options;
    options.expected_inclination_deg = 5.0;
    EXPECT_EQ(fit_hybrid(samples, options).method, CalibrationMethod::Hybrid);
    options.expected_inclination_deg = 4.9;
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples, options); }), HasSubstr("the faces lie on the x and y axes only"));
}

// A face's spread counts every one of its rows, the very first of the samples too: two
// positions of one reading each, given before the free rows, are a turned face.
TEST(FitHybrid, TwoPositionsOfOneReadingEachGivenFirstAreATurnedFace) {
    const sim::SensorModel model = random_sensor_model(2, 65.0);
    sim::SensorModel recorder = model;
    const Samples positions = record_seed(recorder, 1, 0.0, test::no_tilts(), false);
    const Calibration cal = fit_hybrid(joined(positions, record_free(recorder, 600, 2, false)));
    EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-5);
}

TEST(FitHybridRefusals, AFaceThatWasNotTurned) {
    sim::SensorModel recorder = random_sensor_model(11);
    Samples samples = free_and_turns(recorder, 36, 11);
    std::erase_if(samples, [](const Sample& s) { return s.face == Face::MinusY; });
    recorder.set_orientation(sim::face_orientation(1, -1, 0.0));
    for (int i = 0; i < 10; ++i) samples.push_back({recorder.sample_counts(), Face::MinusY, std::nullopt});
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples); }), AllOf(HasSubstr("face -y was not turned"), HasSubstr("uT")));
    // The span it names is the readings' own: ten identical readings span nothing.
    std::erase_if(samples, [](const Sample& s) { return s.face == Face::MinusY; });
    for (int i = 0; i < 10; ++i) samples.push_back({recorder.ideal_counts(), Face::MinusY, std::nullopt});
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples); }), HasSubstr("face -y was not turned (its readings span 0 uT"));
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples); }), HasSubstr(" uT, under 20 % of the field)")) << "the limit named";
}

TEST(FitHybridRefusals, EllipsoidStageNamesItself) {
    sim::SensorModel recorder = random_sensor_model(12);
    Samples samples;
    for (int i = 0; i < 30; ++i) samples.push_back({recorder.sample_counts(), std::nullopt, std::nullopt});
    samples.push_back({recorder.sample_counts(), Face::PlusZ, 0.0});
    EXPECT_THAT(fit_error_of([&] { fit_hybrid(samples); }), AllOf(HasSubstr("hybrid, ellipsoid stage"), HasSubstr("too few")));
}
