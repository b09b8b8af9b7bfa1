// The accelerometer's six-position calibration and its alignment to the magnetometer, against
// sensors built here: raw = S up + o with a known S (scale, cross-axis, misalignment) and o,
// and poses whose field and gravity are the world's seen through R^T.
#include "magcald/core/accel_calibration.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/rotation.hpp"
#include "magcald/core/units.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

using namespace magcald;

namespace {
// Named apart from the other unit tests' helpers: the tests are compiled as unity units.
namespace accel_test {

double uniform(std::mt19937_64& rng, double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
}

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

Eigen::Matrix3d rotation_deg(const Eigen::Vector3d& axis, double degrees) {
    return Eigen::AngleAxisd(degrees * kDegToRad, axis.normalized()).toRotationMatrix();
}

// An MPU6050-like chip: raw_g = S f + o, S = (I + scale + cross-axis) * misalignment.
struct TrueAccel {
    Eigen::Matrix3d s;
    Eigen::Vector3d o;
    Eigen::Vector3d raw(const Eigen::Vector3d& up) const { return s * up + o; }
};

TrueAccel random_accel(std::mt19937_64& rng) {
    Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) k(r, c) += r == c ? uniform(rng, -0.03, 0.03) : uniform(rng, -0.02, 0.02);
    const Eigen::Matrix3d misalignment = rotation_deg(random_unit(rng), uniform(rng, 0.0, 2.0));
    return {k * misalignment,
            Eigen::Vector3d(uniform(rng, -0.08, 0.08), uniform(rng, -0.08, 0.08), uniform(rng, -0.08, 0.08))};
}

const std::vector<Eigen::Vector3d>& six_ups() {
    static const std::vector<Eigen::Vector3d> ups{Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                                  Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                                  Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
    return ups;
}

std::vector<AccelPose> six_poses(const TrueAccel& accel) {
    std::vector<AccelPose> poses;
    for (const auto& up : six_ups()) poses.push_back({up, accel.raw(up)});
    return poses;
}

// The angle between the corrected reading and the true up, degrees.
double tilt_error_deg(const AccelCalibration& cal, const TrueAccel& accel, const Eigen::Vector3d& up) {
    const Eigen::Vector3d corrected = apply_accel_calibration(cal, accel.raw(up));
    return std::atan2(corrected.cross(up).norm(), corrected.dot(up)) * kRadToDeg;
}

std::string fit_error(const std::vector<AccelPose>& poses) {
    try {
        (void)fit_six_position(poses);
    } catch (const FitError& e) {
        return e.what();
    }
    ADD_FAILURE() << "expected a FitError";
    return {};
}

// ---- alignment ----

// World x north, y west, z up; a field of 50 uT dipping `inclination_deg`.
Eigen::Vector3d world_field(double inclination_deg) {
    return {50.0 * std::cos(inclination_deg * kDegToRad), 0.0, -50.0 * std::sin(inclination_deg * kDegToRad)};
}

struct AlignmentPoses {
    std::vector<Eigen::Vector3d> field, force;
};

// Body (= magnetometer) orientations given as body-to-world rotations; the accelerometer's
// frame is turned against the magnetometer's by accel_to_mag.
AlignmentPoses observe(const std::vector<Eigen::Matrix3d>& orientations, const Eigen::Matrix3d& accel_to_mag,
                       double inclination_deg, std::mt19937_64* rng = nullptr, double noise = 0.0) {
    AlignmentPoses poses;
    std::normal_distribution<double> normal(0.0, 1.0);
    for (const auto& q : orientations) {
        Eigen::Vector3d field = q.transpose() * world_field(inclination_deg);
        Eigen::Vector3d force = accel_to_mag.transpose() * (q.transpose() * Eigen::Vector3d::UnitZ());
        if (rng) {
            field += 50.0 * noise * Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng));
            force += noise * Eigen::Vector3d(normal(*rng), normal(*rng), normal(*rng));
        }
        poses.field.push_back(field);
        poses.force.push_back(force);
    }
    return poses;
}

