// The gravity method (no brick): the accelerometer from still poses, the magnetometer's
// ellipsoid and the rotation between them, against simulated sensors whose truth is known:
// the magnetometer of the calibration benchmark's error budget and an MPU6050-like
// accelerometer raw = K f + o, turned against the magnetometer.
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_auto.hpp"
#include "magcald/core/fit_gravity.hpp"
#include "magcald/core/rotation.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/units.hpp"
#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "test_least_squares_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace magcald;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {
// Named apart from the other unit tests' helpers (unity units).
namespace gravity_test {

double uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// raw_g = K f_body + o: scale and cross-axis errors, turned `misalignment` against the body.
struct TrueAccel {
    Eigen::Matrix3d k;
    Eigen::Vector3d o;
    Eigen::Vector3d raw(const Eigen::Vector3d& f_body) const { return k * f_body + o; }
    // The frame the method defines (body -> it).
    Eigen::Matrix3d frame() const { return sim::sensing_frame(k); }
};

TrueAccel random_accel(std::mt19937_64& rng, const Eigen::Matrix3d& turn = Eigen::Matrix3d::Identity()) {
    Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) k(r, c) += r == c ? uniform(rng, -0.03, 0.03) : uniform(rng, -0.02, 0.02);
    const Eigen::Matrix3d misalignment(Eigen::AngleAxisd(uniform(rng, 1.0, 2.0) * kDegToRad, random_unit(rng)));
    return {k * misalignment * turn,
            Eigen::Vector3d(uniform(rng, -0.05, 0.05), uniform(rng, -0.05, 0.05), uniform(rng, -0.08, 0.08))};
}

// Gravity's direction in the body for the twelve poses calibrate asks for: the six sides, then
// six corners; each tipped up to 10 degrees off.
std::vector<Eigen::Vector3d> twelve_ups(std::mt19937_64& rng, int count = 12) {
    const std::array<Eigen::Vector3d, 12> ideal{
        Eigen::Vector3d::UnitX(),   -Eigen::Vector3d::UnitX(),   Eigen::Vector3d::UnitY(),
        -Eigen::Vector3d::UnitY(),  Eigen::Vector3d::UnitZ(),    -Eigen::Vector3d::UnitZ(),
        Eigen::Vector3d(1, 1, 1),   Eigen::Vector3d(-1, -1, 1),  Eigen::Vector3d(-1, 1, 1),
        Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1),  Eigen::Vector3d(1, 1, -1)};
    std::vector<Eigen::Vector3d> ups;
    for (int i = 0; i < count; ++i) {
        const Eigen::Vector3d u = ideal[static_cast<std::size_t>(i)].normalized();
        const Eigen::Vector3d across = random_unit(rng).cross(u).normalized();
        ups.push_back(Eigen::AngleAxisd(uniform(rng, 0.0, 10.0) * kDegToRad, across) * u);
    }
    return ups;
}

// The body's orientation with `up` (body frame) pointing up and a random heading.
Eigen::Quaterniond pose_with_up(const Eigen::Vector3d& up, std::mt19937_64& rng) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(uniform(rng, -180.0, 180.0) * kDegToRad, Eigen::Vector3d::UnitZ())) *
           rotation_between(up, Eigen::Vector3d::UnitZ());
}

Eigen::Quaterniond random_orientation(std::mt19937_64& rng) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(uniform(rng, 0.0, 2.0 * M_PI), random_unit(rng)));
}

constexpr double kGain = 1090.0;

struct Rig {
    sim::SensorModel mag;
    TrueAccel accel;
};

Rig make_rig(std::uint64_t seed, const Eigen::Matrix3d& accel_turn = Eigen::Matrix3d::Identity(),
             const sim::RandomSensorSpec& spec = {}) {
    std::mt19937_64 rng(seed);
    sim::SensorModel mag(sim::WorldField{50.0, 65.0}, sim::random_sensor(spec, rng), kGain, rng());
    return {std::move(mag), random_accel(rng, accel_turn)};
}

// A rig in `field` whose magnetometer reads with `noise_counts` of noise, drawn from `rng`, which
// the recording then goes on drawing from.
Rig noisy_rig(const sim::WorldField& field, double noise_counts, std::mt19937_64& rng) {
    sim::RandomSensorSpec spec;
    spec.noise_counts = noise_counts;
    sim::SensorModel mag(field, sim::random_sensor(spec, rng), kGain, rng());
    return {std::move(mag), random_accel(rng)};
}

