// The fits' individual decisions, each stated exactly on noise-free (unrounded) readings where
// the maths is exact: one common scale for the columns, the quantisation floor of the noise, the
// degrees of freedom of the noise estimate, the turn-label tolerance, the vertical-field floor,
// the ellipse centre on uneven turns, the plane refusal and the wrapped coverage gap. Each test
// was written against a mutation that survived the rest of the suite (tools/mutants/).
#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/planar_ellipse.hpp"
#include "magcald/core/units.hpp"
#include "test_errors_support.hpp"
#include "test_fit_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <regex>
#include <string>
#include <vector>

using namespace magcald;
using magcald::test::fit_error_of;
using magcald::test::kCountsToUt;
using magcald::test::level_heading_error;
using ::testing::HasSubstr;

namespace {

constexpr double kGain = 1090.0;
// Rounding to whole counts alone: 1/sqrt(12) count (the floor face_centres.cpp never goes under).
const double kQuantisationCounts = 1.0 / std::sqrt(12.0);

// A sensor with unequal axis gains (the error the common scale must keep), non-orthogonal axes
// and a hard-iron offset; no noise (readings are taken unrounded, from ideal_counts()).
sim::SensorModel gain_mismatched_model(double inclination_deg = 65.0, double total_ut = 50.0) {
    sim::ErrorBudget budget;
    budget.gain_error = {0.05, -0.05, 0.02};
    budget.nonorthogonality_deg = {1.0, -0.5, 0.7};
    sim::SensorErrors errors;
    errors.distortion = sim::make_distortion(budget);
    errors.offset_ut = {12.0, -7.0, 4.0};
    return sim::SensorModel(sim::WorldField{total_ut, inclination_deg}, errors, kGain, 1);
}

// `count` readings per face evenly over its turn; face +x turned only `plus_x_span_deg`.
Samples ideal_whole_turns(sim::SensorModel& model, int count, double plus_x_span_deg = 360.0) {
    Samples samples;
    for (Face face : kAllFaces) {
        const double span = face == Face::PlusX ? plus_x_span_deg : 360.0;
        for (int i = 0; i < count; ++i) {
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 7.0 + span * i / count));
            samples.push_back({model.ideal_counts(), face, std::nullopt});
        }
    }
    return samples;
}

// The paper's positions, unrounded: `per_position` copies of the reading at turn 0 and at 180.
Samples ideal_positions(sim::SensorModel& model, int per_position) {
    Samples samples;
    for (Face face : kAllFaces) {
        for (double turn : {0.0, 180.0}) {
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
            for (int i = 0; i < per_position; ++i) samples.push_back({model.ideal_counts(), face, turn});
        }
    }
    return samples;
}

}  // namespace

// C = d / (2V) with one V for all three columns: M A is then a multiple of the identity (the
// mean column length), so the corrected field is the true field times one number and every
// heading is exact, even with the column-scale refinement off. Normalising each column on its
// own would turn the 5 % gain mismatch into about 1.4 degrees of heading error.
TEST(FitDecisions, SixFaceUsesOneCommonScaleForTheThreeColumns) {
    sim::SensorModel model = gain_mismatched_model();
    const Samples samples = ideal_whole_turns(model, 72);
    FitOptions options;
    options.refine_axis_scales = false;
    const Calibration cal = fit_six_face(samples, options);
    const Eigen::Matrix3d& a = model.errors().distortion;
    const double mean_column = (a.col(0).norm() + a.col(1).norm() + a.col(2).norm()) / 3.0;
    const Eigen::Matrix3d product = cal.matrix * a;
    EXPECT_LT((product - mean_column * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-9) << product;
    EXPECT_LT(level_heading_error(cal, model).max_deg, 1e-6);
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 1e-9);
}

// On readings with no noise at all the measured residuals are ~0, but readings are whole counts:
// the estimate never drops under the 1/sqrt(12) count of rounding.
TEST(FitDecisions, TheNoiseEstimateNeverDropsUnderTheQuantisationFloor) {
    sim::SensorModel model = gain_mismatched_model();
    EXPECT_DOUBLE_EQ(fit_six_face(ideal_whole_turns(model, 72)).quality.noise_ut, kQuantisationCounts * kCountsToUt);
    EXPECT_DOUBLE_EQ(fit_seed(ideal_positions(model, 5)).quality.noise_ut, kQuantisationCounts * kCountsToUt);
}