// A rotation taking body axis `up` to world up (body to world), the least turn that does; upside
// down (-z up), where every half turn about a level axis is one, the turn about x (x stays north).
Eigen::Matrix3d face_up(const Eigen::Vector3d& up) {
    if (up.normalized().z() == -1.0) return Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    return rotation_between(up, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// The body with `up` (a body direction) pointing up and `west` (across it) pointing west.
Eigen::Matrix3d pose_with(const Eigen::Vector3d& up, const Eigen::Vector3d& west) {
    Eigen::Matrix3d body, world;
    body << up, west, up.cross(west);
    world << Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX();
    return world * body.transpose();
}

// Exactly one pose a face, put down so that the world's west falls on a different body
// direction each time (+y, -z, +z, -x, +x, -y): a turn about any body direction changes some
// dip (see RefusesSixFacesThatLeaveATurnFree for six poses that do not). So symmetric, they
// can also fit a second mount exactly (MinimalPosesFitOneMountOrAreRefused); `jitter_deg`
// turns each by up to that much about the vertical (and tips it by a fifth of it).
std::vector<Eigen::Matrix3d> six_spread_poses(double jitter_deg, std::mt19937_64& rng) {
    const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(), z = Eigen::Vector3d::UnitZ();
    std::vector<Eigen::Matrix3d> poses{pose_with(x, y),   pose_with(-x, -z), pose_with(y, z),
                                       pose_with(-y, -x), pose_with(z, x),   pose_with(-z, -y)};
    for (auto& q : poses)
        q = rotation_deg(z, uniform(rng, -jitter_deg, jitter_deg)) * q *
            rotation_deg(random_unit(rng), uniform(rng, 0.0, jitter_deg / 5.0));
    return poses;
}

// The six faces up in turn, each at `headings` headings from a random start, on surfaces
// tilted a little.
std::vector<Eigen::Matrix3d> face_orientations(int headings, std::mt19937_64& rng) {
    std::vector<Eigen::Matrix3d> list;
    for (const auto& up : six_ups()) {
        const Eigen::Matrix3d base = face_up(up);
        const double start = uniform(rng, 0.0, 360.0);
        for (int h = 0; h < headings; ++h) {
            const Eigen::Matrix3d turn =
                rotation_deg(Eigen::Vector3d::UnitZ(), start + 360.0 * h / headings + uniform(rng, -5.0, 5.0));
            const Eigen::Matrix3d tilt = rotation_deg(random_unit(rng), uniform(rng, 0.0, 1.0));
            list.push_back(tilt * turn * base);
        }
    }
    return list;
}

std::vector<Eigen::Matrix3d> random_orientations(int count, std::mt19937_64& rng) {
    std::vector<Eigen::Matrix3d> list;
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int i = 0; i < count; ++i)
        list.push_back(
            Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized().toRotationMatrix());
    return list;
}

double angle_between_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
    return Eigen::AngleAxisd(a.transpose() * b).angle() * kRadToDeg;
}

std::string alignment_error(const AlignmentPoses& poses) {
    try {
        (void)fit_alignment(poses.field, poses.force);
    } catch (const FitError& e) {
        return e.what();
    }
    ADD_FAILURE() << "expected a FitError";
    return {};
}

}  // namespace accel_test
}  // namespace

using namespace accel_test;

TEST(AccelCalibration, AppliesMatrixTimesRawMinusOffset) {
    AccelCalibration cal;
    EXPECT_TRUE(cal.is_identity());
    EXPECT_EQ(apply_accel_calibration(cal, {0.1, -0.2, 0.98}), Eigen::Vector3d(0.1, -0.2, 0.98));
    cal.offset_g = {0.01, 0.0, -0.05};
    EXPECT_FALSE(cal.is_identity());
    cal.matrix << 1.02, 0.01, 0.0, 0.0, 0.97, 0.0, 0.0, 0.0, 1.0;
    const Eigen::Vector3d raw(0.3, 0.4, 0.9);
    EXPECT_LT((apply_accel_calibration(cal, raw) - cal.matrix * (raw - cal.offset_g)).norm(), 1e-15);
    AccelCalibration scaled;
    scaled.matrix(2, 2) = 1.001;
    EXPECT_FALSE(scaled.is_identity());
}