// A free rotation of 600 readings, then the poses (`readings` each, the accelerometer
// noise-free unless `accel_noise_g` is given).
Samples record(Rig& rig, const std::vector<Eigen::Vector3d>& ups, std::mt19937_64& rng, int readings = 20,
               double accel_noise_g = 0.0) {
    std::normal_distribution<double> unit_noise(0.0, 1.0);
    Samples rows;
    for (int i = 0; i < 600; ++i) {
        rig.mag.set_orientation(random_orientation(rng));
        rows.push_back({rig.mag.sample_counts(), std::nullopt, std::nullopt});
    }
    for (std::size_t p = 0; p < ups.size(); ++p) {
        const Eigen::Quaterniond q = pose_with_up(ups[p], rng);
        rig.mag.set_orientation(q);
        for (int i = 0; i < readings; ++i) {
            Eigen::Vector3d force = rig.accel.raw(q.conjugate() * Eigen::Vector3d::UnitZ());
            if (accel_noise_g > 0.0) force += accel_noise_g * Eigen::Vector3d(unit_noise(rng), unit_noise(rng), unit_noise(rng));
            Sample s{rig.mag.sample_counts(), std::nullopt, std::nullopt, force};
            s.pose = static_cast<int>(p) + 1;
            rows.push_back(s);
        }
    }
    return rows;
}

std::vector<Eigen::Vector3d> pose_means(const TrueAccel& accel, const std::vector<Eigen::Vector3d>& ups) {
    std::vector<Eigen::Vector3d> means;
    for (const auto& up : ups) means.push_back(accel.raw(up));
    return means;
}

template <typename Fit>
std::string refusal(Fit&& fit) {
    try {
        fit();
    } catch (const FitError& e) {
        return e.what();
    }
    return "";
}

// RMS heading error over tilted poses (pitch and roll up to 45 degrees), in the accelerometer's
// frame, from the exact field and gravity there as the truth.
double tilted_heading_rms_deg(const Calibration& cal, Rig& rig, std::mt19937_64& rng) {
    const Eigen::Matrix3d body_to_frame = rig.accel.frame();
    const Eigen::Vector3d world_field = rig.mag.field().vector_ut();
    double sum_sq = 0.0;
    int n = 0;
    for (int i = 0; i < 200; ++i) {
        const Eigen::Quaterniond q =
            sim::euler_orientation(uniform(rng, -45.0, 45.0), uniform(rng, -45.0, 45.0), uniform(rng, 0.0, 360.0));
        rig.mag.set_orientation(q);
        const Eigen::Matrix3d world_to_frame = body_to_frame * q.conjugate().toRotationMatrix();
        const double truth =
            *tilt_compensated_heading(world_to_frame * world_field, world_to_frame * Eigen::Vector3d::UnitZ()).heading_deg;
        const Eigen::Vector3d field = apply_calibration(cal, counts_to_microtesla(rig.mag.ideal_counts(), kGain));
        const Eigen::Vector3d force = apply_accel_calibration(*cal.accel, rig.accel.raw(q.conjugate() * Eigen::Vector3d::UnitZ()));
        const double error = std::remainder(tilt_compensated_heading(field, force).heading_deg.value_or(1e9) - truth, 360.0);
        sum_sq += error * error;
        ++n;
    }
    return std::sqrt(sum_sq / n);
}

}  // namespace gravity_test
}  // namespace

using namespace gravity_test;

TEST(AccelPoses, TwelvePosesRecoverTheChipInItsOwnFrameWithALowerTriangularMatrix) {
    std::mt19937_64 rng(1);
    for (int trial = 0; trial < 20; ++trial) {
        const TrueAccel accel = random_accel(rng);
        const std::vector<Eigen::Vector3d> ups = twelve_ups(rng);
        const AccelFit fit = fit_accel_poses(pose_means(accel, ups));
        const Eigen::Matrix3d& s = fit.calibration.matrix;
        EXPECT_EQ(s(0, 1), 0.0);
        EXPECT_EQ(s(0, 2), 0.0);
        EXPECT_EQ(s(1, 2), 0.0);
        EXPECT_LT((fit.calibration.offset_g - accel.o).norm(), 1e-6) << "trial " << trial;
        // Every direction comes out as the truth seen in the chip's own frame.
        for (int i = 0; i < 50; ++i) {
            const Eigen::Vector3d f = random_unit(rng);
            EXPECT_LT((apply_accel_calibration(fit.calibration, accel.raw(f)) - accel.frame() * f).norm(), 1e-6);
        }
        EXPECT_LT(fit.rms_residual_g, 1e-9);
        EXPECT_GT(fit.calibration.expected_tilt_error_deg, 0.0) << "the assumed noise of a pose's mean";
        EXPECT_LT(fit.calibration.expected_tilt_error_deg, 0.1);
    }
}

