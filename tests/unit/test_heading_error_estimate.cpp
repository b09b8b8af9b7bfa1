// The expected heading error a fit reports (finish_heading_error_estimate): honest when the
// person calibrating was sloppy. Each mistake of the issue is recorded on the simulated
// sensor, and the estimate is set against the true error over level headings.
#include "magcald/cli/calibrate_report.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/units.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "test_fit_support.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace magcald {
namespace {

using test::level_heading_error;
using Parts = Quality::EstimateParts;

constexpr double kInclinationDeg = 65.0;

sim::SensorModel make_sensor(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    return sim::SensorModel(sim::WorldField{50.0, kInclinationDeg}, sim::random_sensor(sim::RandomSensorSpec{}, rng),
                            1090.0, seed + 1);
}

FitOptions at_the_place(bool place_known = true) {
    FitOptions options;
    if (place_known) {
        options.expected_field_ut = 50.0;
        options.expected_inclination_deg = kInclinationDeg;
    }
    return options;
}

// The field F along each of the six axis directions.
std::vector<Eigen::Vector3d> six_axes(double field) {
    std::vector<Eigen::Vector3d> axes;
    for (int k = 0; k < 3; ++k)
        for (double sign : {1.0, -1.0}) axes.push_back(sign * field * Eigen::Vector3d::Unit(k));
    return axes;
}

// The linear model's figure on field vectors with a known answer: the six axis directions of
// a field F give X^T X = diag(2 F^2 I, 6) (in units of F), so every level reading has
// q = 1/2 + 1/6 and the estimate is (sigma / H) sqrt(2/3) radians.
TEST(ExpectedHeadingError, SixAxisDirectionsGiveTheLinearModelsExactFigure) {
    const double field = 50.0, inclination = 65.0 * kDegToRad, sigma = 0.3;
    const double horizontal = field * std::cos(inclination), vertical = -field * std::sin(inclination);
    EXPECT_NEAR(expected_heading_error_deg(six_axes(field), sigma, horizontal, vertical),
                kRadToDeg * sigma / horizontal * std::sqrt(2.0 / 3.0), 1e-12);
}

// The figure is the mean over the whole level turn, not over the headings the readings favour:
// readings crowded about one heading (the six axes, then twenty more near +x) give the same
// figure turned about the vertical by any multiple of the 5 degree step it averages over.
TEST(ExpectedHeadingError, IsTheMeanOverTheWholeTurnWhereverTheReadingsCrowd) {
    const double field = 50.0, inclination = 65.0 * kDegToRad, sigma = 0.3;
    const double horizontal = field * std::cos(inclination), vertical = -field * std::sin(inclination);
    std::vector<Eigen::Vector3d> crowded = six_axes(field);
    for (int i = 0; i < 20; ++i) {
        const double psi = (i - 10) * 2.0 * kDegToRad;
        crowded.emplace_back(horizontal * std::cos(psi), horizontal * std::sin(psi), vertical);
    }
    const double figure = expected_heading_error_deg(crowded, sigma, horizontal, vertical);
    for (const double turn_deg : {90.0, 135.0, 250.0}) {
        const Eigen::Matrix3d turn = Eigen::AngleAxisd(turn_deg * kDegToRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        std::vector<Eigen::Vector3d> turned;
        for (const Eigen::Vector3d& b : crowded) turned.push_back(turn * b);
        EXPECT_NEAR(expected_heading_error_deg(turned, sigma, horizontal, vertical), figure, 1e-9 * figure)
            << turn_deg;
    }
}

// With no horizontal field there is no heading: the figure is infinite, for any noise, none
// too (0 / 0 would be NaN, which every limit it is held to would let pass).
TEST(ExpectedHeadingError, NoHorizontalFieldGivesInfinityWhateverTheNoise) {
    std::vector<Eigen::Vector3d> vectors;
    for (int axis = 0; axis < 3; ++axis)
        for (const double sign : {1.0, -1.0}) vectors.push_back(50.0 * sign * Eigen::Vector3d::Unit(axis));
    for (const double sigma : {0.3, 0.0}) {
        EXPECT_TRUE(std::isinf(expected_heading_error_deg(vectors, sigma, 0.0, -50.0))) << "sigma " << sigma;
        EXPECT_TRUE(std::isfinite(expected_heading_error_deg(vectors, sigma, 21.0, -45.0))) << "sigma " << sigma;
    }
}

// Field vectors that do not span the model (a level turn: every reading's vertical the same,
// so the model cannot tell the z offset from the z scale) give no estimate, not a figure.
TEST(ExpectedHeadingError, FieldVectorsThatDoNotSpanTheModelGiveInfinity) {
    const double horizontal = 21.0, vertical = -45.0;
    std::vector<Eigen::Vector3d> level_turn;
    for (int step = 0; step < 36; ++step) {
        const double psi = step * 10.0 * kDegToRad;
        level_turn.emplace_back(horizontal * std::cos(psi), horizontal * std::sin(psi), vertical);
    }
    EXPECT_TRUE(std::isinf(expected_heading_error_deg(level_turn, 0.3, horizontal, vertical)));
    level_turn.emplace_back(horizontal, 0.0, -vertical);   // one reading upside down spans it
    EXPECT_TRUE(std::isfinite(expected_heading_error_deg(level_turn, 0.3, horizontal, vertical)));
}

// Where "do not span" begins: a pivot of the normal matrix under 1e-12 of its trace. Four
// readings (scaled by the field, 5 here) at (+-1, 0, d) and (0, +-1, -d) make it diagonal,
// (2, 2, 4 d^2, 4), its trace 8 + 4 d^2: the z pivot 4 d^2 at 1.5e-12 of the trace still spans
// the model, at 0.5e-12 it does not.
TEST(ExpectedHeadingError, ThePivotLimitIsOnePartInATrillionOfTheTrace) {
    const double horizontal = 3.0, vertical = 4.0;  // a field of exactly 5
    for (const double share : {1.5e-12, 0.5e-12}) {
        const double d = std::sqrt(share * 8.0 / 4.0);
        const std::vector<Eigen::Vector3d> flat{5.0 * Eigen::Vector3d(1, 0, d), 5.0 * Eigen::Vector3d(-1, 0, d),
                                                5.0 * Eigen::Vector3d(0, 1, -d), 5.0 * Eigen::Vector3d(0, -1, -d)};
        EXPECT_EQ(std::isfinite(expected_heading_error_deg(flat, 0.3, horizontal, vertical)), share > 1e-12)
            << "a pivot of " << share << " of the trace";
    }
}

// Six level whole turns of a field exactly (F, dipping V), in counts of an identity
// calibration, each reading off by `sigma` uT of white noise per axis.
// The field face `face` up reads at turn psi: `vertical` along its up axis (signed by the face),
// `horizontal` turning in the plane of the other two.
Eigen::Vector3d level_turn_field(Face face, double horizontal, double vertical, double psi) {
    const int k = face_axis(face);
    Eigen::Vector3d b;
    b[k] = face_sign(face) * vertical;
    b[(k + 1) % 3] = horizontal * std::cos(psi);
    b[(k + 2) % 3] = horizontal * std::sin(psi);
    return b;
}

Samples exact_face_turns(double horizontal, double vertical, double sigma, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 1.0);  // scaled below: a distribution of sigma 0 is not one
    Samples samples;
    for (Face face : kAllFaces) {
        for (int step = 0; step < 90; ++step) {
            Eigen::Vector3d b = level_turn_field(face, horizontal, vertical, step * 4.0 * kDegToRad);
            if (sigma > 0.0) b += sigma * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
            samples.push_back({b * 1090.0 / 100.0, face, std::nullopt});
        }
    }
    return samples;
}

Calibration identity_six_face() {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    cal.gain_lsb_per_gauss = 1090.0;
    return cal;
}

// Face rows on the field's own sphere, exactly: the figure is the linear model's for those
// vectors at the noise given, the field-strength residual (zero) adding nothing.
TEST(ExpectedHeadingError, ExactFaceRowsGiveTheLinearModelsFigureAtTheNoiseGiven) {
    const double horizontal = 21.0, vertical = -45.0;
    const Samples samples = exact_face_turns(horizontal, vertical, 0.0, 1);
    std::vector<Eigen::Vector3d> vectors;
    for (const Sample& s : samples) vectors.push_back(counts_to_microtesla(s.raw, 1090.0));
    const Calibration cal = identity_six_face();
    EXPECT_NEAR(face_rows_heading_error_deg(cal, samples, 0.3),
                expected_heading_error_deg(vectors, 0.3, horizontal, vertical), 1e-9);
    EXPECT_LT(face_rows_heading_error_deg(cal, samples, 0.0), 1e-5) << "no noise, no residual: no error";
    // Near a magnetic pole too: with 0.5 uT of horizontal field the figure is the model's at 0.5 uT.
    const Samples near_pole = exact_face_turns(0.5, vertical, 0.0, 1);
    std::vector<Eigen::Vector3d> near_pole_vectors;
    for (const Sample& s : near_pole) near_pole_vectors.push_back(counts_to_microtesla(s.raw, 1090.0));
    const double near_pole_expected = expected_heading_error_deg(near_pole_vectors, 0.3, 0.5, vertical);
    EXPECT_NEAR(face_rows_heading_error_deg(cal, near_pole, 0.3), near_pole_expected, 1e-6 * near_pole_expected);
    // Only face rows count: free rows among them change nothing.
    Samples with_free = samples;
    for (int i = 0; i < 10; ++i) with_free.push_back({Eigen::Vector3d(300.0 + i, -200.0, 100.0), std::nullopt, std::nullopt});
    EXPECT_EQ(face_rows_heading_error_deg(cal, with_free, 0.3), face_rows_heading_error_deg(cal, samples, 0.3));
    // Rows whose strength scatters more than the noise given (0.5 uT of noise, 0.01 said): the
    // figure is the one at the scatter, the RMS of the strengths about their mean.
    const Samples noisy = exact_face_turns(horizontal, vertical, 0.5, 2);
    double sum = 0.0, sum_sq = 0.0;
    for (const Sample& s : noisy) {
        const double strength = counts_to_microtesla(s.raw, 1090.0).norm();
        sum += strength;
        sum_sq += strength * strength;
    }
    const auto n = static_cast<double>(noisy.size());
    const double scatter = std::sqrt(sum_sq / n - (sum / n) * (sum / n));
    ASSERT_GT(scatter, 0.3);
    EXPECT_NEAR(face_rows_heading_error_deg(cal, noisy, 0.01), face_rows_heading_error_deg(cal, noisy, scatter),
                1e-9 * face_rows_heading_error_deg(cal, noisy, scatter));
}

// Four face rows are enough for a figure (the linear model's four unknowns), three are not: four
// rows of four faces, each turned to its own heading so that they span the space, give the
// model's figure for them; without the last, no figure (infinite).
TEST(ExpectedHeadingError, FourFaceRowsGiveAFigureAndThreeDoNot) {
    const double horizontal = 21.0, vertical = -45.0;
    const Samples all = exact_face_turns(horizontal, vertical, 0.0, 1);
    Samples four;
    std::vector<Eigen::Vector3d> vectors;
    for (int face = 0; face < 4; ++face) {
        four.push_back(all[static_cast<std::size_t>(90 * face + 10 + 20 * face)]);
        vectors.push_back(counts_to_microtesla(four.back().raw, 1090.0));
    }
    const double expected = expected_heading_error_deg(vectors, 0.3, horizontal, vertical);
    ASSERT_TRUE(std::isfinite(expected));
    const Calibration cal = identity_six_face();
    EXPECT_NEAR(face_rows_heading_error_deg(cal, four, 0.3), expected, 1e-6 * expected);
    four.pop_back();
    EXPECT_EQ(face_rows_heading_error_deg(cal, four, 0.3), std::numeric_limits<double>::infinity());
}

// Whole turns read one reading at a time: the height's noise is taken from the steps between
// neighbours, so level, untipped turns under an exact calibration are not taken for tipped ones
// even when the noise given is a sixth of the readings' (a tip that size would be 1.4 degrees).
TEST(ExpectedHeadingError, AWholeTurnsNoiseComesFromItsOwnStepsNotTheFigureGiven) {
    for (std::uint64_t seed = 2; seed <= 5; ++seed) {
        const Samples samples = exact_face_turns(21.0, -45.0, 0.3, seed);
        EXPECT_LT(faces_heading_error_deg(identity_six_face(), samples, 0.05), 0.5) << "seed " << seed;
    }
}

struct TurnMistakes {
    std::optional<Face> tipped_face;       // tipped by `tip_deg` over a fifth of its turn
    double tip_deg = 0.0;
    Eigen::Vector3d y_faces_stray_ut = Eigen::Vector3d::Zero();  // the brick near steel for +y and -y
    bool x_labels_swapped = false;
    std::optional<Face> also_tipped_face = std::nullopt;  // tipped by `also_tip_deg` over a tenth of its turn
    double also_tip_deg = 0.0;
};

Samples record_turns(const sim::SensorModel& sensor, const TurnMistakes& mistakes, int per_face = 300) {
    Samples samples;
    const Eigen::Quaterniond tip(Eigen::AngleAxisd(mistakes.tip_deg * kDegToRad, Eigen::Vector3d(0.6, 0.8, 0.0)));
    const Eigen::Quaterniond also_tip(Eigen::AngleAxisd(mistakes.also_tip_deg * kDegToRad, Eigen::Vector3d(0.6, 0.8, 0.0)));
    for (Face face : kAllFaces) {
        const bool near_steel = face_axis(face) == 1;
        sim::StrayFieldSensor on = near_steel ? sim::with_stray_field(sensor, mistakes.y_faces_stray_ut, 99)
                                              : sim::StrayFieldSensor{sensor};
        Face label = face;
        if (mistakes.x_labels_swapped && face_axis(face) == 0) label = face == Face::PlusX ? Face::MinusX : Face::PlusX;
        for (int i = 0; i < per_face; ++i) {
            const double share = static_cast<double>(i) / per_face;
            const bool tipped = mistakes.tipped_face == face && share >= 0.4 && share < 0.6;
            const bool also_tipped = mistakes.also_tipped_face == face && share >= 0.45 && share < 0.55;
            const Eigen::Quaterniond tilt = tipped ? tip : also_tipped ? also_tip : Eigen::Quaterniond::Identity();
            on.model.set_orientation(on.world_turn * tilt *
                                     sim::face_orientation(face_axis(face), face_sign(face), 11.0 + 360.0 * share));
            samples.push_back({on.model.sample_counts(), label, std::nullopt});
        }
    }
    return samples;
}

// The paper's recording with the half-turn of one face made `short_by_deg` short.
Samples record_seed_with_short_half_turn(sim::SensorModel sensor, Face short_face, double short_by_deg) {
    Samples samples;
    for (Face face : kAllFaces) {
        for (double turn : {0.0, 180.0}) {
            const double actual = turn == 0.0 ? 0.0 : turn - (face == short_face ? short_by_deg : 0.0);
            sensor.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), actual));
            for (int i = 0; i < 20; ++i) samples.push_back({sensor.sample_counts(), face, turn});
        }
    }
    return samples;
}