// Pooled over the positions: noise^2 = sum of squared residuals / (3 (n - 1)) per position (the
// mean of each position is fitted). Two readings m +- e per position: residuals 2 |e|^2, 3
// degrees of freedom, so the noise is exactly sqrt(2/3) |e|.
TEST(FitDecisions, TheSeedNoiseEstimateCountsEachPositionsMeanAsFitted) {
    sim::SensorModel model = gain_mismatched_model();
    const Samples means = ideal_positions(model, 1);
    const Eigen::Vector3d e(3.0, 1.0, -2.0);
    Samples samples;
    for (const Sample& s : means) {
        samples.push_back({s.raw + e, s.face, s.turn_deg});
        samples.push_back({s.raw - e, s.face, s.turn_deg});
    }
    const Calibration cal = fit_seed(samples);
    EXPECT_NEAR(cal.quality.noise_ut, std::sqrt(2.0 / 3.0) * e.norm() * kCountsToUt, 1e-12);
    // The centres are the means: the readings' deviations cancel exactly.
    EXPECT_LT((cal.offset_ut - fit_seed(means).offset_ut).norm(), 1e-9);
}

// The whole-face centres group labels exactly the tolerance apart into one position: one of
// +z's readings at 180 labelled 179.5 leaves the centres and the noise (from each position's
// scatter about its mean) exactly as they were.
TEST(FitDecisions, SixFaceCentresGroupLabelsTheToleranceApartAsOnePosition) {
    sim::SensorModel model = gain_mismatched_model();
    Samples samples = ideal_positions(model, 4);
    for (std::size_t i = 0; i < samples.size(); ++i)  // a scatter for the noise to measure
        samples[i].raw += Eigen::Vector3d(double(i % 3) - 1.0, double(i / 3 % 3) - 1.0, i % 2 ? 1.0 : -1.0);
    const FaceCentres reference = six_face_centres(samples, CentreOptions{});
    ASSERT_TRUE(reference.noise_measured);
    const auto last_at_180 = std::find_if(samples.rbegin(), samples.rend(), [](const Sample& s) {
        return s.face == Face::PlusZ && s.turn_deg == 180.0;
    });
    ASSERT_NE(last_at_180, samples.rend());
    last_at_180->turn_deg = 180.0 - kPositionToleranceDeg;
    const FaceCentres relabelled = six_face_centres(samples, CentreOptions{});
    EXPECT_EQ(relabelled.noise_ut, reference.noise_ut);
    for (Face face : kAllFaces) EXPECT_EQ(relabelled[face].centre_ut, reference[face].centre_ut) << face_name(face);
}

// The faces' figure groups labels into positions as the centres do: one +z reading at 180
// labelled 179.5 (the tolerance's limit) and one at 0 labelled 359.8 (across 0/360) leave it as
// it was, while 178 is a position of its own and changes it.
TEST(FitDecisions, TheFacesFigureGroupsLabelsAsTheCentresDo) {
    sim::SensorModel model = gain_mismatched_model();
    Samples samples = ideal_positions(model, 4);
    for (std::size_t i = 0; i < samples.size(); ++i)  // a scatter, for a figure above zero
        samples[i].raw += Eigen::Vector3d(double(i % 3) - 1.0, double(i / 3 % 3) - 1.0, i % 2 ? 1.0 : -1.0);
    const Calibration cal = fit_six_face(samples);
    const double reference = faces_heading_error_deg(cal, samples, 0.1);
    ASSERT_GT(reference, 0.0);
    const auto relabelled = [&](double from, double to) {
        Samples out = samples;
        const auto last = std::find_if(out.rbegin(), out.rend(),
                                       [&](const Sample& s) { return s.face == Face::PlusZ && s.turn_deg == from; });
        last->turn_deg = to;
        return out;
    };
    EXPECT_EQ(faces_heading_error_deg(cal, relabelled(180.0, 180.0 - kPositionToleranceDeg), 0.1), reference);
    EXPECT_EQ(faces_heading_error_deg(cal, relabelled(0.0, 359.8), 0.1), reference);
    EXPECT_NE(faces_heading_error_deg(cal, relabelled(180.0, 178.0), 0.1), reference);
}

