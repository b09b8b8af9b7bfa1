// The free-rotation step of `magcald calibrate` (ellipsoid, hybrid, auto) and its sphere map.
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/cli/calibrate_terminal.hpp"
#include "magcald/core/fit_auto.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/units.hpp"
#include "magcald/sim/sensor_model.hpp"

#include "test_fit_support.hpp"
#include "test_free_rotation_support.hpp"
#include "test_procedure_support.hpp"

#include <fmt/core.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace magcald::cli {
namespace {

using Kind = Notice::Kind;
using test::has;
using ::testing::HasSubstr;

ProcedureOptions options_for(std::optional<CalibrationMethod> method) {
    ProcedureOptions options;
    options.method = method;
    return options;
}

// The sensor in a hand: random orientations, or a turn about one axis only.
class Hand {
public:
    Hand() : model_(test::random_sensor_model(21)) {}
    RawReading tumble() {
        model_.set_orientation(test::random_orientation(rng_));
        return {model_.sample_counts(), false, std::nullopt};
    }
    RawReading turn_level(double heading_deg) {
        model_.set_orientation(sim::level_orientation(heading_deg));
        return {model_.sample_counts(), false, std::nullopt};
    }
    RawReading face(Face face, double turn_deg) {
        model_.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn_deg));
        return {model_.sample_counts(), false, std::nullopt};
    }
    const sim::SensorModel& model() const { return model_; }

private:
    sim::SensorModel model_;
    std::mt19937_64 rng_{5};
};

// Tumbles the sensor until the free rotation ends (or `max` readings); the notices seen.
std::vector<Notice> tumble_until_done(Procedure& procedure, Hand& hand, int max = 3000) {
    std::vector<Notice> seen;
    for (int i = 0; i < max && procedure.phase() == Phase::Rotating; ++i) {
        procedure.feed(hand.tumble());
        for (auto& n : procedure.take_notices()) seen.push_back(n);
    }
    return seen;
}

TEST(CalibrateFreeRotation, EachMethodHasItsSteps) {
    const Procedure ellipsoid(options_for(CalibrationMethod::Ellipsoid));
    ASSERT_EQ(ellipsoid.steps().size(), 1u);
    EXPECT_TRUE(ellipsoid.steps()[0].free_rotation);
    for (const auto method : {std::optional(CalibrationMethod::Hybrid), std::optional<CalibrationMethod>()}) {
        const Procedure procedure(options_for(method));
        ASSERT_EQ(procedure.steps().size(), 7u);
        EXPECT_TRUE(procedure.steps()[0].free_rotation);
        for (std::size_t i = 1; i < 7; ++i) {
            EXPECT_FALSE(procedure.steps()[i].free_rotation);
            EXPECT_TRUE(procedure.steps()[i].whole_turn) << "the faces as six-face does them: whole turns";
            EXPECT_EQ(procedure.steps()[i].face, kProcedureFaces[i - 1]);
        }
    }
    EXPECT_FALSE(Procedure(options_for(CalibrationMethod::SixFace)).steps()[0].free_rotation);
}

TEST(CalibrateFreeRotation, EndsByItselfOnceTheSphereIsCoveredAndTheFitIsGood) {
    Hand hand;
    Procedure procedure(options_for(CalibrationMethod::Ellipsoid));
    procedure.press(Key::Take);
    ASSERT_EQ(procedure.phase(), Phase::Rotating);
    const auto notices = tumble_until_done(procedure, hand);
    ASSERT_TRUE(has(notices, Kind::Taken)) << "did not end by itself";
    EXPECT_THAT(notices.back().message, HasSubstr("Free rotation done: "));
    EXPECT_EQ(procedure.phase(), Phase::Review);

    const ProcedureOptions& o = procedure.options();
    const Samples samples = procedure.samples();
    EXPECT_GE(static_cast<int>(samples.size()), o.free_min_readings);
    EXPECT_LT(samples.size(), 1500u) << "random orientations cover the sphere fast; it must not go on and on";
    EXPECT_TRUE(std::all_of(samples.begin(), samples.end(), [](const Sample& s) { return !s.face; }));
    EXPECT_GE(procedure.free_coverage(), o.free_coverage_target);
    // What it stopped on is what the final fit finds.
    const Calibration cal = fit_ellipsoid(samples, {});
    EXPECT_LE(cal.quality.expected_heading_error_deg, o.free_max_heading_error_deg);
    const Eigen::Matrix3d truth = test::symmetric_inverse_shape(hand.model().errors().distortion);
    const Eigen::Matrix3d found = cal.matrix / cal.matrix.norm() * truth.norm();
    EXPECT_LT((found - truth).norm() / truth.norm(), 0.01);
}