void expect_at_least_half_the_truth(const Calibration& cal, const sim::SensorModel& sensor) {
    const double truth = level_heading_error(cal, sensor).rms_deg;
    EXPECT_GE(cal.quality.expected_heading_error_deg, 0.5 * truth) << "true error " << truth;
}

TEST(HeadingErrorEstimate, ACarefulWholeTurnRunIsEstimatedNearItsTrueError) {
    const sim::SensorModel sensor = make_sensor(1);
    const Calibration cal = fit_six_face(record_turns(sensor, {}), at_the_place());
    const double truth = level_heading_error(cal, sensor).rms_deg;
    EXPECT_GE(cal.quality.expected_heading_error_deg, 0.5 * truth);
    EXPECT_LE(cal.quality.expected_heading_error_deg, 3.0 * truth + 0.02);
    EXPECT_EQ(cal.quality.estimate_parts.vertical_sign, Parts::VerticalSign::Agrees);
    EXPECT_EQ(cli::judge_calibration(cal).level, cli::Verdict::Level::Good);
}

TEST(HeadingErrorEstimate, TheTotalIsItsPartsAddedAsIndependentErrors) {
    const sim::SensorModel sensor = make_sensor(2);
    const Calibration cal = fit_six_face(record_turns(sensor, {Face::PlusZ, 8.0}), at_the_place());
    const Parts& p = cal.quality.estimate_parts;
    EXPECT_GT(p.uncertainty_deg, 0.0);
    EXPECT_NEAR(cal.quality.expected_heading_error_deg, std::hypot(p.uncertainty_deg, p.distortion_deg, p.faces_deg),
                1e-12);
}