// Two positions pair when they are 180 degrees apart within the tolerance, its limit included:
// +z's second position labelled 180.5 still pairs with its 0 (the same centres), at 181 it does
// not and +z has no pair.
TEST(FitDecisions, PositionsPairAtExactly180PlusTheTolerance) {
    sim::SensorModel model = gain_mismatched_model();
    const Samples samples = ideal_positions(model, 4);
    const FaceCentres reference = six_face_centres(samples, CentreOptions{});
    const auto relabelled = [&](double turn) {
        Samples out = samples;
        for (Sample& s : out)
            if (s.face == Face::PlusZ && s.turn_deg == 180.0) s.turn_deg = turn;
        return out;
    };
    const FaceCentres at_limit = six_face_centres(relabelled(180.0 + kPositionToleranceDeg), CentreOptions{});
    EXPECT_EQ(at_limit[Face::PlusZ].centre_ut, reference[Face::PlusZ].centre_ut);
    EXPECT_THROW(six_face_centres(relabelled(181.0), CentreOptions{}), FitError);
}

// Turn labels within 0.5 degrees are one position ("180" and "179.8" are the same place); a
// position 3 degrees away is another one, which the seed method (positions 0 and 180 only) must
// leave out entirely.
TEST(FitDecisions, TurnLabelsHalfADegreeApartAreOnePositionThreeDegreesApartAreNot) {
    sim::SensorModel model = gain_mismatched_model();
    const Samples plain = ideal_positions(model, 4);
    const Calibration reference = fit_seed(plain);

    Samples with_stray = plain;
    for (Face face : kAllFaces) {
        model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 183.0));
        for (int i = 0; i < 4; ++i) with_stray.push_back({model.ideal_counts(), face, 183.0});
    }
    const Calibration stray = fit_seed(with_stray);
    EXPECT_LT((stray.matrix - reference.matrix).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((stray.offset_ut - reference.offset_ut).norm(), 1e-12);

    Samples relabelled = plain;
    for (Sample& s : relabelled)
        if (s.turn_deg && *s.turn_deg == 180.0 && s.face == Face::PlusZ) s.turn_deg = 179.6;
    const Calibration same = fit_seed(relabelled);
    EXPECT_LT((same.matrix - reference.matrix).cwiseAbs().maxCoeff(), 1e-12);

    for (Sample& s : relabelled)
        if (s.turn_deg && *s.turn_deg == 179.6) s.turn_deg = 179.5;  // the tolerance itself
    const Calibration at_tolerance = fit_seed(relabelled);
    EXPECT_LT((at_tolerance.matrix - reference.matrix).cwiseAbs().maxCoeff(), 1e-12) << "0.5 degrees off is still 180";

    for (Sample& s : relabelled)
        if (s.turn_deg && *s.turn_deg == 179.5) s.turn_deg = 179.4;
    EXPECT_THAT(fit_error_of([&] { fit_seed(relabelled); }), HasSubstr("face +z has no sample at turn 180"));
}

// Turn labels are compared the shorter way round: 359.7 is 0.3 degrees from 0 (someone who
// turned the brick a hair past a full turn), the position at 0, not one 359.7 degrees away.
TEST(FitDecisions, ATurnLabelJustShortOfAFullTurnIsThePositionAtZero) {
    EXPECT_NEAR(turn_distance_deg(359.7, 0.0), 0.3, 1e-9);
    EXPECT_NEAR(turn_distance_deg(10.0, 350.0), 20.0, 1e-9);
    EXPECT_NEAR(turn_distance_deg(-10.0, 10.0), 20.0, 1e-9);
    EXPECT_NEAR(turn_distance_deg(90.0, 270.0), 180.0, 1e-9);
    EXPECT_NEAR(turn_distance_deg(0.0, 181.0), 179.0, 1e-9);

    sim::SensorModel model = gain_mismatched_model();
    const Samples plain = ideal_positions(model, 4);
    Samples across_north = plain;
    for (Sample& s : across_north)
        if (s.turn_deg && *s.turn_deg == 0.0 && s.face == Face::MinusY) s.turn_deg = 359.7;
    const Calibration same = fit_seed(across_north);
    EXPECT_LT((same.matrix - fit_seed(plain).matrix).cwiseAbs().maxCoeff(), 1e-12) << "359.7 is the position at 0";
}