// The pose fit's Jacobian, with the cross axis and without, against central differences away
// from the solution (a start off in every parameter).
TEST(AccelPoses, TheFitsJacobianIsItsResidualsDerivative) {
    std::mt19937_64 rng(4);
    const TrueAccel accel = random_accel(rng);
    const std::vector<Eigen::Vector3d> means = pose_means(accel, twelve_ups(rng));
    for (const bool cross_axis : {true, false}) {
        Eigen::VectorXd start(cross_axis ? 9 : 6);
        if (cross_axis)
            start << 0.02, -0.03, 0.05, 0.98, 0.01, 1.03, -0.02, 0.015, 0.97;
        else
            start << 0.02, -0.03, 0.05, 0.98, 1.03, 0.97;
        const LeastSquaresProblem problem = gravity_detail::pose_magnitude_problem(means, cross_axis);
        EXPECT_LT(test::jacobian_error_against_differences(problem, start), 1e-7)
            << (cross_axis ? "with" : "without") << " the cross axis";
        // One residual per pose, each mapped to its own pose (what the robust fit judges).
        Eigen::VectorXd residuals;
        problem.evaluate(start, residuals, nullptr);
        EXPECT_EQ(problem.reading_count, 12);
        EXPECT_EQ(residuals.size(), 12);
        std::vector<int> own(12);
        std::iota(own.begin(), own.end(), 0);
        EXPECT_EQ(problem.reading_of_residual, own);
    }
}

// The expected tilt error on a covariance with a known answer: a perfect S and one parameter
// uncertain (variance sigma^2, the rest pinned). An offset error e along one axis tilts a
// reading at u by the part of e across u: over the 26 cube directions its mean square is 2/3
// sigma^2 whichever axis (as over the whole sphere). A scale error on s00 moves u by
// sigma u_x along x: across u, sigma^2 u_x^2 (1 - u_x^2), which only the eight x edges (1/4)
// and the eight corners (2/9) have: (8/4 + 8 * 2/9) / 26 sigma^2.
TEST(AccelPoses, TheExpectedTiltErrorIsTheCovariancesMeanAcrossTheDirections) {
    Eigen::VectorXd perfect(6);
    perfect << 0.0, 0.0, 0.0, 1.0, 1.0, 1.0;
    const double sigma = 0.002;
    const auto one_uncertain = [](int parameter) {
        Eigen::MatrixXd normal = 1e30 * Eigen::MatrixXd::Identity(6, 6);
        normal(parameter, parameter) = 1.0;
        return normal;
    };
    const double offset_deg = std::atan(std::sqrt(2.0 / 3.0) * sigma) * kRadToDeg;
    for (int axis = 0; axis < 3; ++axis)
        EXPECT_NEAR(gravity_detail::expected_tilt_error_deg(perfect, false, one_uncertain(axis), sigma), offset_deg,
                    1e-9 * offset_deg)
            << "offset " << axis;
    const double scale_deg = std::atan(std::sqrt((8.0 / 4.0 + 8.0 * 2.0 / 9.0) / 26.0) * sigma) * kRadToDeg;
    EXPECT_NEAR(gravity_detail::expected_tilt_error_deg(perfect, false, one_uncertain(3), sigma), scale_deg,
                1e-9 * scale_deg);
}

namespace {

// Twelve poses' means of a random accelerometer, each off by 3 mg of noise a pose.
std::vector<Eigen::Vector3d> noisy_pose_means() {
    std::mt19937_64 rng(6);
    std::normal_distribution<double> normal(0.0, 0.003);
    const TrueAccel accel = random_accel(rng);
    std::vector<Eigen::Vector3d> means = pose_means(accel, twelve_ups(rng));
    for (Eigen::Vector3d& a : means) a += Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    return means;
}

}  // namespace

// The residual a pose fit reports is the RMS of its poses' corrected magnitudes off 1 g: noisy
// poses checked against the calibration the fit returns.
TEST(AccelPoses, TheResidualIsTheRmsOfTheCorrectedMagnitudesOffOneG) {
    const std::vector<Eigen::Vector3d> means = noisy_pose_means();
    const AccelFit fit = fit_accel_poses(means);
    double sum_sq = 0.0;
    for (const Eigen::Vector3d& a : means) sum_sq += std::pow(apply_accel_calibration(fit.calibration, a).norm() - 1.0, 2);
    const double rms = std::sqrt(sum_sq / static_cast<double>(means.size()));
    EXPECT_GT(rms, 1e-4) << "noise the fit cannot absorb";
    EXPECT_NEAR(fit.rms_residual_g, rms, 1e-9);
}