// The distortion part is the field's spread beyond what the noise explains, both relative to
// the field, whatever its size: a spread of 1 % that is all noise (0.005 uT in 0.5 uT) is no
// distortion, and 2 % with that noise is sqrt(3) % of it.
TEST(HeadingErrorEstimate, TheDistortionIsTheSpreadBeyondTheNoiseAtAnyFieldStrength) {
    for (const auto& [spread, distortion] : {std::pair{1.0, 0.0}, std::pair{2.0, std::sqrt(3.0) / 100.0}}) {
        Calibration cal;
        cal.method = CalibrationMethod::Ellipsoid;
        cal.quality.mean_field_ut = 0.5;
        cal.quality.noise_ut = 0.005;
        cal.quality.field_spread_percent = spread;
        finish_heading_error_estimate(cal, Samples{}, std::nullopt);
        EXPECT_NEAR(cal.quality.estimate_parts.distortion_deg, kRadToDeg * distortion, 1e-9) << spread << " %";
    }
}

// The first case: GOOD at about 0.66 where one half-turn made 150 degrees left 7.
TEST(HeadingErrorEstimate, ASeedHalfTurnMadeShortIsSeenInTheFacesAndNotCalledGood) {
    const sim::SensorModel sensor = make_sensor(3);
    const Calibration careful = fit_seed(record_seed_with_short_half_turn(sensor, Face::PlusY, 0.0), at_the_place());
    const Calibration sloppy = fit_seed(record_seed_with_short_half_turn(sensor, Face::PlusY, 30.0), at_the_place());
    expect_at_least_half_the_truth(sloppy, sensor);
    EXPECT_GT(sloppy.quality.estimate_parts.faces_deg, 1.5 * careful.quality.estimate_parts.faces_deg);
    EXPECT_GT(sloppy.quality.estimate_parts.faces_deg, sloppy.quality.estimate_parts.uncertainty_deg);
    const cli::Verdict verdict = cli::judge_calibration(sloppy);
    EXPECT_NE(verdict.level, cli::Verdict::Level::Good);
    ASSERT_TRUE(sloppy.quality.estimate_parts.worst_face);
    EXPECT_EQ(sloppy.quality.estimate_parts.worst_face->face, Face::PlusY);
    EXPECT_NE(verdict.reasons.front().find("+y and -y: their circles are"), std::string::npos) << verdict.reasons.front();
    EXPECT_NE(verdict.reasons.front().find("as when two positions are not 180 degrees apart"), std::string::npos);
}