// The floor is on the vertical field |V| = |d_k| / 2, not on the axis vector: with V = 1.5 uT
// (|d| = 3 uT, far above the noise of noise-free data) the fit refuses, with 2.5 uT it works.
TEST(FitDecisions, TheVerticalFieldFloorIsOnHalfTheAxisVector) {
    const double total = 50.0;
    const auto inclination_for = [&](double vertical_ut) { return std::asin(vertical_ut / total) / kDegToRad; };
    sim::SensorModel weak = gain_mismatched_model(inclination_for(1.5), total);
    const std::string refusal = fit_error_of([&] { fit_six_face(ideal_whole_turns(weak, 72)); });
    EXPECT_THAT(refusal, HasSubstr("the vertical field is too weak"));
    // And it says so: the vertical field it states is half the axis vector it states.
    std::smatch said;
    ASSERT_TRUE(std::regex_search(refusal, said, std::regex(R"(axis vector is (\S+) uT long \(vertical field about (\S+) uT\))")))
        << refusal;
    EXPECT_NEAR(std::stod(said[2].str()), std::stod(said[1].str()) / 2.0, 0.01 * std::stod(said[1].str())) << refusal;

    sim::SensorModel enough = gain_mismatched_model(inclination_for(2.5), total);
    const Calibration cal = fit_six_face(ideal_whole_turns(enough, 72));
    EXPECT_NEAR(std::abs(cal.quality.vertical_field_ut), 2.5 * cal.quality.mean_field_ut / total, 1e-6);
}

// A whole-turn face must cover 270 degrees (min_turn_coverage_deg): 200 degrees is refused,
// naming the face, 280 is fitted.
TEST(FitDecisions, AWholeTurnMustCoverThreeQuartersOfTheTurn) {
    sim::SensorModel model = gain_mismatched_model();
    const std::string refusal = fit_error_of([&] { fit_six_face(ideal_whole_turns(model, 72, 200.0)); });
    EXPECT_THAT(refusal, HasSubstr("face +x: the whole-turn samples cover only"));
    EXPECT_THAT(refusal, HasSubstr("need at least 270"));
    EXPECT_NO_THROW(fit_six_face(ideal_whole_turns(model, 72, 280.0)));
}

// Each axis vector must stand 100 times above its own uncertainty. Two readings m +- e per
// position give a known noise sigma = sqrt(2/3) |e|; a pair's centre has sigma / 2 per axis, an
// axis vector (two centres) sigma / sqrt(2). With V = 5 uT (|d| about 10 uT) and sigma = 0.5 uT
// the margin is about 28: refused for the noise, though |V| is well above the 2 uT floor. The
// same geometry with a twentieth of the noise passes.
TEST(FitDecisions, AnAxisVectorMustStandAHundredTimesAboveItsNoise) {
    const double total = 50.0;
    sim::SensorModel model = gain_mismatched_model(std::asin(5.0 / total) / kDegToRad, total);
    const Samples means = ideal_positions(model, 1);
    const auto with_noise = [&](double sigma_ut) {
        const Eigen::Vector3d e = Eigen::Vector3d(1.0, -1.0, 1.0).normalized() * sigma_ut / std::sqrt(2.0 / 3.0) / kCountsToUt;
        Samples samples;
        for (const Sample& s : means) {
            samples.push_back({s.raw + e, s.face, s.turn_deg});
            samples.push_back({s.raw - e, s.face, s.turn_deg});
        }
        return samples;
    };
    const std::string refusal = fit_error_of([&] { fit_seed(with_noise(0.5)); });
    EXPECT_THAT(refusal, HasSubstr("the vertical field is too weak"));
    EXPECT_THAT(refusal, HasSubstr("times its noise of"));
    EXPECT_THAT(refusal, HasSubstr("(need 100 times"));
    // The figures it quotes agree: the ratio is the length over the noise (not 0 for a noise
    // under 1 uT).
    std::smatch m;
    ASSERT_TRUE(std::regex_search(refusal, m, std::regex(R"(is ([0-9.]+) uT long .* uT\), ([0-9.]+) times its noise of ([0-9.]+) uT)")))
        << refusal;
    const double length = std::stod(m[1]), ratio = std::stod(m[2]), noise = std::stod(m[3]);
    EXPECT_LT(noise, 1.0);
    EXPECT_NEAR(ratio, length / noise, 0.02 * ratio) << refusal;
    EXPECT_NO_THROW(fit_seed(with_noise(0.025)));
}