TEST(CalibrateFreeRotation, ATurnAboutOneAxisNeverEndsAndEnterSaysWhy) {
    Hand hand;
    Procedure procedure(options_for(CalibrationMethod::Ellipsoid));
    procedure.press(Key::Take);
    for (int i = 0; i < 2000; ++i) procedure.feed(hand.turn_level(0.9 * i));
    EXPECT_EQ(procedure.phase(), Phase::Rotating);
    EXPECT_LT(procedure.free_coverage(), 0.5);
    EXPECT_THAT(procedure.free_refusal(), HasSubstr("one plane"));
    procedure.press(Key::Take);  // "that will do": not yet
    const auto notices = procedure.take_notices();
    ASSERT_EQ(notices.size(), 1u);
    EXPECT_EQ(notices[0].kind, Kind::NotYet);
    EXPECT_THAT(notices[0].message, HasSubstr("Not yet: the readings lie in one plane"));
    EXPECT_EQ(procedure.phase(), Phase::Rotating);
}

TEST(CalibrateFreeRotation, EnterBeforeAnyReadingSaysNotYet) {
    Procedure procedure(options_for(CalibrationMethod::Ellipsoid));
    procedure.press(Key::Take);
    procedure.press(Key::Take);
    const auto notices = procedure.take_notices();
    ASSERT_EQ(notices.size(), 1u);
    EXPECT_EQ(notices[0].kind, Kind::NotYet);
    EXPECT_THAT(notices[0].message, HasSubstr("0 readings so far, the fit needs 60"));
    EXPECT_EQ(procedure.phase(), Phase::Rotating);
}

TEST(CalibrateFreeRotation, EnterEndsItEarlyOnceTheFitAcceptsTheReadings) {
    Hand hand;
    Procedure procedure(options_for(CalibrationMethod::Ellipsoid));
    procedure.press(Key::Take);
    for (int i = 0; i < 150; ++i) procedure.feed(hand.tumble());
    ASSERT_EQ(procedure.phase(), Phase::Rotating) << "150 readings are under the 300 it waits for";
    procedure.press(Key::Take);
    EXPECT_EQ(procedure.phase(), Phase::Review);
    EXPECT_EQ(procedure.samples().size(), 150u);
}

TEST(CalibrateFreeRotation, SaturatedReadingsAreCountedAsRejectedNotTaken) {
    Hand hand;
    Procedure procedure(options_for(CalibrationMethod::Ellipsoid));
    procedure.press(Key::Take);
    for (int i = 0; i < 100; ++i) procedure.feed(i % 10 == 0 ? RawReading{Eigen::Vector3d::Constant(-4096), true, std::nullopt}
                                                               : hand.tumble());
    EXPECT_EQ(procedure.free_readings(), 90u);
    EXPECT_GE(procedure.free_rejected(), 10);
    EXPECT_EQ(procedure.phase(), Phase::Rotating);
}

TEST(CalibrateFreeRotation, HybridGoesOnToTheFacesAndBackReturnsToTheFreeRotation) {
    Hand hand;
    Procedure procedure(options_for(CalibrationMethod::Hybrid));
    procedure.press(Key::Take);
    tumble_until_done(procedure, hand);
    ASSERT_EQ(procedure.step_index(), 1u);
    EXPECT_EQ(procedure.step().face, Face::PlusZ);
    EXPECT_FALSE(procedure.can_finish()) << "f is auto's";
    procedure.press(Key::Finish);
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    procedure.press(Key::Back);
    const auto notices = procedure.take_notices();
    ASSERT_FALSE(notices.empty());
    EXPECT_EQ(notices.back().message, "Back to the free rotation.");
    EXPECT_EQ(procedure.step_index(), 0u);
    EXPECT_EQ(procedure.free_readings(), 0u) << "its readings are dropped";
}

