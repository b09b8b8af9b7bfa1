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
#include <cmath>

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

struct TurnMistakes {
    std::optional<Face> tipped_face;       // tipped by `tip_deg` over a fifth of its turn
    double tip_deg = 0.0;
    Eigen::Vector3d y_faces_stray_ut = Eigen::Vector3d::Zero();  // the brick near steel for +y and -y
    bool x_labels_swapped = false;
};

Samples record_turns(const sim::SensorModel& sensor, const TurnMistakes& mistakes, int per_face = 300) {
    Samples samples;
    const Eigen::Quaterniond tip(Eigen::AngleAxisd(mistakes.tip_deg * kDegToRad, Eigen::Vector3d(0.6, 0.8, 0.0)));
    for (Face face : kAllFaces) {
        const bool near_steel = face_axis(face) == 1;
        sim::StrayFieldSensor on = near_steel ? sim::with_stray_field(sensor, mistakes.y_faces_stray_ut, 99)
                                              : sim::StrayFieldSensor{sensor};
        Face label = face;
        if (mistakes.x_labels_swapped && face_axis(face) == 0) label = face == Face::PlusX ? Face::MinusX : Face::PlusX;
        for (int i = 0; i < per_face; ++i) {
            const double share = static_cast<double>(i) / per_face;
            const bool tipped = mistakes.tipped_face == face && share >= 0.4 && share < 0.6;
            on.model.set_orientation(on.world_turn * (tipped ? tip : Eigen::Quaterniond::Identity()) *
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
        const std::string reason = cli::judge_calibration(cal).reasons.front();
        EXPECT_NE(reason.find("Most of it is faces +y and -y: their circles are"), std::string::npos) << reason;
        EXPECT_NE(reason.find("larger than the other faces'"), std::string::npos) << reason;
    }
}

// The last case: GOOD with the +-x labels swapped, a mirrored heading.
TEST(HeadingErrorEstimate, SwappedFacesAreCalledMirroredWhereThePlaceIsKnown) {
    const sim::SensorModel sensor = make_sensor(7);
    TurnMistakes swapped;
    swapped.x_labels_swapped = true;
    const Calibration cal = fit_six_face(record_turns(sensor, swapped), at_the_place());
    EXPECT_GT(level_heading_error(cal, sensor).rms_deg, 90.0);  // the mirror
    EXPECT_EQ(cal.quality.estimate_parts.vertical_sign, Parts::VerticalSign::Mirrored);
    EXPECT_GE(cal.quality.expected_heading_error_deg, kMirroredHeadingErrorDeg);
    const cli::Verdict verdict = cli::judge_calibration(cal);
    EXPECT_EQ(verdict.level, cli::Verdict::Level::Redo);
    ASSERT_FALSE(verdict.reasons.empty());
    EXPECT_NE(verdict.reasons.back().find("mirrors every heading"), std::string::npos) << verdict.reasons.back();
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

TEST(HeadingErrorEstimate, NoFacesNoFacesPart) {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    EXPECT_EQ(faces_heading_error_deg(cal, Samples{}, 0.2), 0.0);
}

}  // namespace
}  // namespace magcald