// A tip the turn's tilt limit lets through still moves the face's circle.
TEST(HeadingErrorEstimate, ATipDuringATurnIsSeen) {
    const sim::SensorModel sensor = make_sensor(4);
    const Calibration careful = fit_six_face(record_turns(sensor, {}), at_the_place());
    const Calibration tipped = fit_six_face(record_turns(sensor, {Face::PlusZ, 8.0}), at_the_place());
    expect_at_least_half_the_truth(tipped, sensor);
    EXPECT_GT(tipped.quality.estimate_parts.faces_deg, 10.0 * careful.quality.estimate_parts.faces_deg);
    ASSERT_TRUE(tipped.quality.estimate_parts.worst_face);
    EXPECT_EQ(tipped.quality.estimate_parts.worst_face->face, Face::PlusZ);
    EXPECT_NEAR(tipped.quality.estimate_parts.worst_face->tip_deg, 8.0, 3.0);
    const std::string reason = cli::judge_calibration(tipped).reasons.front();
    EXPECT_NE(reason.find("Most of it is face +z: the brick tipped by about"), std::string::npos) << reason;
    // Ten readings a face are the fewest whose tipped share is counted: two of them tipped by a
    // height step d. The noise is taken from the steps between neighbours, and the tip's own two
    // steps count there (10 * 2 d^2 / 18 / 10 = 0.11 d^2 of the 0.16 d^2 of height scatter), so
    // the tip told is about sqrt(0.05 / 0.16), half of 8 degrees; its RMS over the whole turn,
    // were the share of two in ten not counted, would be sqrt(0.2) of that, under 2 degrees.
    const Calibration few = fit_six_face(record_turns(sensor, {Face::PlusZ, 8.0}, 10), at_the_place());
    ASSERT_TRUE(few.quality.estimate_parts.worst_face);
    EXPECT_EQ(few.quality.estimate_parts.worst_face->face, Face::PlusZ);
    EXPECT_GT(few.quality.estimate_parts.worst_face->tip_deg, 0.35 * 8.0);
    EXPECT_LT(few.quality.estimate_parts.worst_face->tip_deg, 8.0);
}