// The noise behind the expected tilt error is the residuals' over the poses the nine parameters
// leave spare: the same twelve noisy poses taken twice have the same noise, twice the normal
// matrix and 24 - 9 = 15 spare instead of 3, so the tilt error's variance is 3/15 of the once
// taken's over two, its angle sqrt(3 / 15) as large.
TEST(AccelPoses, TheExpectedTiltErrorCountsThePosesTheParametersLeaveSpare) {
    const std::vector<Eigen::Vector3d> means = noisy_pose_means();
    std::vector<Eigen::Vector3d> twice = means;
    twice.insert(twice.end(), means.begin(), means.end());
    const AccelFit once_fit = fit_accel_poses(means), twice_fit = fit_accel_poses(twice);
    ASSERT_GT(once_fit.rms_residual_g * std::sqrt(12.0 / 3.0), 0.0003) << "over the assumed noise";
    EXPECT_NEAR(twice_fit.calibration.expected_tilt_error_deg / once_fit.calibration.expected_tilt_error_deg,
                std::sqrt(3.0 / 15.0), 1e-6);
}

TEST(AccelPoses, SixToNinePosesFitOffsetAndScaleOnly) {
    std::mt19937_64 rng(2);
    TrueAccel accel{Eigen::Vector3d(1.02, 0.97, 1.01).asDiagonal(), Eigen::Vector3d(0.03, -0.04, 0.07)};
    const AccelFit fit = fit_accel_poses(pose_means(accel, twelve_ups(rng, 8)));
    EXPECT_TRUE(fit.calibration.matrix.isDiagonal());
    EXPECT_LT((fit.calibration.offset_g - accel.o).norm(), 1e-6);
    std::mt19937_64 six_rng(2);
    EXPECT_NO_THROW(fit_accel_poses(pose_means(accel, twelve_ups(six_rng, 6)))) << "six, the fewest, are enough";
    EXPECT_LT((fit.calibration.matrix * accel.k - Eigen::Matrix3d::Identity()).norm(), 1e-6);
}

TEST(AccelPoses, RefusesTooFewPosesPosesOnOneSideAndAPoseThatMoved) {
    std::mt19937_64 rng(3);
    const TrueAccel accel = random_accel(rng);
    const std::vector<Eigen::Vector3d> ups = twelve_ups(rng);
    EXPECT_NE(refusal([&] { (void)fit_accel_poses(pose_means(accel, {ups.begin(), ups.begin() + 5})); })
                  .find("5 still poses are too few for the accelerometer: at least 6"),
              std::string::npos);

    // Twelve poses, all within 30 degrees of +z up: the fit is free, and the message says which
    // sides are missing.
    std::vector<Eigen::Vector3d> top;
    for (int i = 0; i < 12; ++i)
        top.push_back(Eigen::AngleAxisd(30.0 * kDegToRad, Eigen::Vector3d(std::cos(i), std::sin(i), 0)) * Eigen::Vector3d::UnitZ());
    const std::string one_side = refusal([&] { (void)fit_accel_poses(pose_means(accel, top)); });
    EXPECT_NE(one_side.find("leave the accelerometer's calibration free"), std::string::npos) << one_side;
    EXPECT_NE(one_side.find("add poses with +x up, -x up, +y up, -y up and -z up"), std::string::npos) << one_side;

    // Pose 4 read while the body was pushed: 1.1 g along its up.
    std::vector<Eigen::Vector3d> means = pose_means(accel, ups);
    means[3] = accel.raw(1.1 * ups[3]);
    const std::string moved = refusal([&] { (void)fit_accel_poses(means); });
    EXPECT_NE(moved.find("accelerometer pose 4 reads"), std::string::npos) << "[" << moved << "]";
    EXPECT_NE(moved.find("the body moved while it was read"), std::string::npos) << moved;

    means = pose_means(accel, ups);
    means[6] = Eigen::Vector3d(0.0, 0.0, 9.81);  // m/s^2, not g
    EXPECT_NE(refusal([&] { (void)fit_accel_poses(means); }).find("accelerometer pose 7: the mean reading is 9.810 g"),
              std::string::npos);

    // Every pose is checked, the first and the last too.
    for (const std::size_t pose : {std::size_t{0}, means.size() - 1}) {
        means = pose_means(accel, ups);
        means[pose] = Eigen::Vector3d(0.0, 0.0, 0.5);
        EXPECT_NE(refusal([&] { (void)fit_accel_poses(means); })
                      .find("accelerometer pose " + std::to_string(pose + 1) + ": the mean reading is 0.500 g"),
                  std::string::npos);
    }

    // The magnitude limits (0.7 and 1.3 g) hold at their values: a pose of exactly 1.3 g or 0.7 g
    // is about 1 g (then named as a pose that moved, as it is), a hair beyond is not.
    for (const double g : {kMaxStillAccelG, kMinStillAccelG}) {
        means = pose_means(accel, ups);
        means[6] = Eigen::Vector3d(0.0, 0.0, g);
        const std::string at_limit = refusal([&] { (void)fit_accel_poses(means); });
        EXPECT_EQ(at_limit.find("not about 1 g"), std::string::npos) << at_limit;
        means[6] = Eigen::Vector3d(0.0, 0.0, std::nextafter(g, g > 1.0 ? 2.0 : 0.0));
        EXPECT_NE(refusal([&] { (void)fit_accel_poses(means); }).find("accelerometer pose 7: the mean reading is"),
                  std::string::npos);
    }
}