TEST(CalibrateFreeRotation, AutoMayFinishAfterTheFreeRotationWithoutTheFaces) {
    Hand hand;
    Procedure procedure(options_for(std::nullopt));
    EXPECT_FALSE(procedure.can_finish());
    procedure.press(Key::Finish);  // before the free rotation: nothing to fit yet
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    procedure.press(Key::Take);
    const std::size_t taken = [&] {
        tumble_until_done(procedure, hand);
        return procedure.samples().size();
    }();
    ASSERT_EQ(procedure.step_index(), 1u);
    EXPECT_TRUE(procedure.can_finish());
    procedure.press(Key::Finish);
    EXPECT_EQ(procedure.phase(), Phase::Review);
    EXPECT_EQ(procedure.samples().size(), taken);
    const auto notices = procedure.take_notices();
    ASSERT_FALSE(notices.empty());
    EXPECT_EQ(notices.back().kind, Kind::Finished);
}

TEST(CalibrateFreeRotation, AHybridRunRecordsBothKindsOfRows) {
    Hand hand;
    Procedure procedure(options_for(CalibrationMethod::Hybrid));
    procedure.press(Key::Take);
    tumble_until_done(procedure, hand);
    for (std::size_t step = 1; step < 7; ++step) {
        const Face face = procedure.step().face;
        for (int i = 0; i < 30; ++i) procedure.feed(hand.face(face, 0));
        procedure.press(Key::Take);
        for (double deg = 0; deg < 720 && procedure.step_index() == step; deg += 1.0) procedure.feed(hand.face(face, deg));
        ASSERT_EQ(procedure.step_index(), step + 1) << face_name(face);
    }
    EXPECT_EQ(procedure.phase(), Phase::Review);
    const Samples samples = procedure.samples();
    const auto free_rows = std::count_if(samples.begin(), samples.end(), [](const Sample& s) { return !s.face; });
    EXPECT_GE(free_rows, 300);
    EXPECT_GT(static_cast<long>(samples.size()), free_rows + 6 * 100);
}

// The rotation an ellipsoid fit leaves in the sensor's distortion A: the angle of M A with M
// the symmetric shape it finds.
double unseen_rotation_deg(const sim::SensorModel& model) {
    const Eigen::Matrix3d a = model.errors().distortion;
    Eigen::Matrix3d rotation = test::symmetric_inverse_shape(a) * a;
    rotation /= std::cbrt(rotation.determinant());
    return Eigen::AngleAxisd(rotation).angle() / kDegToRad;
}

// Issue 26: f at any step of auto fits what was taken. After the faces of two axes only (+z -z
// +x, or +z -z +x -x) the hybrid fit could come out upside down, every heading mirrored, under a
// GOOD estimate. Now, at every step, the fit auto chooses keeps its own estimate (a mirror is
// 100 degrees and more), with the place and without it; without it the two-axis steps are
// refused by hybrid (named) and fall back to the ellipsoid.
TEST(CalibrateFreeRotation, AutoFinishedAtAnyStepKeepsItsEstimateAndNeverMirrors) {
    for (std::size_t faces_taken = 0; faces_taken <= kProcedureFaces.size(); ++faces_taken) {
        Hand hand;
        Procedure procedure(options_for(std::nullopt));
        procedure.press(Key::Take);
        tumble_until_done(procedure, hand);
        for (std::size_t k = 0; k < faces_taken; ++k) {
            const Face face = procedure.step().face;
            for (int i = 0; i < 30; ++i) procedure.feed(hand.face(face, 0));
            procedure.press(Key::Take);
            const std::size_t step = procedure.step_index();
            for (double deg = 0; deg < 720 && procedure.step_index() == step; deg += 1.0)
                procedure.feed(hand.face(face, deg));
            ASSERT_EQ(procedure.step_index(), step + 1) << face_name(face);
        }
        if (faces_taken < kProcedureFaces.size()) procedure.press(Key::Finish);
        ASSERT_EQ(procedure.phase(), Phase::Review) << faces_taken << " faces";
        const bool two_axes = faces_taken == 3 || faces_taken == 4;  // z, then x
        for (bool place_known : {true, false}) {
            FitOptions fit_options;
            if (place_known) fit_options.expected_inclination_deg = 65.0;  // random_sensor_model's dip
            const AutoFit result = fit_auto(procedure.samples(), fit_options);
            const double true_deg = test::level_heading_error(result.calibration, hand.model()).rms_deg;
            // The ellipsoid cannot see the sensor's rotation in the body (its "tilt limit" in
            // docs/calibration.md, stated by its verdict): a rotation r costs up to r (1 + tan I).
            const double unseen_deg = result.method == CalibrationMethod::Ellipsoid
                                          ? unseen_rotation_deg(hand.model()) * (1.0 + std::tan(65.0 * kDegToRad))
                                          : 0.0;
            EXPECT_LT(true_deg, 10.0) << faces_taken << " faces: a mirrored heading (a mirror is 100 degrees and more)";
            EXPECT_LE(true_deg, 3.0 * result.calibration.quality.expected_heading_error_deg + 0.05 + unseen_deg)
                << faces_taken << " faces, place " << (place_known ? "known" : "unknown") << ", "
                << method_name(result.method) << ": true " << true_deg << " deg RMS";
            if (two_axes && !place_known) {
                EXPECT_EQ(result.method, CalibrationMethod::Ellipsoid) << faces_taken << " faces";
                EXPECT_THAT(result.reason, HasSubstr("the faces lie on the x and z axes only")) << result.reason;
            }
            if (faces_taken >= 3 && (place_known || !two_axes)) {
                EXPECT_EQ(result.method, CalibrationMethod::Hybrid) << faces_taken << " faces: " << result.reason;
            }
        }
    }
}