// Recovered axes with a condition number above 10 are refused (here an axis with a fourteenth of
// the others' gain: condition 14); at condition 5 they are accepted.
TEST(FitDecisions, AxesWithAConditionNumberAboveTenAreRefused) {
    const auto model_with_z_gain = [](double z_gain) {
        sim::SensorErrors errors;
        errors.distortion = Eigen::Vector3d(1.0, 1.0, z_gain).asDiagonal();
        return sim::SensorModel(sim::WorldField{50.0, 65.0}, errors, kGain, 1);
    };
    sim::SensorModel flat = model_with_z_gain(1.0 / 14.0);
    const std::string refusal = fit_error_of([&] { fit_six_face(ideal_whole_turns(flat, 72)); });
    EXPECT_THAT(refusal, HasSubstr("ill-conditioned (condition number 14"));
    sim::SensorModel fine = model_with_z_gain(0.2);
    EXPECT_NO_THROW(fit_six_face(ideal_whole_turns(fine, 72)));
}

// Points on an exact ellipse, bunched on one side of the turn: their mean is far from the centre,
// the conic's centre is the centre.
TEST(FitDecisions, TheEllipseCentreIsTheConicsNotTheMeanOfUnevenPoints) {
    const Eigen::Vector3d centre(20.0, -35.0, 8.0);
    const Eigen::Vector3d u = Eigen::Vector3d(1.0, 0.2, 0.1).normalized();
    const Eigen::Vector3d v = u.cross(Eigen::Vector3d(0.1, -0.3, 1.0)).normalized();
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 60; ++i) {
        // Two thirds of the points in a quarter of the turn.
        const double t = i < 40 ? 90.0 * i / 40.0 : 90.0 + 270.0 * (i - 40) / 20.0;
        points.push_back(centre + 30.0 * std::cos(t * kDegToRad) * u + 27.0 * std::sin(t * kDegToRad) * v);
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    ASSERT_GT((mean - centre).norm(), 5.0);  // the test means something only if the mean is off
    const PlanarEllipse e = fit_planar_ellipse(points, "uneven turn");
    EXPECT_LT((e.centre - centre).norm(), 1e-9) << e.centre.transpose();
}

// A "turn" whose out-of-plane scatter is a tenth of its in-plane spread (eigenvalue ratio 10,
// under the 25 the fit demands) is refused; the same at a ratio of 50 is fitted.
TEST(FitDecisions, SamplesThatHardlySpreadAcrossAPlaneAreRefused) {
    const auto turn_with_ratio = [](double ratio) {
        // In-plane eigenvalues N r^2 / 2 each, out-of-plane N s^2: ratio = r^2 / (2 s^2).
        const double r = 20.0, s = r / std::sqrt(2.0 * ratio);
        std::vector<Eigen::Vector3d> points;
        for (int i = 0; i < 72; ++i) {
            const double t = 5.0 * i * kDegToRad;
            points.emplace_back(r * std::cos(t), r * std::sin(t), (i % 2 == 0 ? s : -s));
        }
        return points;
    };
    try {
        fit_planar_ellipse(turn_with_ratio(10.0), "thick turn");
        ADD_FAILURE() << "a turn with an eigenvalue ratio of 10 was fitted";
    } catch (const FitError& e) {
        EXPECT_THAT(std::string(e.what()), HasSubstr("hardly spread across a plane"));
    }
    EXPECT_NO_THROW(fit_planar_ellipse(turn_with_ratio(50.0), "thin turn"));
}

// The largest gap may straddle -180/+180 degrees of the angles the fit measures in its plane.
// Where those angles start depends on the sign of an eigenvector, so the same part turn is tried
// as it is and mirrored through its centre (same scatter, so the same plane axes, and the gap on
// the other side): in one of the two the gap wraps. An ellipse elongated along x puts the plane's
// first axis along x, where the gap is. Parameter angles -100..100 every 5 degrees.
TEST(FitDecisions, CoverageCountsTheGapAcrossMinus180) {
    const Eigen::Vector3d centre(10.0, 0.0, 3.0);
    std::vector<Eigen::Vector3d> points;
    for (int deg = -100; deg <= 100; deg += 5)
        points.push_back(centre + Eigen::Vector3d(40.0 * std::cos(deg * kDegToRad), 12.0 * std::sin(deg * kDegToRad), 0.0));
    // The gap runs between the end points, across -x: seen from the centre they lie at +-end.
    const Eigen::Vector3d end = points.back() - centre;
    const double expected = 2.0 * std::atan2(end.y(), end.x()) / kDegToRad;
    std::vector<Eigen::Vector3d> mirrored;
    for (const auto& p : points) mirrored.push_back(2.0 * centre - p);
    EXPECT_NEAR(fit_planar_ellipse(points, "part turn").coverage_deg, expected, 1e-6);
    EXPECT_NEAR(fit_planar_ellipse(mirrored, "mirrored part turn").coverage_deg, expected, 1e-6);
}