// The first pose is judged by the others as every pose is: read while the body was pushed
// (1.1 g along its up), pose 1 is the one named. (The poses of the refusals' test, the one it
// pushes put first: a pose of high leverage, which the others cannot judge, would not do.)
TEST(AccelPoses, TheFirstPoseReadWhileTheBodyMovedIsNamed) {
    std::mt19937_64 rng(3);
    const TrueAccel accel = random_accel(rng);
    std::vector<Eigen::Vector3d> ups = twelve_ups(rng);
    std::rotate(ups.begin(), ups.begin() + 3, ups.end());
    std::vector<Eigen::Vector3d> means = pose_means(accel, ups);
    means[0] = accel.raw(1.1 * ups[0]);
    const std::string moved = refusal([&] { (void)fit_accel_poses(means); });
    EXPECT_NE(moved.find("accelerometer pose 1 reads"), std::string::npos) << "[" << moved << "]";
}

// An axis that reads under half a g per g is refused by its scale, also where no pose reads
// under 0.7 g: here x reads 0.45 g per g, and the twelve poses keep x at most 0.7 of their up.
TEST(AccelPoses, AnAxisOfUnderHalfAGPerGIsRefusedThoughEveryPoseReadsOverPointSeven) {
    const TrueAccel accel{Eigen::Vector3d(0.45, 1.0, 1.0).asDiagonal(), Eigen::Vector3d::Zero()};
    std::vector<Eigen::Vector3d> ups;
    for (int i = 0; i < 12; ++i) {  // x from 0.7 to -0.7, turned about x by the golden angle
        const double x = 0.7 - 0.35 * (i % 5), across = std::sqrt(1.0 - x * x), turn = 137.5 * i * kDegToRad;
        ups.emplace_back(x, across * std::cos(turn), across * std::sin(turn));
    }
    const std::vector<Eigen::Vector3d> means = pose_means(accel, ups);
    for (const Eigen::Vector3d& m : means) ASSERT_GT(m.norm(), kMinStillAccelG);
    EXPECT_NE(refusal([&] { (void)fit_accel_poses(means); })
                  .find("the accelerometer's fitted axis scales are 0.450..1.000 g per g, not about 1"),
              std::string::npos)
        << refusal([&] { (void)fit_accel_poses(means); });
}

// Both sides of the 35 degrees: the boundary itself is outside ("within" is strict). The
// pose at exactly 35 degrees is exact in doubles: its components' squares sum to 1, so the
// normalisation leaves its x, cos 35 degrees, to the last bit.
TEST(GravityCoverage, ASideIsSeenOnlyStrictlyWithinThirtyFiveDegreesOfItsAxis) {
    const auto pose_at = [](double degrees) {
        return Eigen::Vector3d(std::cos(degrees * kDegToRad), std::sin(degrees * kDegToRad), 0.0);
    };
    const double boundary_cos = std::cos(35.0 * kDegToRad);
    const Eigen::Vector3d boundary(boundary_cos, std::sqrt(1.0 - boundary_cos * boundary_cos), 0.0);
    ASSERT_EQ(boundary.normalized().x(), boundary_cos);
    EXPECT_THAT(gravity_coverage(std::vector{pose_at(34.99)}).missing_words(), Not(HasSubstr("+x up")));
    EXPECT_THAT(gravity_coverage(std::vector{boundary}).missing_words(), HasSubstr("+x up"));
    EXPECT_THAT(gravity_coverage(std::vector{pose_at(35.01)}).missing_words(), HasSubstr("+x up"));
}

// A corner (three sides equally up) is seen within 30 degrees of its diagonal, whichever way
// off it the pose leans, for each of the eight.
TEST(GravityCoverage, ACornerIsSeenWithinThirtyDegreesOfItsDiagonal) {
    for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d diagonal =
            Eigen::Vector3d(c & 1 ? -1.0 : 1.0, c & 2 ? -1.0 : 1.0, c & 4 ? -1.0 : 1.0).normalized();
        const Eigen::Vector3d p = diagonal.unitOrthogonal(), q = diagonal.cross(p);
        for (const Eigen::Vector3d& lean : {p, Eigen::Vector3d(-p), q, Eigen::Vector3d(-q)}) {
            const auto leaning = [&](double degrees) {
                return std::vector{Eigen::Vector3d(std::cos(degrees * kDegToRad) * diagonal +
                                                   std::sin(degrees * kDegToRad) * lean)};
            };
            EXPECT_EQ(gravity_coverage(leaning(29.0)).corners, 1) << "corner " << c;
            EXPECT_EQ(gravity_coverage(leaning(31.0)).corners, 0) << "corner " << c;
        }
    }
}

