// The gravity method's steps in `magcald calibrate`: a free rotation, then still poses, each
// averaged like a seed position, with the accelerometer read through it.
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/cli/calibrate_terminal.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_gravity.hpp"
#include "magcald/core/rotation.hpp"
#include "magcald/sim/sensor_model.hpp"

#include "test_fit_support.hpp"
#include "test_free_rotation_support.hpp"
#include "test_procedure_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <random>

namespace magcald::cli {
namespace {
// Named apart from the other unit tests' helpers (unity units).
namespace gravity_poses_test {

using Kind = Notice::Kind;
using test::has;
using ::testing::HasSubstr;

// A body with both chips: the magnetometer of the fit tests, an accelerometer off by a known
// offset and scale.
class Body {
public:
    Body() : model_(test::random_sensor_model(31)) {}
    RawReading tumble() {
        orientation_ = test::random_orientation(rng_);
        return reading();
    }
    // Held still with `up` (body frame) pointing up.
    RawReading still(const Eigen::Vector3d& up, double heading_deg = 0.0) {
        orientation_ = Eigen::Quaterniond(Eigen::AngleAxisd(heading_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ())) *
                       rotation_between(up.normalized(), Eigen::Vector3d::UnitZ());
        return reading();
    }
    bool with_accelerometer = true;

private:
    RawReading reading() {
        model_.set_orientation(orientation_);
        std::optional<Eigen::Vector3d> accel;
        if (with_accelerometer) {
            const Eigen::Vector3d f = orientation_.conjugate() * Eigen::Vector3d::UnitZ();
            accel = Eigen::Vector3d(1.02, 0.98, 1.01).asDiagonal() * f + Eigen::Vector3d(0.03, -0.02, 0.06);
        }
        return {model_.sample_counts(), false, accel};
    }
    sim::SensorModel model_;
    Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
    std::mt19937_64 rng_{9};
};

ProcedureOptions gravity_options() {
    ProcedureOptions options;
    options.method = CalibrationMethod::Gravity;
    options.readings_per_pose = 30;
    return options;
}

std::vector<Notice> finish_free_rotation(Procedure& procedure, Body& body) {
    procedure.press(Key::Take);
    std::vector<Notice> seen;
    for (int i = 0; i < 3000 && procedure.phase() == Phase::Rotating; ++i) {
        procedure.feed(body.tumble());
        for (auto& n : procedure.take_notices()) seen.push_back(n);
    }
    return seen;
}

// Holds the body still at `up` until the pose is taken or refused; the notices.
std::vector<Notice> hold_pose(Procedure& procedure, Body& body, const Eigen::Vector3d& up, double heading_deg) {
    for (int i = 0; i < 40; ++i) procedure.feed(body.still(up, heading_deg));  // settle the live view
    procedure.press(Key::Take);
    std::vector<Notice> seen;
    for (int i = 0; i < 200 && procedure.phase() != Phase::Waiting && procedure.phase() != Phase::Review; ++i) {
        procedure.feed(body.still(up, heading_deg));
        for (auto& n : procedure.take_notices()) seen.push_back(n);
    }
    for (auto& n : procedure.take_notices()) seen.push_back(n);
    return seen;
}

const std::vector<Eigen::Vector3d>& twelve_ups() {
    static const std::vector<Eigen::Vector3d> ups{
        Eigen::Vector3d::UnitZ(),   -Eigen::Vector3d::UnitZ(),  Eigen::Vector3d::UnitX(),   -Eigen::Vector3d::UnitX(),
        Eigen::Vector3d::UnitY(),   -Eigen::Vector3d::UnitY(),  Eigen::Vector3d(1, 1, 1),   Eigen::Vector3d(-1, -1, 1),
        Eigen::Vector3d(-1, 1, 1),  Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(1, 1, -1)};
    return ups;
}

}  // namespace gravity_poses_test
using namespace gravity_poses_test;

TEST(CalibrateGravityPoses, AFreeRotationThenTwelvePosesTheSidesSuggestedFirst) {
    const Procedure procedure(gravity_options());
    ASSERT_EQ(procedure.steps().size(), 13u);
    EXPECT_TRUE(procedure.steps()[0].free_rotation);
    EXPECT_EQ(procedure.steps()[0].pose, 0);
    for (std::size_t i = 1; i < 13; ++i) {
        const Step& step = procedure.steps()[i];
        EXPECT_EQ(step.pose, static_cast<int>(i));
        EXPECT_FALSE(step.whole_turn);
        EXPECT_FALSE(step.free_rotation);
    }
    EXPECT_EQ(procedure.steps()[3].face, kProcedureFaces[2]);
    EXPECT_THAT(step_prompt(procedure.steps()[3], 3, 13, false), HasSubstr("still pose 3"));
    EXPECT_THAT(step_prompt(procedure.steps()[3], 3, 13, false), HasSubstr("with its +X side up"));
    EXPECT_THAT(step_prompt(procedure.steps()[9], 9, 13, false), HasSubstr("an edge or a corner"));
}

TEST(CalibrateGravityPoses, EachPoseIsAveragedTellsWhatIsMissingAndTheSamplesFit) {
    Body body;
    Procedure procedure(gravity_options());
    ASSERT_TRUE(has(finish_free_rotation(procedure, body), Kind::Taken));
    for (std::size_t p = 0; p < 12; ++p) {
        const auto notices = hold_pose(procedure, body, twelve_ups()[p], 37.0 * static_cast<double>(p));
        ASSERT_TRUE(has(notices, Kind::Taken)) << "pose " << p + 1;
        if (p == 0) {
            EXPECT_THAT(notices.back().message,
                        HasSubstr("Pose 1 taken. Gravity still to see: +x up, -x up, +y up, -y up, -z up and 2 corners"));
            EXPECT_THAT(status_line(procedure),
                        HasSubstr("gravity seen: +x . -x . +y . -y . +z # -z .  corners 0\n  X "));
        }
    }
    EXPECT_EQ(procedure.phase(), Phase::Review);
    EXPECT_TRUE(procedure.gravity_coverage_so_far().complete());
    const Samples samples = procedure.samples();
    const std::vector<StillPose> poses = still_poses_of(samples, procedure.options().gain_lsb_per_gauss);
    ASSERT_EQ(poses.size(), 12u);
    for (const StillPose& pose : poses) EXPECT_EQ(pose.readings, 30);
    for (const Sample& s : samples) EXPECT_FALSE(s.face.has_value()) << "no face is named without a brick";
    const Calibration cal = fit(CalibrationMethod::Gravity, samples);
    ASSERT_TRUE(cal.accel.has_value());
    // The accelerometer's offset and scale, found from the poses alone.
    EXPECT_LT((cal.accel->offset_g - Eigen::Vector3d(0.03, -0.02, 0.06)).norm(), 1e-3);
}

TEST(CalibrateGravityPoses, APoseTooNearAnEarlierOneOrWithoutTheAccelerometerIsRefused) {
    Body body;
    Procedure procedure(gravity_options());
    finish_free_rotation(procedure, body);
    ASSERT_TRUE(has(hold_pose(procedure, body, Eigen::Vector3d::UnitZ(), 0.0), Kind::Taken));
    // The same side up at another heading: gravity is where it was.
    const auto again = hold_pose(procedure, body, Eigen::Vector3d(0.1, 0.0, 1.0), 90.0);
    ASSERT_TRUE(has(again, Kind::SameFace));
    EXPECT_THAT(again.back().message, HasSubstr("from pose 1's; it adds little"));
    EXPECT_EQ(procedure.step().pose, 2) << "still pose 2";

    body.with_accelerometer = false;
    const auto blind = hold_pose(procedure, body, -Eigen::Vector3d::UnitZ(), 0.0);
    ASSERT_FALSE(has(blind, Kind::Taken));
    EXPECT_THAT(blind.back().message, HasSubstr("The accelerometer gave no reading during this pose"));
    EXPECT_EQ(procedure.step().pose, 2);

    body.with_accelerometer = true;
    ASSERT_TRUE(has(hold_pose(procedure, body, -Eigen::Vector3d::UnitZ(), 0.0), Kind::Taken));
    // b goes back one pose, not to the free rotation.
    procedure.press(Key::Back);
    EXPECT_EQ(procedure.step().pose, 2);
    EXPECT_THAT(procedure.take_notices().back().message, HasSubstr("Back to pose 2."));
}

}  // namespace
}  // namespace magcald::cli