// A gap next to the -x end of an elongated part turn: one reading at -175 degrees (parameter
// angle), then none until -100, then every 5 degrees to 175. The coverage is the turn's own,
// whichever way round it lies: the same in all four of its reflections (through its centre,
// across its long axis, both), whatever signs the plane's axes come out with for each.
TEST(FitDecisions, CoverageIsTheSameInEveryReflectionOfTheTurn) {
    const Eigen::Vector3d centre(10.0, 0.0, 3.0);
    const auto at = [&](int deg) -> Eigen::Vector3d {  // a vector, not an expression of a temporary
        return centre + Eigen::Vector3d(40.0 * std::cos(deg * kDegToRad), 12.0 * std::sin(deg * kDegToRad), 0.0);
    };
    const auto polar = [&](int deg) { return std::atan2((at(deg) - centre).y(), (at(deg) - centre).x()) / kDegToRad; };
    const double expected = 360.0 - (polar(-100) - polar(-175));
    for (const double sx : {1.0, -1.0}) {
        for (const double sy : {1.0, -1.0}) {
            std::vector<Eigen::Vector3d> points;
            const auto add = [&](int deg) { points.push_back(centre + Eigen::Vector3d(sx, sy, 1.0).cwiseProduct(at(deg) - centre)); };
            add(-175);
            for (int deg = -100; deg <= 175; deg += 5) add(deg);
            EXPECT_NEAR(fit_planar_ellipse(points, "part turn").coverage_deg, expected, 1e-6) << sx << " " << sy;
        }
    }
}

// A brick rocking through its turns (issue #22, finding 7): every reading tipped by 4 degrees
// about a random level axis. A tip moves a reading V / H times further across the face's up
// axis than along it, so the centres scatter by the readings' in-plane distance from their
// ellipses, not by the noise pooled with the out-of-plane part (a third less at 65 degrees of
// inclination): the expected error said less than the true one, and below half of it in a
// quarter of the estimate study's runs (the issue's example: 0.62 deg said, 1.45 true).
// The two noise figures on one rocked recording, from each whole turn's ellipse: the noise pools
// all the turns' residuals over 2N - 8 degrees of freedom a turn (the plane's three unknowns and
// the conic's five), the centre noise their in-plane distances over N - 5 (the conic's five).
TEST(FitDecisions, TheCentreNoisePoolsTheTurnsInPlaneResidualsOverNMinusFive) {
    sim::SensorModel model = magcald::test::random_model(100, 65.0);
    std::mt19937_64 rng(0);
    std::uniform_real_distribution<double> direction(0.0, 2.0 * M_PI);
    Samples rocking;
    std::array<std::vector<Eigen::Vector3d>, 6> readings_ut;
    for (Face face : kAllFaces) {
        for (int i = 0; i < 300; ++i) {
            const double a = direction(rng);
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), 360.0 * i / 300.0,
                                                        4.0 * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)));
            rocking.push_back({model.sample_counts(), face, std::nullopt});
            readings_ut[static_cast<std::size_t>(face)].push_back(rocking.back().raw * 100.0 / 1090.0);
        }
    }
    double all_sq = 0.0, all_dof = 0.0, in_plane_sq = 0.0, in_plane_dof = 0.0;
    for (const auto& points : readings_ut) {
        const PlanarEllipse e = fit_planar_ellipse(points, "a rocked turn");
        all_sq += e.point_count * (e.rms_in_plane * e.rms_in_plane + e.rms_out_of_plane * e.rms_out_of_plane);
        all_dof += 2.0 * e.point_count - 8.0;
        in_plane_sq += e.point_count * e.rms_in_plane * e.rms_in_plane;
        in_plane_dof += e.point_count - 5.0;
    }
    const FaceCentres centres = six_face_centres(rocking, CentreOptions{});
    const double noise = std::sqrt(all_sq / all_dof), centre_noise = std::sqrt(in_plane_sq / in_plane_dof);
    ASSERT_GT(centre_noise, noise) << "the rocking's in-plane part decides";
    EXPECT_NEAR(centres.noise_ut, noise, 1e-9 * noise);
    EXPECT_NEAR(centres.centre_noise_ut, centre_noise, 1e-9 * centre_noise);
}