TEST(GravityCoverage, NamesTheSidesAndCornersStillMissing) {
    std::vector<Eigen::Vector3d> seen{Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.9, 0.1, 0.2)};
    GravityCoverage coverage = gravity_coverage(seen);
    EXPECT_FALSE(coverage.complete());
    EXPECT_EQ(coverage.missing_words(), "-x up, +y up, -y up and 2 corners (three sides equally up)");
    seen.push_back(-Eigen::Vector3d::UnitX());
    seen.push_back(Eigen::Vector3d::UnitY());
    seen.push_back(-Eigen::Vector3d::UnitY());
    seen.push_back(Eigen::Vector3d(1, 1, 1));
    EXPECT_EQ(gravity_coverage(seen).missing_words(), "1 corner (three sides equally up)");
    seen.push_back(Eigen::Vector3d(-1, 1, -1.2));
    coverage = gravity_coverage(seen);
    EXPECT_TRUE(coverage.complete());
    EXPECT_EQ(coverage.corners, 2);
    EXPECT_EQ(coverage.missing_words(), "");
}

TEST(FitGravity, WithoutABrickTheTiltedHeadingIsRightInTheAccelerometersFrame) {
    for (std::uint64_t seed : {11u, 12u, 13u}) {
        Rig rig = make_rig(seed);
        std::mt19937_64 rng(seed * 7);
        const Samples rows = record(rig, twelve_ups(rng), rng);
        const Calibration cal = fit(CalibrationMethod::Gravity, rows);
        EXPECT_EQ(cal.method, CalibrationMethod::Gravity);
        ASSERT_TRUE(cal.accel.has_value());
        EXPECT_FALSE(cal.accel->model.has_value()) << "the caller names the chip";
        const Calibration raw_accel = [&] {
            Calibration c = cal;
            c.accel = AccelCalibration{};  // the hobby examples: the accelerometer as it reads
            return c;
        }();
        const double rms = tilted_heading_rms_deg(cal, rig, rng);
        EXPECT_LT(rms, 0.3) << "seed " << seed;
        EXPECT_GT(tilted_heading_rms_deg(raw_accel, rig, rng), 5.0 * rms) << "and the accelerometer's own fit matters";
        EXPECT_GT(cal.quality.expected_heading_error_deg, 0.0);
        EXPECT_LT(cal.quality.vertical_field_ut, -40.0) << "the field dips down at 65 degrees: V = -45 uT";
        EXPECT_GT(cal.quality.vertical_field_ut, -50.0);
    }
}