// The second case: GOOD at 0.30 where a brick moved near steel for the +-y faces left 2.1.
TEST(HeadingErrorEstimate, ABrickMovedNearSteelForSomeFacesIsSeen) {
    const sim::SensorModel sensor = make_sensor(5);
    TurnMistakes steel;
    steel.y_faces_stray_ut = Eigen::Vector3d(4.0, -2.0, 3.0);  // 11 % of the Earth's field
    for (CalibrationMethod method : {CalibrationMethod::SixFace, CalibrationMethod::Hybrid}) {
        Samples samples = record_turns(sensor, steel);
        if (method == CalibrationMethod::Hybrid) {
            sim::SensorModel free = sensor;
            std::mt19937_64 rng(6);
            std::normal_distribution<double> normal;
            for (int i = 0; i < 600; ++i) {
                free.set_orientation(Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
                samples.push_back({free.sample_counts(), std::nullopt, std::nullopt});
            }
        }
        const Calibration cal = fit(method, samples, at_the_place());
        SCOPED_TRACE(std::string(method_name(method)));
        expect_at_least_half_the_truth(cal, sensor);
        EXPECT_NE(cli::judge_calibration(cal).level, cli::Verdict::Level::Good);
        ASSERT_TRUE(cal.quality.estimate_parts.worst_face);
        EXPECT_EQ(face_axis(cal.quality.estimate_parts.worst_face->face), 1);
        // The figure is the two faces' own: their corrected readings' mean distance from the up
        // axis against all six faces' (11 % more here).
        double across_y = 0.0, across_others = 0.0;
        int n_y = 0, n_others = 0;
        for (const Sample& s : samples) {
            if (!s.face) continue;
            const Eigen::Vector3d c = apply_calibration(cal, counts_to_microtesla(s.raw, cal.gain_lsb_per_gauss));
            const double across = std::hypot(c[(face_axis(*s.face) + 1) % 3], c[(face_axis(*s.face) + 2) % 3]);
            (face_axis(*s.face) == 1 ? across_y : across_others) += across;
            ++(face_axis(*s.face) == 1 ? n_y : n_others);
        }
        EXPECT_NEAR(cal.quality.estimate_parts.worst_face->radius_off_percent,
                    100.0 * (across_y / n_y / ((across_y + across_others) / (n_y + n_others)) - 1.0), 0.5);
        // So is the centre's: the mean of the two faces' circle centres' distances from their up
        // axis (a whole turn read evenly is centred on its readings' mean across the axis).
        std::array<Eigen::Vector2d, 2> centre_of{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
        for (const Sample& s : samples) {
            if (s.face != Face::PlusY && s.face != Face::MinusY) continue;
            const Eigen::Vector3d c = apply_calibration(cal, counts_to_microtesla(s.raw, cal.gain_lsb_per_gauss));
            centre_of[s.face == Face::PlusY ? 0 : 1] += Eigen::Vector2d(c.z(), c.x()) / n_y * 2.0;
        }
        const double centre_off_ut = (centre_of[0].norm() + centre_of[1].norm()) / 2.0;
        EXPECT_NEAR(cal.quality.estimate_parts.worst_face->centre_off_ut, centre_off_ut, 0.25 * centre_off_ut);
        const std::string reason = cli::judge_calibration(cal).reasons.front();
        EXPECT_NE(reason.find("Most of it is faces +y and -y: their circles are"), std::string::npos) << reason;
        EXPECT_NE(reason.find("larger than the other faces'"), std::string::npos) << reason;
    }
}

// A worst face told with its opposite tells the larger tip of the two: +y tipped 8 degrees over
// a fifth of its turn, -y 12 degrees over a tenth. A tip moves a circle by its mean shift, so
// +y's (8^2 x 0.2^2) is the worse and -y's (12^2 x 0.1^2) over half of it: the two are told
// together, with -y's 12 degrees.
TEST(HeadingErrorEstimate, TwoFacesToldTogetherTellTheLargerTip) {
    const sim::SensorModel sensor = make_sensor(4);
    TurnMistakes both;
    both.tipped_face = Face::PlusY;
    both.tip_deg = 8.0;
    both.also_tipped_face = Face::MinusY;
    both.also_tip_deg = 12.0;
    const Calibration cal = fit_six_face(record_turns(sensor, both), at_the_place());
    ASSERT_TRUE(cal.quality.estimate_parts.worst_face);
    EXPECT_EQ(cal.quality.estimate_parts.worst_face->face, Face::PlusY);
    EXPECT_TRUE(cal.quality.estimate_parts.worst_face->with_opposite);
    EXPECT_NEAR(cal.quality.estimate_parts.worst_face->tip_deg, 12.0, 2.5) << "the opposite face's tip";
}

// A face's circle on points with a known answer. Two positions (face -z, heights signed as the
// face): their midpoint and half their distance, no tip measured from two.
TEST(HeadingErrorEstimate, AFacesCircleThroughTwoPositionsIsTheirMidpoint) {
    using fit_quality_detail::FacePoint;
    const std::vector<FacePoint> two{{Eigen::Vector3d(5, 2, 40), 5}, {Eigen::Vector3d(-3, 2, 40), 7}};
    const auto circle = fit_quality_detail::face_circle(two, Face::MinusZ, 0.3);
    ASSERT_TRUE(circle);
    EXPECT_EQ(circle->centre, Eigen::Vector2d(1, 2));
    EXPECT_EQ(circle->radius, 4.0);
    EXPECT_EQ(circle->height, -40.0);
    EXPECT_EQ(circle->readings, 12);
    EXPECT_EQ(circle->height_tilt_sq, 0.0);
    EXPECT_EQ(circle->tipped_share, 1.0);
    EXPECT_FALSE(fit_quality_detail::face_circle({two[0]}, Face::MinusZ, 0.3)) << "one point is no circle";
}

// Twenty single readings of a whole turn about +z (centre (1, -2), radius 20), the second half
// tipped 2 uT higher: the height's variance is 1 uT^2, of which the steps between neighbours
// (one of 2 uT in 19) put 4 / 38 down to noise; the ten readings off the median are the tip's
// half of the turn.
TEST(HeadingErrorEstimate, AFacesCircleOfSingleReadingsTakesTheNoiseFromItsSteps) {
    std::vector<fit_quality_detail::FacePoint> turn;
    for (int i = 0; i < 20; ++i) {
        const double psi = i * 18.0 / kRadToDeg;
        turn.push_back({Eigen::Vector3d(1 + 20 * std::cos(psi), -2 + 20 * std::sin(psi), i < 10 ? -40.0 : -38.0), 1});
    }
    const auto circle = fit_quality_detail::face_circle(turn, Face::PlusZ, 5.0);  // the given noise unused
    ASSERT_TRUE(circle);
    EXPECT_LT((circle->centre - Eigen::Vector2d(1, -2)).norm(), 1e-9);
    EXPECT_NEAR(circle->radius, 20.0, 1e-9);
    EXPECT_DOUBLE_EQ(circle->height, -39.0);
    EXPECT_NEAR(circle->height_tilt_sq, 1.0 - 4.0 / 38.0, 1e-12);
    EXPECT_EQ(circle->tipped_share, 0.5);
    EXPECT_EQ(circle->readings, 20);
}

// Four positions of ten readings each take their noise from `noise_ut`: 0.5 uT a reading is
// 0.025 uT^2 on a position's mean, off the heights' variance of 0.25 uT^2.
TEST(HeadingErrorEstimate, AFacesCircleOfPositionsTakesTheGivenNoise) {
    std::vector<fit_quality_detail::FacePoint> positions;
    for (int i = 0; i < 4; ++i)
        positions.push_back({Eigen::Vector3d(20 * std::cos(i * M_PI / 2), 20 * std::sin(i * M_PI / 2), i < 2 ? 40.0 : 39.0), 10});
    const auto circle = fit_quality_detail::face_circle(positions, Face::PlusZ, 0.5);
    ASSERT_TRUE(circle);
    EXPECT_NEAR(circle->radius, 20.0, 1e-9);
    EXPECT_NEAR(circle->height_tilt_sq, 0.25 - 0.025, 1e-12);
    EXPECT_EQ(circle->tipped_share, 1.0) << "too few points to count a tip's share";
    EXPECT_EQ(circle->readings, 40);
}

// The worst face on figures with a known answer: -y (index 3) adds most; +y, its opposite, adds
// at least half as much (exactly half, at the limit) and is told with it: the shares summed,
// the centres and radii averaged, the larger tip. Under half it is left out.
TEST(HeadingErrorEstimate, TheWorstFaceIsToldWithItsOppositeFromHalfAsMuchOn) {
    using Finding = Quality::EstimateParts::FaceFinding;
    std::array<Finding, 6> finding{};
    for (std::size_t f = 0; f < 6; ++f) finding[f] = {kAllFaces[f], false, 0.1, 0.1, 0.1, 0.0};
    finding[3] = {Face::MinusY, false, 2.0, 4.0, 3.0, 0.0};
    finding[2] = {Face::PlusY, false, 1.0, -2.0, 5.0, 0.0};
    std::array<double, 6> face_sq{0.001, 0.001, 0.02, 0.04, 0.001, 0.001};
    // -y is the worst either way; what it is told with: share, centre, radius, tip.
    const auto expect_minus_y = [&](bool with_opposite, double share, double centre, double radius, double tip) {
        const std::optional<Finding> worst = fit_quality_detail::worst_face(face_sq, finding, 0.1);
        ASSERT_TRUE(worst);
        EXPECT_EQ(worst->face, Face::MinusY);
        EXPECT_EQ(worst->with_opposite, with_opposite);
        EXPECT_DOUBLE_EQ(worst->share, share);
        EXPECT_DOUBLE_EQ(worst->centre_off_ut, centre);
        EXPECT_DOUBLE_EQ(worst->radius_off_percent, radius);
        EXPECT_DOUBLE_EQ(worst->tip_deg, tip);
    };
    expect_minus_y(true, 0.6, 1.5, 1.0, 5.0);
    face_sq[2] = 0.019;
    expect_minus_y(false, 0.4, 2.0, 4.0, 3.0);

    EXPECT_FALSE(fit_quality_detail::worst_face({}, finding, 0.1)) << "no face adds anything";
    EXPECT_FALSE(fit_quality_detail::worst_face(face_sq, finding, 0.0)) << "nothing to share";
}

// The last case: GOOD with the +-x labels swapped, a mirrored heading.
TEST(HeadingErrorEstimate, SwappedFacesAreCalledMirroredWhereThePlaceIsKnown) {
    const sim::SensorModel sensor = make_sensor(7);
    TurnMistakes swapped;
    swapped.x_labels_swapped = true;
    const Samples samples = record_turns(sensor, swapped);
    const Calibration cal = fit_six_face(samples, at_the_place());
    EXPECT_GT(level_heading_error(cal, sensor).rms_deg, 90.0);  // the mirror
    // Estimated again where the place is not known, the sign is unknown: the old verdict goes.
    Calibration again = cal;
    finish_heading_error_estimate(again, samples, std::nullopt);
    EXPECT_EQ(again.quality.estimate_parts.vertical_sign, Parts::VerticalSign::Unknown);
    EXPECT_EQ(cal.quality.estimate_parts.vertical_sign, Parts::VerticalSign::Mirrored);
    EXPECT_GE(cal.quality.expected_heading_error_deg, kMirroredHeadingErrorDeg);
    const cli::Verdict verdict = cli::judge_calibration(cal);
    EXPECT_EQ(verdict.level, cli::Verdict::Level::Redo);
    ASSERT_FALSE(verdict.reasons.empty());
    EXPECT_NE(verdict.reasons.back().find("mirrors every heading"), std::string::npos) << verdict.reasons.back();
}

// The place's dip decides the vertical's sign from 5 degrees either way, the limit included.
TEST(HeadingErrorEstimate, TheDipDecidesTheVerticalsSignFromFiveDegreesOn) {
    const sim::SensorModel sensor = make_sensor(8);
    const Samples samples = record_turns(sensor, TurnMistakes{});
    const auto sign_with_dip = [&](double inclination_deg) {
        Calibration cal = fit_six_face(samples);
        EXPECT_LT(cal.quality.vertical_field_ut, 0.0) << "the sensor's field dips down";
        finish_heading_error_estimate(cal, samples, inclination_deg);
        return cal.quality.estimate_parts.vertical_sign;
    };
    EXPECT_EQ(sign_with_dip(kMinInclinationForSignDeg), Parts::VerticalSign::Agrees);
    EXPECT_EQ(sign_with_dip(-kMinInclinationForSignDeg), Parts::VerticalSign::Mirrored);
    EXPECT_EQ(sign_with_dip(std::nextafter(kMinInclinationForSignDeg, 0.0)), Parts::VerticalSign::Unknown);
    EXPECT_EQ(sign_with_dip(-std::nextafter(kMinInclinationForSignDeg, 0.0)), Parts::VerticalSign::Unknown);
}

TEST(HeadingErrorEstimate, SwappedFacesAreWarnedOfWhereThePlaceIsNotKnown) {
    const sim::SensorModel sensor = make_sensor(7);
    TurnMistakes swapped;
    swapped.x_labels_swapped = true;
    const Calibration cal = fit_six_face(record_turns(sensor, swapped), at_the_place(false));
    EXPECT_EQ(cal.quality.estimate_parts.vertical_sign, Parts::VerticalSign::Unknown);
    EXPECT_GT(cal.quality.vertical_field_ut, 0.0);
    const cli::Verdict verdict = cli::judge_calibration(cal);
    bool warned = false;
    for (const std::string& reason : verdict.reasons)
        warned = warned || reason.find("as it does only south of the magnetic equator") != std::string::npos;
    EXPECT_TRUE(warned);
    // Issue 26: turned over by the fit (a half turn) with the vertical up is never GOOD.
    const auto& r = cal.quality.mount_rotation_deg;
    EXPECT_GT(std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), 150.0);
    EXPECT_EQ(verdict.level, cli::Verdict::Level::Redo);
    // The right labels, north of the equator: no warning.
    const Calibration right = fit_six_face(record_turns(sensor, {}), at_the_place(false));
    for (const std::string& reason : cli::judge_calibration(right).reasons)
        EXPECT_EQ(reason.find("points up"), std::string::npos) << reason;
}

// Faces +z and -z at four positions a quarter turn apart on a circle of 20 uT, `readings` alike
// at each (1090 LSB/G: 10.9 counts a uT): -z level at 40 uT down, +z at 40 uT up but 1 uT higher
// at the even positions and 1 uT lower at the odd ones.
constexpr double kFewPositionsRadius = 20.0, kFewPositionsHeight = 40.0;

Samples four_positions_with_scatter_on_plus_z(int readings) {
    Samples samples;
    for (int position = 0; position < 4; ++position) {
        const double turn_deg = 90.0 * position, psi = turn_deg * kDegToRad;
        for (Face face : {Face::PlusZ, Face::MinusZ}) {
            const double z = face == Face::PlusZ ? kFewPositionsHeight + (position % 2 == 0 ? 1.0 : -1.0)
                                                 : -kFewPositionsHeight;
            const Eigen::Vector3d ut(kFewPositionsRadius * std::cos(psi), kFewPositionsRadius * std::sin(psi), z);
            for (int reading = 0; reading < readings; ++reading)
                samples.push_back({.raw = ut * 10.9, .face = face, .turn_deg = turn_deg});
        }
    }
    return samples;
}

// A face of four positions (the seed's kind: fewer than ten points, no time order to tell a tip's
// share by) whose heights scatter by 1 uT: the whole scatter is taken as a tip lasting the whole
// turn, its in-plane shift (V/H) times that, over the two faces: sqrt(2^2 * 1 / 20^2 / 2) rad;
// the face's own tip is the scatter over the radius, sqrt(1) / 20 rad.
TEST(HeadingErrorEstimate, AFewPositionsHeightScatterIsATipOverTheWholeTurn) {
    constexpr double kRadius = kFewPositionsRadius, kHeight = kFewPositionsHeight;
    const Samples samples = four_positions_with_scatter_on_plus_z(1);
    std::optional<Parts::FaceFinding> worst;
    EXPECT_NEAR(faces_heading_error_deg(identity_six_face(), samples, 0.0, &worst),
                kRadToDeg * std::sqrt(std::pow(kHeight / kRadius, 2) * 1.0 / (kRadius * kRadius) / 2.0), 1e-9);
    ASSERT_TRUE(worst);
    EXPECT_EQ(worst->face, Face::PlusZ);
    EXPECT_NEAR(worst->tip_deg, kRadToDeg * 1.0 / kRadius, 1e-9);
    EXPECT_NEAR(worst->share, 1.0, 1e-12) << "the level face adds nothing";
}

// The faces' figure needs a vertical field: with none (every face circle at height 0, the
// magnetic equator) a tip and an offset cannot be told apart and the figure is infinite; with 1 uT
// it is a number. Four exact positions of radius 20 uT on +Z and -Z, read at 100 LSB/gauss (one
// count a microtesla), so every height is exactly 0 or exactly 1.
TEST(HeadingErrorEstimate, TheFacesFigureIsInfiniteOnlyWithNoVerticalField) {
    Calibration cal = identity_six_face();
    cal.gain_lsb_per_gauss = 100.0;
    const std::array<Eigen::Vector2d, 4> across{Eigen::Vector2d(20.0, 0.0), Eigen::Vector2d(0.0, 20.0),
                                                Eigen::Vector2d(-20.0, 0.0), Eigen::Vector2d(0.0, -20.0)};
    for (const double vertical : {0.0, 1.0}) {
        Samples samples;
        for (std::size_t position = 0; position < across.size(); ++position) {
            const double turn_deg = 90.0 * static_cast<double>(position);
            samples.push_back({Eigen::Vector3d(across[position].x(), across[position].y(), vertical), Face::PlusZ, turn_deg});
            samples.push_back({Eigen::Vector3d(across[position].x(), across[position].y(), -vertical), Face::MinusZ, turn_deg});
        }
        const double figure = faces_heading_error_deg(cal, samples, 0.1);
        if (vertical == 0.0) EXPECT_TRUE(std::isinf(figure)) << figure;
        else EXPECT_TRUE(std::isfinite(figure)) << figure;
    }
}

// The same faces, each position now the mean of three readings of noise sigma: the noise a
// position's mean still carries, sigma^2 / 3, comes off the scatter before it counts as a tip,
// and the noise of the face's twelve readings, 5 sigma^2 / 12, off the face's square.
TEST(HeadingErrorEstimate, APositionsNoiseIsTheNoiseOfItsMean) {
    constexpr double kRadius = kFewPositionsRadius, kHeight = kFewPositionsHeight, kSigma = 0.5;
    const Samples samples = four_positions_with_scatter_on_plus_z(3);
    const double tip_sq = 1.0 - kSigma * kSigma / 3.0;
    const double face_sq = std::pow(kHeight / kRadius, 2) * tip_sq - 5.0 * kSigma * kSigma / 12.0;
    std::optional<Parts::FaceFinding> worst;
    EXPECT_NEAR(faces_heading_error_deg(identity_six_face(), samples, kSigma, &worst),
                kRadToDeg * std::sqrt(face_sq / (kRadius * kRadius) / 2.0), 1e-9);
    ASSERT_TRUE(worst);
    EXPECT_NEAR(worst->tip_deg, kRadToDeg * std::sqrt(tip_sq) / kRadius, 1e-9);
}

// A saturated reading says nothing of where the face's circle is: one at a position of the faces
// above leaves the faces' figure as it was.
TEST(HeadingErrorEstimate, ASaturatedReadingOnAFaceIsLeftOut) {
    const Samples samples = four_positions_with_scatter_on_plus_z(1);
    const double clean = faces_heading_error_deg(identity_six_face(), samples, 0.0, nullptr);
    Samples with_saturated = samples;
    with_saturated.push_back({.raw = Eigen::Vector3d(kFewPositionsRadius * 10.9, 0.0, static_cast<double>(kSaturatedCount)),
                              .face = Face::PlusZ, .turn_deg = 0.0});
    EXPECT_EQ(faces_heading_error_deg(identity_six_face(), with_saturated, 0.0, nullptr), clean);
}

// The x and y scales are told apart by their faces' heights, whichever faces of each axis were
// recorded: one x face (+x, its vertical 2 % long) against both y faces is x's scale 2 % off
// y's, e V / H / sqrt 8 radians of level heading (e = 0.02, V = 45 uT, H the faces' mean height).
TEST(HeadingErrorEstimate, OneFaceOfAnAxisIsEnoughToTellItsScale) {
    // At 21 uT of horizontal field, and near a magnetic pole at 0.5 uT (circles of half a uT).
    for (const double horizontal : {21.0, 0.5}) {
        const double vertical = 45.0, long_by = 0.02;
        Samples samples;
        for (const Face face : {Face::PlusX, Face::PlusY, Face::MinusY}) {
            const double face_vertical = vertical * (face == Face::PlusX ? 1.0 + long_by : 1.0);
            for (int step = 0; step < 90; ++step)
                samples.push_back({level_turn_field(face, horizontal, face_vertical, step * 4.0 * kDegToRad) * 1090.0 / 100.0,
                                   face, std::nullopt});
        }
        const double mean_height = vertical * (3.0 + long_by) / 3.0;
        EXPECT_NEAR(faces_heading_error_deg(identity_six_face(), samples, 0.0),
                    kRadToDeg * long_by * vertical / mean_height / std::sqrt(8.0), 1e-6)
            << horizontal;
    }
}

TEST(HeadingErrorEstimate, NoFacesNoFacesPart) {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    EXPECT_EQ(faces_heading_error_deg(cal, Samples{}, 0.2), 0.0);
}

}  // namespace
}  // namespace magcald