TEST(AccelCalibration, SixPositionRecoversAKnownSensorWithoutNoise) {
    std::mt19937_64 rng(21);
    for (int trial = 0; trial < 50; ++trial) {
        const TrueAccel accel = random_accel(rng);
        const AccelFit fit = fit_six_position(six_poses(accel));
        EXPECT_LT((fit.calibration.matrix - accel.s.inverse()).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT((fit.calibration.offset_g - accel.o).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT(fit.rms_residual_g, 1e-12);
        EXPECT_LT(fit.calibration.expected_tilt_error_deg, 1e-9);
        EXPECT_FALSE(fit.calibration.model.has_value());
        for (int i = 0; i < 20; ++i) EXPECT_LT(tilt_error_deg(fit.calibration, accel, random_unit(rng)), 1e-7);
    }
}

TEST(AccelCalibration, SixPositionUsesRepeatedFacesAndUpsOffTheAxes) {
    // Ups within a few degrees of the axes, each face recorded two or three times, in any order.
    std::mt19937_64 rng(22);
    const TrueAccel accel = random_accel(rng);
    std::vector<AccelPose> poses;
    for (int repeat = 0; repeat < 3; ++repeat)
        for (const auto& axis : six_ups()) {
            if (repeat == 2 && axis.x() != 0.0) continue;
            const Eigen::Vector3d up = rotation_deg(random_unit(rng), uniform(rng, 0.0, 10.0)) * axis;
            poses.push_back({up, accel.raw(up)});
        }
    std::shuffle(poses.begin(), poses.end(), rng);
    const AccelFit fit = fit_six_position(poses);
    EXPECT_LT((fit.calibration.matrix - accel.s.inverse()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((fit.calibration.offset_g - accel.o).cwiseAbs().maxCoeff(), 1e-9);
    // An up given longer than 1 is only its direction.
    poses[0].up_body *= 3.0;
    EXPECT_LT((fit_six_position(poses).calibration.offset_g - accel.o).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(AccelCalibration, SixPositionWithNoiseIsWithinTheNoiseAndEstimatesIt) {
    // Each pose a mean of 100 readings of 3.3 mg noise (0.33 mg); the expected tilt error the
    // fit reports should match the true one over a population (RMS against RMS).
    std::mt19937_64 rng(23);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double sigma = 0.0033 / std::sqrt(100.0);
    double true_sq = 0.0, expected_sq = 0.0;
    int true_n = 0;
    const int trials = 400;
    for (int trial = 0; trial < trials; ++trial) {
        const TrueAccel accel = random_accel(rng);
        std::vector<AccelPose> poses = six_poses(accel);
        for (auto& pose : poses) pose.mean_raw_g += sigma * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
        const AccelFit fit = fit_six_position(poses);
        EXPECT_LT((fit.calibration.offset_g - accel.o).norm(), 6.0 * sigma);
        EXPECT_LT((fit.calibration.matrix * accel.s - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 8.0 * sigma);
        EXPECT_GT(fit.rms_residual_g, 0.0);
        EXPECT_LT(fit.rms_residual_g, 4.0 * sigma);
        expected_sq += fit.calibration.expected_tilt_error_deg * fit.calibration.expected_tilt_error_deg;
        for (int i = 0; i < 20; ++i) {
            const double e = tilt_error_deg(fit.calibration, accel, random_unit(rng));
            true_sq += e * e;
            ++true_n;
        }
    }
    const double true_rms = std::sqrt(true_sq / true_n), expected_rms = std::sqrt(expected_sq / trials);
    // sqrt(4/3) sigma in radians for one pose a face.
    EXPECT_NEAR(true_rms, std::sqrt(4.0 / 3.0) * sigma * kRadToDeg, 0.1 * true_rms);
    EXPECT_NEAR(expected_rms, true_rms, 0.1 * true_rms);
}

TEST(AccelCalibration, SixPositionRefusesAMissingFaceNamingIt) {
    std::mt19937_64 rng(24);
    const TrueAccel accel = random_accel(rng);
    std::vector<AccelPose> poses = six_poses(accel);
    poses.erase(poses.begin() + 3);  // -y
    const std::string one = fit_error(poses);
    EXPECT_NE(one.find("no pose with -y up"), std::string::npos) << one;
    poses.erase(poses.begin());  // +x
    poses.pop_back();            // -z
    const std::string three = fit_error(poses);
    EXPECT_NE(three.find("no pose with any of +x, -y, -z up"), std::string::npos) << three;
    // Repeating one face does not stand in for another.
    poses = six_poses(accel);
    poses[1] = poses[0];
    const std::string repeated = fit_error(poses);
    EXPECT_NE(repeated.find("no pose with -x up"), std::string::npos) << repeated;
    EXPECT_NE(fit_error({}).find("no pose with any of +x, -x, +y, -y, +z, -z up"), std::string::npos);
}

TEST(AccelCalibration, SixPositionRefusesAMeanFarFromOneG) {
    std::mt19937_64 rng(25);
    const TrueAccel accel = random_accel(rng);
    for (double g : {1.4, 0.6, 0.0}) {
        std::vector<AccelPose> poses = six_poses(accel);
        poses[4].mean_raw_g = poses[4].mean_raw_g.normalized() * g;
        const std::string message = fit_error(poses);
        EXPECT_NE(message.find("pose 5 (+z up)"), std::string::npos) << message;
        EXPECT_NE(message.find("the body moved, or this is not an accelerometer in g"), std::string::npos) << message;
    }
    std::vector<AccelPose> poses = six_poses(accel);
    poses[2].mean_raw_g.x() = std::nan("");
    EXPECT_NE(fit_error(poses).find("not a number"), std::string::npos);
    // Counts, not g: every pose thousands of times too long.
    poses = six_poses(accel);
    for (auto& pose : poses) pose.mean_raw_g *= 16384.0;
    EXPECT_NE(fit_error(poses).find("not an accelerometer in g"), std::string::npos);
}

TEST(AccelCalibration, SixPositionRefusesAnUpFarFromEveryAxis) {
    std::mt19937_64 rng(26);
    std::vector<AccelPose> poses = six_poses(random_accel(rng));
    poses[0].up_body = Eigen::Vector3d(1.0, 1.0, 0.0);
    const std::string message = fit_error(poses);
    EXPECT_NE(message.find("pose 1"), std::string::npos) << message;
    EXPECT_NE(message.find("45 degrees from the nearest body axis"), std::string::npos) << message;
    poses[0].up_body = Eigen::Vector3d::Zero();
    EXPECT_NE(fit_error(poses).find("is not a direction"), std::string::npos);
    // The direction as the message prints it: three decimals, a member under half a unit of the
    // last one written 0.000 (never -0.000), one of exactly half a unit rounded as printf does.
    poses[0].up_body = Eigen::Vector3d(std::nan(""), -5e-4, -4.9e-4);
    EXPECT_NE(fit_error(poses).find("its up direction (nan, -0.001, 0.000) is not a direction"), std::string::npos)
        << fit_error(poses);
}

TEST(AccelCalibration, SixPositionRefusesFacesNamedForEachOther) {
    std::mt19937_64 rng(27);
    const TrueAccel accel = random_accel(rng);
    // +x and -x swapped: a consistent but mirrored fit.
    std::vector<AccelPose> poses = six_poses(accel);
    std::swap(poses[0].mean_raw_g, poses[1].mean_raw_g);
    EXPECT_NE(fit_error(poses).find("mirror image"), std::string::npos);
    // +x and +y swapped: mirrored too.
    poses = six_poses(accel);
    std::swap(poses[0].mean_raw_g, poses[2].mean_raw_g);
    EXPECT_NE(fit_error(poses).find("mirror image"), std::string::npos);
    // One face read twice under two names, the second really +y up: no single calibration fits.
    poses = six_poses(accel);
    poses.push_back({Eigen::Vector3d::UnitX(), accel.raw(Eigen::Vector3d::UnitY())});
    const std::string message = fit_error(poses);
    EXPECT_NE(message.find("do not fit one calibration"), std::string::npos) << message;
    EXPECT_NE(message.find("named +x up"), std::string::npos) << message;
    // The pose named is the one furthest off, not the first: with +x read right twice (poses 1
    // and 7), the wrong eighth is off by two thirds of its error and the others by a third.
    poses = six_poses(accel);
    poses.push_back({Eigen::Vector3d::UnitX(), accel.raw(Eigen::Vector3d::UnitX())});
    poses.push_back({Eigen::Vector3d::UnitX(), accel.raw(Eigen::Vector3d::UnitY())});
    const std::string eighth = fit_error(poses);
    EXPECT_NE(eighth.find("pose 8, named +x up"), std::string::npos) << eighth;
    // Nor the last: the same two read the other way round, the wrong one seventh.
    std::swap(poses[6], poses[7]);
    const std::string seventh = fit_error(poses);
    EXPECT_NE(seventh.find("pose 7, named +x up"), std::string::npos) << seventh;
}

TEST(AccelPosesOf, OnePosePerFaceWithReadingsInFaceOrderTheirMeanAndTheFacesAxisUp) {
    const auto sample = [](std::optional<Face> face, std::optional<Eigen::Vector3d> accel_g) {
        return Sample{Eigen::Vector3d(1, 2, 3), face, std::nullopt, accel_g};
    };
    const Samples samples{
        sample(Face::PlusZ, Eigen::Vector3d(0.02, 0.0, 0.98)),
        sample(Face::MinusY, Eigen::Vector3d(0.0, -1.0, 0.0)),
        sample(Face::PlusZ, Eigen::Vector3d(0.0, 0.04, 1.04)),
        sample(Face::PlusZ, std::nullopt),                                   // no reading: not in the mean
        sample(std::nullopt, Eigen::Vector3d(0.7, 0.7, 0.0)),                // free rotation: no face
        sample(Face::PlusX, std::nullopt),                                   // a face with no reading at all
        sample(Face::PlusZ, Eigen::Vector3d(std::nan(""), 0.0, 1.0)),        // not a reading
    };
    const std::vector<AccelPose> poses = accel_poses_of(samples);
    ASSERT_EQ(poses.size(), 2u);
    EXPECT_EQ(poses[0].up_body, Eigen::Vector3d(0, -1, 0));
    EXPECT_EQ(poses[0].mean_raw_g, Eigen::Vector3d(0.0, -1.0, 0.0));
    EXPECT_EQ(poses[1].up_body, Eigen::Vector3d(0, 0, 1));
    EXPECT_NEAR((poses[1].mean_raw_g - Eigen::Vector3d(0.01, 0.02, 1.01)).norm(), 0.0, 1e-15);
    EXPECT_TRUE(accel_poses_of(Samples{sample(Face::PlusZ, std::nullopt)}).empty());
}

TEST(AccelPosesOf, SixFacesOfSamplesRecoverAKnownSensor) {
    // Each face's readings scattered about the truth (the mean is the truth): what fit and
    // calibrate hand to fit_six_position.
    std::mt19937_64 rng(22);
    const TrueAccel accel = random_accel(rng);
    Samples samples;
    for (Face face : kAllFaces) {
        Eigen::Vector3d up = Eigen::Vector3d::Zero();
        up[face_axis(face)] = face_sign(face);
        const Eigen::Vector3d scatter(0.003, -0.002, 0.001);
        for (double sign : {1.0, -1.0}) {
            // Member by member: g++ 12 sees the braced Sample's empty optionals as uninitialised.
            Sample sample;
            sample.raw = Eigen::Vector3d::Zero();
            sample.face = face;
            sample.accel_g = accel.raw(up) + sign * scatter;
            samples.push_back(sample);
        }
    }
    const AccelFit fit = fit_six_position(accel_poses_of(samples));
    EXPECT_LT((fit.calibration.matrix - accel.s.inverse()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((fit.calibration.offset_g - accel.o).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Alignment, RecoversASmallMisalignmentExactly) {
    std::mt19937_64 rng(31);
    for (double inclination : {10.0, 45.0, 65.0, 72.0, -60.0}) {
        for (int trial = 0; trial < 5; ++trial) {
            const Eigen::Matrix3d truth = rotation_deg(random_unit(rng), uniform(rng, 1.0, 2.0));
            // Exactly six poses, then the faces at many headings, then random orientations.
            for (int variant = 0; variant < 3; ++variant) {
                const std::vector<Eigen::Matrix3d> orientations = variant == 0   ? six_spread_poses(20.0, rng)
                                                                  : variant == 1 ? face_orientations(12, rng)
                                                                                 : random_orientations(30, rng);
                const AlignmentPoses poses = observe(orientations, truth, inclination);
                const AlignmentFit fit = fit_alignment(poses.field, poses.force);
                EXPECT_LT(angle_between_deg(fit.accel_to_mag, truth), 1e-7) << inclination << " variant " << variant;
                EXPECT_NEAR(fit.inclination_deg, inclination, 1e-7);
                EXPECT_LT(fit.inclination_scatter_deg, 1e-7);
                EXPECT_NEAR(fit.angle_from_identity_deg, Eigen::AngleAxisd(truth).angle() * kRadToDeg, 1e-7);
                EXPECT_EQ(fit.mount_in_words, "");
                EXPECT_NEAR(fit.accel_to_mag.determinant(), 1.0, 1e-12);
            }
        }
    }
}

TEST(Alignment, RecoversAMisalignmentWithinTheNoise) {
    std::mt19937_64 rng(32);
    for (int trial = 0; trial < 10; ++trial) {
        const Eigen::Matrix3d truth = rotation_deg(random_unit(rng), uniform(rng, 1.0, 2.0));
        // 0.2 % noise on each axis of both: about 0.1 degrees a reading.
        const AlignmentPoses poses = observe(face_orientations(36, rng), truth, 65.0, &rng, 0.002);
        const AlignmentFit fit = fit_alignment(poses.field, poses.force);
        EXPECT_LT(angle_between_deg(fit.accel_to_mag, truth), 0.15);
        EXPECT_NEAR(fit.inclination_deg, 65.0, 0.04);
        EXPECT_GT(fit.inclination_scatter_deg, 0.05);
        EXPECT_LT(fit.inclination_scatter_deg, 0.3);
    }
}

TEST(Alignment, RecoversWholeQuarterMountsAndNamesThem) {
    std::mt19937_64 rng(33);
    const struct {
        Eigen::Matrix3d mount;
        const char* words;
    } cases[] = {
        {rotation_deg(Eigen::Vector3d::UnitZ(), 90.0),
         "rotated 90 degrees about z (the accelerometer's x, y, z along the "
         "magnetometer's y, -x, z)"},
        {rotation_deg(Eigen::Vector3d::UnitZ(), -90.0), "rotated -90 degrees about z"},
        {rotation_deg(Eigen::Vector3d::UnitZ(), 180.0), "rotated 180 degrees about z"},
        {rotation_deg(Eigen::Vector3d::UnitX(), 180.0),
         "turned over (180 degrees) about x (the accelerometer's x, y, z "
         "along the magnetometer's x, -y, -z)"},
        {rotation_deg(Eigen::Vector3d::UnitY(), 180.0), "turned over (180 degrees) about y"},
        {rotation_deg(Eigen::Vector3d::UnitY(), 90.0), "rotated 90 degrees about y"},
        {rotation_deg(Eigen::Vector3d::UnitX(), -90.0), "rotated -90 degrees about x"},
        {rotation_deg(Eigen::Vector3d::UnitX(), 90.0), "rotated 90 degrees about x"},
        {rotation_deg(Eigen::Vector3d(1.0, 1.0, 0.0), 180.0), "turned over (180 degrees) about the x+y diagonal"},
        // About a diagonal whose x is negative: written with x positive, the angle turned.
        {rotation_deg(Eigen::Vector3d(-1.0, 1.0, 1.0), 120.0), "rotated -120 degrees about the x-y-z diagonal"},
        {rotation_deg(Eigen::Vector3d(1.0, 1.0, 1.0), 120.0),
         "rotated 120 degrees about the x+y+z diagonal (the "
         "accelerometer's x, y, z along the magnetometer's y, z, x)"},
    };
    for (const auto& c : cases) {
        const Eigen::Matrix3d truth = c.mount * rotation_deg(random_unit(rng), uniform(rng, 1.0, 2.0));
        const AlignmentPoses poses = observe(face_orientations(8, rng), truth, 65.0);
        const AlignmentFit fit = fit_alignment(poses.field, poses.force);
        EXPECT_LT(angle_between_deg(fit.accel_to_mag, truth), 1e-7) << c.words;
        EXPECT_EQ(fit.mount_in_words.rfind(c.words, 0), 0u) << fit.mount_in_words << " / " << c.words;
        EXPECT_EQ(fit.mount_in_words.find("not a whole-quarter"), std::string::npos) << fit.mount_in_words;
    }
}

TEST(Alignment, AllTwentyFourQuarterMountsAreTold) {
    // Every signed permutation with det +1, recovered and named, each name its own.
    std::mt19937_64 rng(34);
    std::vector<std::string> names;
    std::array<int, 3> perm{0, 1, 2};
    do {
        for (int signs = 0; signs < 8; ++signs) {
            Eigen::Matrix3d p = Eigen::Matrix3d::Zero();
            for (int c = 0; c < 3; ++c) p(perm[static_cast<std::size_t>(c)], c) = (signs >> c) & 1 ? -1.0 : 1.0;
            if (p.determinant() < 0.0) continue;
            const AlignmentPoses poses = observe(random_orientations(24, rng), p, 50.0);
            const AlignmentFit fit = fit_alignment(poses.field, poses.force);
            EXPECT_LT(angle_between_deg(fit.accel_to_mag, p), 1e-7);
            names.push_back(fit.mount_in_words);
        }
    } while (std::next_permutation(perm.begin(), perm.end()));
    ASSERT_EQ(names.size(), 24u);
    std::sort(names.begin(), names.end());
    EXPECT_EQ(std::unique(names.begin(), names.end()), names.end());
    EXPECT_EQ(names.front(), "");  // the identity
}

TEST(Alignment, NamesAMountThatIsNoWholeQuarter) {
    std::mt19937_64 rng(35);
    const Eigen::Matrix3d truth = rotation_deg(Eigen::Vector3d::UnitZ(), 20.0);
    AlignmentPoses poses = observe(face_orientations(6, rng), truth, 60.0);
    AlignmentFit fit = fit_alignment(poses.field, poses.force);
    EXPECT_LT(angle_between_deg(fit.accel_to_mag, truth), 1e-7);
    EXPECT_EQ(fit.mount_in_words, "turned 20.0 degrees from parallel axes (not a whole-quarter mount)");
    const Eigen::Matrix3d beyond =
        rotation_deg(Eigen::Vector3d::UnitX(), 180.0) * rotation_deg(Eigen::Vector3d::UnitX(), 10.0);
    poses = observe(face_orientations(6, rng), beyond, 60.0);
    fit = fit_alignment(poses.field, poses.force);
    EXPECT_LT(angle_between_deg(fit.accel_to_mag, beyond), 1e-7);
    EXPECT_EQ(fit.mount_in_words.rfind("turned over (180 degrees) about x", 0), 0u) << fit.mount_in_words;
    EXPECT_NE(fit.mount_in_words.find("then 10.0 degrees more (not a whole-quarter mount)"), std::string::npos)
        << fit.mount_in_words;
}

// The dips alone determine the rotation when gravity points along many body directions, but
// not when every pose has the same face up: a turn of the accelerometer about that face's
// axis moves no gravity direction off the vertical, so no dip changes.
TEST(Alignment, DipsDetermineTheRotationOnlyWithGravityInManyDirections) {
    std::mt19937_64 rng(36);
    const Eigen::Matrix3d truth = rotation_deg(random_unit(rng), 1.5);
    const auto dips_move = [&](const AlignmentPoses& poses, const Eigen::Matrix3d& turn) {
        double worst = 0.0;
        for (std::size_t i = 0; i < poses.field.size(); ++i) {
            const Eigen::Vector3d m = poses.field[i].normalized(), f = poses.force[i].normalized();
            worst = std::max(worst, std::abs((turn * truth * f).dot(m) - (truth * f).dot(m)));
        }
        return worst;
    };
    // One face up at 36 headings: a 10-degree turn about the vertical (body z) changes no dip.
    std::vector<Eigen::Matrix3d> one_face;
    for (int h = 0; h < 36; ++h) one_face.push_back(rotation_deg(Eigen::Vector3d::UnitZ(), 10.0 * h));
    const AlignmentPoses level = observe(one_face, truth, 65.0);
    EXPECT_LT(dips_move(level, rotation_deg(Eigen::Vector3d::UnitZ(), 10.0)), 1e-12);
    EXPECT_NE(alignment_error(level).find("the poses are all about one axis; tip the body onto other sides"),
              std::string::npos);
    // The six faces: every small turn of the accelerometer changes some dip.
    const AlignmentPoses faces = observe(face_orientations(6, rng), truth, 65.0);
    for (int i = 0; i < 50; ++i) EXPECT_GT(dips_move(faces, rotation_deg(random_unit(rng), 0.5)), 1e-4);
    EXPECT_LT(angle_between_deg(fit_alignment(faces.field, faces.force).accel_to_mag, truth), 1e-7);
}

// Gravity along six directions is not enough by itself: the dips pin a turn about body
// direction w only if the world's west, seen in the body, moves along w from pose to pose
// (a small turn about w changes a dip by H (w . west)). One pose a face, each put down by the
// least turn from level (x to north, or up), keeps west in the body's y-z plane every time:
// a turn about body x then changes no dip to first order, and the fit says so.
TEST(Alignment, RefusesSixFacesThatLeaveATurnFree) {
    std::vector<Eigen::Matrix3d> orientations;
    for (const auto& up : six_ups()) orientations.push_back(face_up(up));
    for (const auto& q : orientations) EXPECT_NEAR((q.transpose() * Eigen::Vector3d::UnitY()).x(), 0.0, 1e-12);
    const std::string message =
        alignment_error(observe(orientations, rotation_deg(Eigen::Vector3d(1, 2, 3), 1.5), 65.0));
    EXPECT_NE(message.find("the poses leave a turn about the magnetometer's direction (1.000, 0.000, 0.000) free"),
              std::string::npos)
        << message;
}

// A turn that changes every dip by the same amount is as free as one that changes none: the
// common dip the fit solves for takes it up. Body x kept at 60 degrees from the world's west in
// every pose (the body turned about west, and about its own x, between poses) gives every cross
// product the same x part, cos I / 2, and no spread along x: refused, as when that part is 0.
TEST(Alignment, RefusesATurnThatChangesEveryDipAlike) {
    const Eigen::Vector3d w0(std::sqrt(0.75) * std::cos(0.5), 0.5, std::sqrt(0.75) * std::sin(0.5));
    const Eigen::Matrix3d x_to_w0 = rotation_between(Eigen::Vector3d::UnitX(), w0).toRotationMatrix();
    std::vector<Eigen::Matrix3d> orientations;
    for (int about_west = 0; about_west < 6; ++about_west)
        for (const double about_x : {0.0, 90.0})
            orientations.push_back(rotation_deg(Eigen::Vector3d::UnitY(), 60.0 * about_west) * x_to_w0 *
                                   rotation_deg(Eigen::Vector3d::UnitX(), about_x + 20.0 * about_west));
    for (const auto& q : orientations) EXPECT_NEAR((q * Eigen::Vector3d::UnitX()).y(), 0.5, 1e-12);
    const std::string message =
        alignment_error(observe(orientations, rotation_deg(Eigen::Vector3d(1, 2, 3), 1.5), 65.0));
    EXPECT_NE(message.find("the poses leave a turn about the magnetometer's direction"), std::string::npos) << message;
}

// The limit is on the RMS of the cross products about their mean (u x m, how a small turn moves
// each dip) along their least-visited direction: the six faces above, the four with body x
// level turned 4.5 or 12 degrees about the vertical (alternately left and right), give the turn
// about x a spread of 0.01-0.016 or over 0.03, under and over the 0.02 needed. (Their sum, not
// their mean square, would be sqrt(6) times as large: over the limit for both.)
TEST(Alignment, ATurnIsFreeWhileItsDipSpreadIsUnderTheLimit) {
    const Eigen::Matrix3d truth = rotation_deg(Eigen::Vector3d(1, 2, 3), 1.5);
    const auto poses_turned = [&](double a_deg) {
        std::vector<Eigen::Matrix3d> orientations;
        double sign = 1.0;
        for (const auto& up : six_ups()) {
            const bool x_level = up.x() == 0.0;
            orientations.push_back(rotation_deg(Eigen::Vector3d::UnitZ(), x_level ? sign * a_deg : 0.0) * face_up(up));
            if (x_level) sign = -sign;
        }
        return observe(orientations, truth, 65.0);
    };
    const auto least_spread = [&](const AlignmentPoses& poses) {
        const auto n = static_cast<double>(poses.field.size());
        std::vector<Eigen::Vector3d> crosses;
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::size_t i = 0; i < poses.field.size(); ++i) {
            crosses.push_back((truth * poses.force[i].normalized()).cross(poses.field[i].normalized()));
            mean += crosses.back() / n;
        }
        Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
        for (const auto& c : crosses) scatter += (c - mean) * (c - mean).transpose() / n;
        return std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues()[0]);
    };
    const AlignmentPoses under = poses_turned(4.5), over = poses_turned(12.0);
    ASSERT_GT(least_spread(under), 0.01);
    ASSERT_LT(least_spread(under), 0.016);
    ASSERT_GT(least_spread(over), 0.03);
    EXPECT_NE(alignment_error(under).find("the poses leave a turn about the magnetometer's direction"), std::string::npos)
        << least_spread(under);
    EXPECT_LT(angle_between_deg(fit_alignment(over.field, over.force).accel_to_mag, truth), 1e-7) << least_spread(over);
}

// Six exactly symmetric poses fit, for some mounts, a second mount half a turn away as well as
// the true one: the fit then refuses rather than pick one.
TEST(Alignment, MinimalPosesFitOneMountOrAreRefused) {
    std::mt19937_64 rng(39);
    int refused = 0;
    for (int trial = 0; trial < 40; ++trial) {
        const Eigen::Matrix3d truth = rotation_deg(random_unit(rng), uniform(rng, 1.0, 2.0));
        const AlignmentPoses poses = observe(six_spread_poses(0.0, rng), truth, 65.0);
        try {
            const AlignmentFit fit = fit_alignment(poses.field, poses.force);
            EXPECT_LT(angle_between_deg(fit.accel_to_mag, truth), 1e-7);
            EXPECT_NEAR(fit.inclination_deg, 65.0, 1e-7);
        } catch (const FitError& e) {
            ++refused;
            EXPECT_NE(std::string(e.what()).find("the poses fit two mounts alike, 180 degrees apart"),
                      std::string::npos)
                << e.what();
        }
    }
    EXPECT_GT(refused, 0);
}

TEST(Alignment, RefusesPosesAboutOneAxisOnly) {
    // The body rolled about its x axis only (x kept level, pointing north): gravity in the
    // body's y-z plane.
    std::mt19937_64 rng(37);
    std::vector<Eigen::Matrix3d> rolled;
    for (int i = 0; i < 24; ++i) rolled.push_back(rotation_deg(Eigen::Vector3d::UnitX(), 15.0 * i));
    const std::string message = alignment_error(observe(rolled, rotation_deg(random_unit(rng), 1.0), 65.0));
    EXPECT_NE(message.find("the poses are all about one axis; tip the body onto other sides"), std::string::npos)
        << message;
}

// The limit is on the RMS of the gravity directions' components along their least-visited
// axis: 24 poses rolled 15 degrees apart about body x, each tipped a degrees out of the y-z plane
// (alternately to +x and -x, so the cross terms cancel), have exactly sin a of RMS there; the
// message gives it as a, and the limit is asin 0.15 = 8.6 degrees. (Their sum of squares, not
// its mean, would be sqrt(24) times as large: over the limit at every tip.)
TEST(Alignment, PosesAreAboutOneAxisWhileTheirTipOutOfItsPlaneIsUnderTheLimit) {
    const auto tipped = [](double a_deg) {
        std::vector<Eigen::Matrix3d> orientations;
        const double a = a_deg * kDegToRad;
        for (int i = 0; i < 24; ++i) {
            const double roll = 15.0 * i * kDegToRad, side = i % 2 == 0 ? 1.0 : -1.0;
            const Eigen::Vector3d up(side * std::sin(a), std::cos(a) * std::cos(roll), std::cos(a) * std::sin(roll));
            orientations.push_back(face_up(up));
        }
        return observe(orientations, Eigen::Matrix3d::Identity(), 65.0);
    };
    const std::string four = alignment_error(tipped(4.0));
    EXPECT_NE(four.find("the poses are all about one axis; tip the body onto other sides (their gravity directions "
                        "leave one plane by 4.0 degrees RMS, at least 8.6 needed)"),
              std::string::npos)
        << four;
    EXPECT_NE(alignment_error(tipped(8.0)).find("leave one plane by 8.0 degrees RMS"), std::string::npos);
    // 9 degrees is past the limit: whatever else the fit finds, not that.
    try {
        (void)fit_alignment(tipped(9.0).field, tipped(9.0).force);
    } catch (const FitError& e) {
        EXPECT_EQ(std::string(e.what()).find("all about one axis"), std::string::npos) << e.what();
    }
}

TEST(Alignment, RefusesTooFewPosesAndUnusableReadings) {
    std::mt19937_64 rng(38);
    AlignmentPoses poses = observe(random_orientations(5, rng), Eigen::Matrix3d::Identity(), 65.0);
    EXPECT_NE(alignment_error(poses).find("5 poses are too few"), std::string::npos);
    poses = observe(random_orientations(8, rng), Eigen::Matrix3d::Identity(), 65.0);
    poses.force.pop_back();
    EXPECT_NE(alignment_error(poses).find("8 fields, 7 accelerometer readings"), std::string::npos);
    poses = observe(random_orientations(8, rng), Eigen::Matrix3d::Identity(), 65.0);
    poses.force[3] = Eigen::Vector3d::Zero();
    EXPECT_NE(alignment_error(poses).find("alignment pose 4: the specific force"), std::string::npos);
    poses.force[3] = Eigen::Vector3d::UnitZ();
    poses.field[2].y() = std::nan("");
    EXPECT_NE(alignment_error(poses).find("alignment pose 3: the field"), std::string::npos);
}

// The tolerance of a whole-quarter mount, 5 degrees, is itself "not a whole-quarter mount":
// a turn about z whose angle, as the words take it, is exactly 5.0 degrees is told.
TEST(AccelCalibration, AMountExactlyFiveDegreesOffIsNotAWholeQuarter) {
    const auto turn = [](double angle_rad) { return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix(); };
    // The angle in radians whose turn reads back as exactly 5.0 degrees on this machine's
    // rounding: among the few hundred doubles about 5 / kRadToDeg.
    double angle = 5.0 / kRadToDeg;
    for (int step = 0; step < 400; ++step, angle = std::nextafter(angle, 1.0))
        if (Eigen::AngleAxisd(turn(angle)).angle() * kRadToDeg == 5.0) break;
    if (Eigen::AngleAxisd(turn(angle)).angle() * kRadToDeg != 5.0) {
        angle = 5.0 / kRadToDeg;
        for (int step = 0; step < 400; ++step, angle = std::nextafter(angle, 0.0))
            if (Eigen::AngleAxisd(turn(angle)).angle() * kRadToDeg == 5.0) break;
    }
    ASSERT_EQ(Eigen::AngleAxisd(turn(angle)).angle() * kRadToDeg, 5.0) << "no turn reads exactly 5 degrees";
    EXPECT_EQ(accel_detail::rotation_in_words(turn(angle)), "turned 5.0 degrees from parallel axes (not a whole-quarter mount)");
}

// A mount exactly halfway between parallel axes and a quarter turn about z is as near to both:
// it is told from parallel axes, the first and plainest of the two.
TEST(AccelCalibration, AMountHalfwayBetweenTwoQuartersIsToldFromTheFirst) {
    const double half = std::sqrt(0.5);
    Eigen::Matrix3d halfway;
    halfway << half, -half, 0, half, half, 0, 0, 0, 1;
    EXPECT_EQ(accel_detail::rotation_in_words(halfway), "turned 45.0 degrees from parallel axes (not a whole-quarter mount)");
}

TEST(AccelCalibration, AMountTurnedAQuarterIsNamedAndParallelAxesAreNot) {
    // The accelerometer turned 90 degrees about z on the board: its x reads along the body's y.
    const Eigen::Matrix3d quarter = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    // A calibration's matrix is that rotation times a few percent of scale and cross-axis.
    Eigen::Matrix3d scale = Eigen::Matrix3d::Identity();
    scale(0, 0) = 1.03;
    scale(1, 0) = 0.02;
    const std::string turned = accel_mount_in_words(quarter * scale);
    EXPECT_NE(turned.find("rotated 90 degrees about z"), std::string::npos) << turned;
    const Eigen::Matrix3d over = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    EXPECT_NE(accel_mount_in_words(over).find("turned over (180 degrees) about x"), std::string::npos);
    const Eigen::Matrix3d small = Eigen::AngleAxisd(0.03, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
    EXPECT_EQ(accel_mount_in_words(small * scale), "") << "1.7 degrees is a misalignment, not a mount";
    // Every one of the 23 whole-quarter mounts is named, whatever rounding does to the
    // determinant of its nearest rotation (a hair under or over 1).
    for (const Eigen::Matrix3d& mount : accel_detail::quarter_rotations()) {
        if (mount.isIdentity()) continue;
        EXPECT_FALSE(accel_mount_in_words(mount * scale).empty()) << mount;
    }
}

// The mounts the alignment search starts from: each of the 24 axis-to-axis rotations once (a
// duplicate would take the place of another candidate among the few refined).
TEST(AccelMount, TheQuarterRotationsAreTheTwentyFourProperSignedPermutationsEachOnce) {
    const std::vector<Eigen::Matrix3d> quarters = accel_detail::quarter_rotations();
    ASSERT_EQ(quarters.size(), 24u);
    for (std::size_t i = 0; i < quarters.size(); ++i) {
        const Eigen::Matrix3d& q = quarters[i];
        EXPECT_TRUE((q * q.transpose()).isApprox(Eigen::Matrix3d::Identity())) << i;
        EXPECT_DOUBLE_EQ(q.determinant(), 1.0) << i;
        EXPECT_EQ(q.cwiseAbs().sum(), 3.0) << i << ": one +-1 in each row and column";
        for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(q.isApprox(quarters[j])) << i << " repeats " << j;
    }
}