// The fewest readings a whole turn takes (six: the conic's five unknowns and one to spare) on one
// face, the other five by their positions: the in-plane residuals then have one degree of
// freedom in all, and still count (the positions add none). Only the turn rocks (4 degrees), so
// its in-plane scatter is well over the noise.
TEST(FitDecisions, ASingleTurnOfSixReadingsStillGivesTheCentreNoise) {
    sim::SensorModel model = magcald::test::random_model(100, 65.0);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> direction(0.0, 2.0 * M_PI);
    Samples samples;
    std::vector<Eigen::Vector3d> turn_ut;
    for (Face face : kAllFaces) {
        const bool whole_turn = face == Face::PlusZ;
        for (int i = 0; i < (whole_turn ? 6 : 20); ++i) {
            const double a = direction(rng);
            const double turn = whole_turn ? 60.0 * i : 180.0 * (i % 2);
            const double tip_deg = whole_turn ? 4.0 : 0.0;  // the turn rocks, the positions are still
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn,
                                                        tip_deg * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)));
            samples.push_back({model.sample_counts(), face, whole_turn ? std::nullopt : std::optional<double>(turn)});
            if (whole_turn) turn_ut.push_back(samples.back().raw * kCountsToUt);
        }
    }
    const PlanarEllipse e = fit_planar_ellipse(turn_ut, "six readings");
    ASSERT_EQ(e.point_count, 6);
    const FaceCentres centres = six_face_centres(samples, CentreOptions{});
    const double in_plane = std::sqrt(6.0 * e.rms_in_plane * e.rms_in_plane / 1.0);
    ASSERT_GT(in_plane, 1.5 * centres.noise_ut) << "the turn's in-plane part decides";
    EXPECT_NEAR(centres.centre_noise_ut, in_plane, 1e-9 * in_plane);
}

TEST(FitDecisions, ARockingBricksExpectedErrorCountsTheScatterInTheFacesPlanes) {
    std::vector<double> ratios;
    const int runs = 20;
    for (int run = 0; run < runs; ++run) {
        sim::SensorModel model = magcald::test::random_model(100 + static_cast<std::uint64_t>(run), 65.0);
        std::mt19937_64 rng(static_cast<std::uint64_t>(run));
        std::uniform_real_distribution<double> direction(0.0, 2.0 * M_PI);
        Samples rocking, still;
        for (Face face : kAllFaces) {
            for (int i = 0; i < 300; ++i) {
                const double a = direction(rng), turn = 360.0 * i / 300.0;
                model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn,
                                                            4.0 * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)));
                rocking.push_back({model.sample_counts(), face, std::nullopt});
                model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
                still.push_back({model.sample_counts(), face, std::nullopt});
            }
        }
        const FaceCentres rocked = six_face_centres(rocking, CentreOptions{});
        EXPECT_GT(rocked.centre_noise_ut, 1.2 * rocked.noise_ut) << "run " << run;
        const FaceCentres calm = six_face_centres(still, CentreOptions{});
        EXPECT_LT(calm.centre_noise_ut, 1.1 * calm.noise_ut) << "run " << run << ": the noise alone is the same";
        const Calibration cal = fit_six_face(rocking);
        const double truth = level_heading_error(cal, model).rms_deg;
        ratios.push_back(cal.quality.expected_heading_error_deg / truth);
    }
    std::sort(ratios.begin(), ratios.end());
    // Before: median 0.75, the 20th percentile 0.44 (a fifth of the runs told under half).
    EXPECT_GE(ratios[runs / 2], 0.8) << "the median of expected / true error";
    EXPECT_GE(ratios[runs / 5], 0.5) << "the 20th percentile: four in five runs told at least half the true error";
}