TEST(SphereMap, RowsRunFromTheNorthPoleToTheSouthWithEveryCellOnce) {
    std::array<bool, kSphereCellCount> cells{};
    const std::string empty = sphere_map(cells);
    EXPECT_EQ(std::count(empty.begin(), empty.end(), '.'), kSphereCellCount);
    EXPECT_EQ(std::count(empty.begin(), empty.end(), '#'), 0);
    cells[static_cast<std::size_t>(sphere_cell_of(Eigen::Vector3d::UnitZ()))] = true;
    const std::string north = sphere_map(cells);
    const auto first_line = north.substr(0, north.find('\n'));
    EXPECT_THAT(first_line, HasSubstr("#")) << north;
    EXPECT_THAT(first_line, HasSubstr("upside down")) << "the field along +z: the top down, north of the equator";
    cells.fill(false);
    cells[static_cast<std::size_t>(sphere_cell_of(-Eigen::Vector3d::UnitZ()))] = true;
    const std::string south = sphere_map(cells);
    const auto last_line = south.substr(south.rfind('\n', south.size() - 2) + 1);
    EXPECT_THAT(last_line, HasSubstr("#")) << south;
    EXPECT_THAT(last_line, HasSubstr("level"));
    // The upper half of the sphere is the upper half of the map.
    cells.fill(false);
    for (int c = 0; c < kSphereCellCount; ++c) cells[static_cast<std::size_t>(c)] = sphere_cell_centre(c).z() > 0;
    const std::string upper = sphere_map(cells);
    const std::size_t middle = upper.size() / 2;
    EXPECT_EQ(std::count(upper.begin(), upper.begin() + static_cast<std::ptrdiff_t>(middle), '.'), 0) << upper;
    EXPECT_EQ(std::count(upper.begin() + static_cast<std::ptrdiff_t>(middle), upper.end(), '#'), 0) << upper;
}

TEST(SphereMap, TheLiveStatusShowsTheMapCoverageRejectedAndTheFit) {
    Hand hand;
    Procedure procedure(options_for(CalibrationMethod::Ellipsoid));
    procedure.press(Key::Take);
    for (int i = 0; i < 200; ++i) procedure.feed(hand.tumble());
    const std::string status = status_line(procedure);
    EXPECT_THAT(status, HasSubstr(sphere_map(procedure.free_cells(), procedure.free_dip_deg())));
    EXPECT_THAT(status, HasSubstr("\n  next: turn it "));
    EXPECT_THAT(status, HasSubstr(fmt::format("sphere covered {}", progress_bar(procedure.free_coverage(), 20))));
    EXPECT_THAT(status, HasSubstr("200 readings, "));
    EXPECT_THAT(status, HasSubstr(" rejected  fit: about "));
}

}  // namespace
}  // namespace magcald::cli