TEST(FitGravity, FindsAMagnetometerTurnedAQuarterAgainstTheAccelerometerAndCorrectsIt) {
    const Eigen::Matrix3d quarter(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
    Rig rig = make_rig(21, quarter);
    std::mt19937_64 rng(5);
    const Calibration cal = fit(CalibrationMethod::Gravity, record(rig, twelve_ups(rng), rng));
    EXPECT_NEAR(std::sqrt(cal.quality.mount_rotation_deg[0] * cal.quality.mount_rotation_deg[0] +
                          cal.quality.mount_rotation_deg[1] * cal.quality.mount_rotation_deg[1] +
                          cal.quality.mount_rotation_deg[2] * cal.quality.mount_rotation_deg[2]),
                90.0, 5.0);
    EXPECT_LT(tilted_heading_rms_deg(cal, rig, rng), 0.3);
}

// The gravity method's free rows are fitted as the ellipsoid method fits them, noise floor
// included: on the same rows (rounding their only noise, so the floor decides the fit's noise)
// both give the same offset and state the same noise.
TEST(FitGravity, ItsFreeRowsAreFittedAsTheEllipsoidMethodFitsThem) {
    sim::RandomSensorSpec quiet;
    quiet.noise_counts = 0.0;
    Rig rig = make_rig(21, Eigen::Matrix3d::Identity(), quiet);
    std::mt19937_64 rng(21 * 7);
    const Samples rows = record(rig, twelve_ups(rng), rng);
    const Calibration gravity = fit(CalibrationMethod::Gravity, rows);
    const Calibration ellipsoid = fit(CalibrationMethod::Ellipsoid, rows);
    EXPECT_EQ(gravity.offset_ut, ellipsoid.offset_ut);
    EXPECT_EQ(gravity.quality.noise_ut, ellipsoid.quality.noise_ut);
}

TEST(FitGravity, SaysWhichStageRefused) {
    Rig rig = make_rig(31);
    std::mt19937_64 rng(6);
    Samples rows = record(rig, {}, rng);
    EXPECT_NE(refusal([&] { (void)fit_gravity(rows); })
                  .find("gravity, accelerometer stage: 0 still poses are too few for the accelerometer"),
              std::string::npos);
    // Poses without the free rotation: too few readings for the ellipsoid.
    rows = record(rig, twelve_ups(rng), rng, 3);
    rows.erase(rows.begin(), rows.begin() + 600);
    EXPECT_NE(refusal([&] { (void)fit_gravity(rows); }).find("gravity, ellipsoid stage: 36 free-rotation readings are too few"),
              std::string::npos);
}

TEST(FitGravity, StillPosesAreTheMeansOfTheirRowsAndFaceRowsAreNotPoses) {
    Samples rows;
    Sample a{Eigen::Vector3d(100, 0, 0), std::nullopt, std::nullopt, Eigen::Vector3d(0, 0, 1)};
    a.pose = 2;
    Sample b{Eigen::Vector3d(200, 0, 0), std::nullopt, std::nullopt, Eigen::Vector3d(0, 0, 0.98)};
    b.pose = 2;
    Sample c{Eigen::Vector3d(0, 50, 0), std::nullopt, std::nullopt, Eigen::Vector3d(1, 0, 0)};
    c.pose = 1;
    Sample no_accel{Eigen::Vector3d(9, 9, 9), std::nullopt, std::nullopt};
    no_accel.pose = 1;
    Sample face{Eigen::Vector3d(9, 9, 9), Face::PlusZ, std::nullopt, Eigen::Vector3d(0, 0, 1)};
    face.pose = 1;
    // A magnetometer reading saturated on an axis (-4096) is no reading: left out of its pose.
    Sample saturated{Eigen::Vector3d(-4096, 0, 0), std::nullopt, std::nullopt, Eigen::Vector3d(0, 0, 1)};
    saturated.pose = 2;
    rows = {a, b, c, no_accel, face, saturated, {Eigen::Vector3d(1, 2, 3), std::nullopt, std::nullopt}};
    const std::vector<StillPose> poses = still_poses_of(rows, 100.0);
    ASSERT_EQ(poses.size(), 2u);
    EXPECT_EQ(poses[0].number, 2);
    EXPECT_EQ(poses[0].readings, 2);
    EXPECT_TRUE(poses[0].mean_raw_ut.isApprox(Eigen::Vector3d(150, 0, 0)));  // counts at 100 LSB/G are uT
    EXPECT_TRUE(poses[0].mean_raw_g.isApprox(Eigen::Vector3d(0, 0, 0.99)));
    EXPECT_EQ(poses[1].number, 1);
    EXPECT_EQ(poses[1].readings, 1);
}

TEST(FitGravity, AutoChoosesItForFreeRowsAndPosesAndTheCsvKeepsThePoses) {
    Rig rig = make_rig(41);
    std::mt19937_64 rng(8);
    const Samples rows = record(rig, twelve_ups(rng), rng, 5);
    const AutoFit chosen = fit_auto(rows);
    EXPECT_EQ(chosen.method, CalibrationMethod::Gravity) << chosen.reason;
    EXPECT_NE(chosen.reason.find("12 still poses"), std::string::npos) << chosen.reason;
    // The record file round trip: the same poses, so the same calibration.
    const SampleCsv again = parse_sample_csv(format_sample_csv(rows), "run.csv");
    EXPECT_TRUE(fit_gravity(again.samples).matrix.isApprox(chosen.calibration.matrix, 1e-12));
}

// The estimate it reports is of the error it leaves: within a factor of two of the tilted
// heading error measured over the rig's own poses, seed after seed (a horizontal field taken
// as sqrt(F^2 + V^2) instead of sqrt(F^2 - V^2) at 65 degrees of dip made it a third).
// A heading has only the horizontal field: with the inclination kept (85 degrees), half the
// field is half the horizontal field against the same noise, and a larger uncertainty (its
// noise parts twice as large, the tilt's part, tan I times the tilt error, the same), however
// far under 1 uT the horizontal field is (here 0.44 and 0.22 uT).
TEST(FitGravity, TheUncertaintyGrowsAsTheHorizontalFieldShrinksHoweverWeak) {
    sim::RandomSensorSpec spec;
    spec.noise_counts = 0.5;  // the field is 55 and 27 counts
    std::vector<double> uncertainty;
    for (const double strength : {5.0, 2.5}) {
        std::mt19937_64 rng(17);
        sim::SensorModel mag(sim::WorldField{strength, 85.0}, sim::random_sensor(spec, rng), gravity_test::kGain, rng());
        Rig rig{std::move(mag), random_accel(rng)};
        const Calibration cal = fit(CalibrationMethod::Gravity, record(rig, twelve_ups(rng), rng));
        uncertainty.push_back(cal.quality.estimate_parts.uncertainty_deg);
        // It holds the tilt's part whatever the field: tan I (11.4) times the tilt error.
        ASSERT_TRUE(cal.accel);
        const double tilt_part = std::tan(85.0 * kDegToRad) * cal.accel->expected_tilt_error_deg;
        EXPECT_GT(uncertainty.back(), 0.8 * tilt_part) << strength << " uT: the tilt's part " << tilt_part << " deg";
    }
    EXPECT_GT(uncertainty[1] / uncertainty[0], 1.25) << uncertainty[0] << " and " << uncertainty[1] << " deg";
    EXPECT_LT(uncertainty[1] / uncertainty[0], 2.0) << uncertainty[0] << " and " << uncertainty[1] << " deg";
}

// The tilt's part is there under 1 uT of horizontal field too: a noisy accelerometer (0.02 g a
// reading) at 5 uT dipping 85 degrees (0.44 uT horizontal) leaves a tilt error that tan I (11.4)
// makes most of the estimate.
TEST(FitGravity, TheTiltsPartCountsUnderOneMicroteslaOfHorizontalField) {
    std::mt19937_64 rng(19);
    Rig rig = noisy_rig(sim::WorldField{5.0, 85.0}, 0.5, rng);
    const Calibration cal = fit(CalibrationMethod::Gravity, record(rig, twelve_ups(rng), rng, 20, 0.02));
    ASSERT_TRUE(cal.accel);
    const double tilt_part = std::tan(85.0 * kDegToRad) * cal.accel->expected_tilt_error_deg;
    ASSERT_GT(tilt_part, 1.0);
    // The fit's tan I is its own estimate at 0.44 uT of horizontal field (aarch64's rounding puts
    // it some 8 % under the true 11.4): most of the estimate, not all of it, is asserted.
    EXPECT_GT(cal.quality.estimate_parts.uncertainty_deg, 0.8 * tilt_part);
    EXPECT_LT(cal.quality.estimate_parts.uncertainty_deg, 2.0 * tilt_part);
}

// The alignment's part: the dips' scatter over the square root of the poses, for each of the
// turn about the vertical (one to one) and the two tilts (tan I each), so sec I in all. A noisy
// magnetometer dipping 80 degrees (sec I 5.8) with a noise-free accelerometer: that part is
// most of the estimate, and the estimate is at least it (the dips' scatter worked out here from
// the poses' own means, as the fit's alignment stage sees them).
TEST(FitGravity, TheAlignmentsPartIsTheDipScatterOverRootNTimesSecantI) {
    std::mt19937_64 rng(23);
    Rig rig = noisy_rig(sim::WorldField{50.0, 80.0}, 3.0, rng);
    const Samples samples = record(rig, twelve_ups(rng), rng, 2);  // two readings a pose: noisy dips
    const Calibration cal = fit(CalibrationMethod::Gravity, samples);
    ASSERT_TRUE(cal.accel);
    std::vector<Eigen::Vector3d> fields, forces;
    for (const StillPose& pose : still_poses_of(samples, gravity_test::kGain)) {
        fields.push_back(apply_calibration(cal, pose.mean_raw_ut));
        forces.push_back(apply_accel_calibration(*cal.accel, pose.mean_raw_g));
    }
    ASSERT_EQ(fields.size(), 12u);
    const AlignmentFit alignment = fit_alignment(fields, forces);
    const double part = alignment.inclination_scatter_deg / std::sqrt(12.0) / std::cos(alignment.inclination_deg * kDegToRad);
    EXPECT_GT(cal.quality.estimate_parts.uncertainty_deg, 0.98 * part);
    EXPECT_LT(cal.quality.estimate_parts.uncertainty_deg, 1.5 * part) << "most of the estimate";
}

TEST(FitGravity, ItsExpectedHeadingErrorIsTheErrorItLeaves) {
    for (std::uint64_t seed : {11u, 12u, 13u, 14u, 15u, 16u}) {
        Rig rig = make_rig(seed);
        std::mt19937_64 rng(seed * 7);
        const Calibration cal = fit(CalibrationMethod::Gravity, record(rig, twelve_ups(rng), rng));
        const double truth = tilted_heading_rms_deg(cal, rig, rng);   // 0.05 to 0.12 degrees
        EXPECT_GT(cal.quality.expected_heading_error_deg, 0.5 * truth) << "seed " << seed;
        EXPECT_LT(cal.quality.expected_heading_error_deg, 2.0 * truth) << "seed " << seed;
    }
}
