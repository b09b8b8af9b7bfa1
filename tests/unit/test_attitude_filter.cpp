// The attitude filter on synthetic IMU data: a known body -> world trajectory (NWU world,
// FLU body), and from it the gyroscope (the exact rotation between two samples, plus a bias),
// the accelerometer (R^T (up + the body's own acceleration in g)) and the field (R^T times
// the world's field). Each behaviour is run through both algorithms where both have it.
#include "magcald/core/attitude_filter.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/units.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

using namespace magcald;

namespace {
// Named apart from the other unit tests' helpers: the tests are compiled as unity units.
namespace attitude_test {

constexpr double kRateHz = 100.0;
constexpr double kDt = 1.0 / kRateHz;
constexpr double kInclinationDeg = 65.0;   // the target inclination

// Yaw clockwise from north (a negative turn about up), then nose up (a negative turn about
// body y, which points left), then right side down (a positive turn about body x): body ->
// world, as test_tilt.cpp builds it.
Eigen::Quaterniond pose(double yaw_deg, double pitch_deg = 0.0, double roll_deg = 0.0) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(-yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(-pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(roll_deg * kDegToRad, Eigen::Vector3d::UnitX()));
}

Eigen::Vector3d world_field(double inclination_deg = kInclinationDeg, double declination_deg = 0.0) {
    const double i = inclination_deg * kDegToRad, d = declination_deg * kDegToRad;
    // North, west, up: a field toward the north (turned east by d) dipping down by i, 50 uT.
    return 50.0 * Eigen::Vector3d(std::cos(i) * std::cos(d), -std::cos(i) * std::sin(d), -std::sin(i));
}

double true_heading(const Eigen::Quaterniond& body_to_world) {
    const Eigen::Vector3d x = body_to_world * Eigen::Vector3d::UnitX();
    const double heading = std::atan2(-x.y(), x.x()) * kRadToDeg;
    return heading < 0.0 ? heading + 360.0 : heading;
}

double angle_difference(double a, double b) { return std::remainder(a - b, 360.0); }

// The motion and the sensors that see it; sample k is at time k * kDt.
struct Scenario {
    std::function<Eigen::Quaterniond(double)> body_to_world = [](double) { return pose(0.0); };
    std::function<Eigen::Vector3d(double)> world_acceleration_g = [](double) { return Eigen::Vector3d::Zero(); };
    std::function<Eigen::Vector3d(double)> field_in_world = [](double) { return world_field(); };
    Eigen::Vector3d gyro_bias_dps = Eigen::Vector3d::Zero();
    int field_every = 1;   // a new field every n-th sample (the magnetometer slower than the FIFO)
    int field_from = 0;    // no field before this sample

    Eigen::Quaterniond truth(int k) const { return body_to_world(k * kDt); }

    ImuSample sample(int k) const {
        const Eigen::Quaterniond now = truth(k);
        const Eigen::Quaterniond before = truth(k - 1);
        const Eigen::AngleAxisd turn(before.conjugate() * now);   // the body's rotation over dt
        ImuSample s;
        s.gyro_dps = turn.axis() * turn.angle() * kRadToDeg / kDt + gyro_bias_dps;
        s.specific_force_g = now.conjugate() * (Eigen::Vector3d::UnitZ() + world_acceleration_g(k * kDt));
        if (k >= field_from && k % field_every == 0) s.field = now.conjugate() * field_in_world(k * kDt);
        return s;
    }
};

// Runs samples [first, last) and calls watch(k, filter) after each.
void run(AttitudeFilter& filter, const Scenario& scenario, int first, int last,
         const std::function<void(int, const AttitudeFilter&)>& watch = {},
         const std::function<bool(int)>& disturbed = {}) {
    for (int k = first; k < last; ++k) {
        filter.update(scenario.sample(k), kDt, disturbed && disturbed(k));
        if (watch) watch(k, filter);
    }
}

int samples(double seconds) { return static_cast<int>(std::lround(seconds * kRateHz)); }

AttitudeFilterSettings settings_for(AttitudeAlgorithm algorithm) {
    AttitudeFilterSettings settings;
    settings.algorithm = algorithm;
    settings.sample_rate_hz = kRateHz;
    return settings;
}

// Still for 2 s, then turning to starboard at 10 deg/s.
Scenario still_then_turning_after_2_s() {
    Scenario scenario;
    scenario.body_to_world = [](double t) { return pose(t < 2.0 ? 0.0 : 10.0 * (t - 2.0)); };
    return scenario;
}

AttitudeFilterSettings with_rate_of_turn_time_constant(AttitudeFilterSettings settings, double seconds) {
    settings.rate_of_turn_time_constant_s = seconds;
    return settings;
}

double attitude_error_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
    return a.angularDistance(b) * kRadToDeg;
}

}  // namespace attitude_test
}  // namespace

using namespace attitude_test;

class AttitudeFilterTest : public ::testing::TestWithParam<AttitudeAlgorithm> {
protected:
    AttitudeFilterSettings settings() const { return settings_for(GetParam()); }
};

INSTANTIATE_TEST_SUITE_P(Algorithms, AttitudeFilterTest,
                         ::testing::Values(AttitudeAlgorithm::Fusion, AttitudeAlgorithm::Mahony),
                         [](const auto& info) { return std::string(attitude_algorithm_word(info.param)); });

TEST(AttitudeFilterWords, EveryStateAndAlgorithmHasItsWord) {
    EXPECT_EQ(filter_state_word(FilterState::Initialising), "initialising");
    EXPECT_EQ(filter_state_word(FilterState::Running), "running");
    EXPECT_EQ(filter_state_word(FilterState::Accelerating), "accelerating");
    EXPECT_EQ(filter_state_word(FilterState::MagneticallyDisturbed), "magnetically-disturbed");
    EXPECT_EQ(attitude_algorithm_word(AttitudeAlgorithm::Fusion), "fusion");
    EXPECT_EQ(attitude_algorithm_word(AttitudeAlgorithm::Mahony), "mahony");
}

TEST(AttitudeFilterSettingsTest, FusionsRecommendedSettingsAreItsReadmes) {
    const AttitudeFilterSettings s = fusion_recommended_settings(200.0, 1000.0);
    EXPECT_EQ(s.algorithm, AttitudeAlgorithm::Fusion);
    EXPECT_EQ(s.sample_rate_hz, 200.0);
    EXPECT_EQ(s.gyro_range_dps, 1000.0);
    EXPECT_EQ(s.gain, 0.5);
    EXPECT_EQ(s.acceleration_rejection_deg, 10.0);
    EXPECT_EQ(s.magnetic_rejection_deg, 10.0);
    EXPECT_EQ(s.rejection_timeout_s, 5.0);
    EXPECT_TRUE(s.track_gyro_bias);
    EXPECT_EQ(s.bias_still_threshold_dps, 3.0);   // fusionBiasDefaultSettings
    EXPECT_EQ(s.bias_still_period_s, 3.0);
}

TEST(AttitudeFilterSettingsTest, AnOutOfRangeSettingIsAnErrorNamingIt) {
    AttitudeFilterSettings s;
    s.sample_rate_hz = 0.0;
    try {
        AttitudeFilter filter(s);
        FAIL() << "a zero sample rate was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("sample_rate_hz"), std::string::npos) << e.what();
    }
    s.sample_rate_hz = 0.5;  // any positive rate, under 1 Hz too
    EXPECT_NO_THROW(AttitudeFilter{s});
    s = AttitudeFilterSettings{};
    s.gain = -0.1;
    EXPECT_THROW(AttitudeFilter{s}, Error);
    s = AttitudeFilterSettings{};
    s.field_hold_s = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(AttitudeFilter{s}, Error);
    AttitudeFilter filter;
    EXPECT_THROW(filter.set_gyro_bias_dps({std::nan(""), 0.0, 0.0}), Error);
}

// Every setting that must not be negative is refused at -1 by its own name, here, not by a
// filter further in.
TEST(AttitudeFilterSettingsTest, EachNegativeSettingIsRefusedByName) {
    const std::array<std::pair<const char*, double AttitudeFilterSettings::*>, 15> settings{{
        {"gain", &AttitudeFilterSettings::gain},
        {"mahony_integral_gain", &AttitudeFilterSettings::mahony_integral_gain},
        {"gyro_range_dps", &AttitudeFilterSettings::gyro_range_dps},
        {"acceleration_rejection_deg", &AttitudeFilterSettings::acceleration_rejection_deg},
        {"magnetic_rejection_deg", &AttitudeFilterSettings::magnetic_rejection_deg},
        {"rejection_timeout_s", &AttitudeFilterSettings::rejection_timeout_s},
        {"bias_still_threshold_dps", &AttitudeFilterSettings::bias_still_threshold_dps},
        {"bias_still_period_s", &AttitudeFilterSettings::bias_still_period_s},
        {"rate_of_turn_time_constant_s", &AttitudeFilterSettings::rate_of_turn_time_constant_s},
        {"field_hold_s", &AttitudeFilterSettings::field_hold_s},
        {"rest_window_s", &AttitudeFilterSettings::rest_window_s},
        {"rest_gyro_spread_dps", &AttitudeFilterSettings::rest_gyro_spread_dps},
        {"rest_accel_spread_g", &AttitudeFilterSettings::rest_accel_spread_g},
        {"rest_field_turn_deg", &AttitudeFilterSettings::rest_field_turn_deg},
        {"rest_share", &AttitudeFilterSettings::rest_share},
    }};
    for (const auto& [name, member] : settings) {
        AttitudeFilterSettings s;
        s.*member = -1.0;
        EXPECT_THAT([&] { AttitudeFilter{s}; },
                    ::testing::ThrowsMessage<Error>(::testing::HasSubstr(fmt::format("attitude filter: {} is -1", name))))
            << name;
    }
}

// The rest detector's share moves the bias part of the way: in (0, 1], both ends checked.
TEST(AttitudeFilterSettingsTest, TheRestShareIsAboveZeroAndAtMostOne) {
    for (const double bad : {0.0, -0.25, 1.5}) {
        AttitudeFilterSettings s;
        s.rest_share = bad;
        EXPECT_THAT([&] { AttitudeFilter filter(s); },
                    ::testing::ThrowsMessage<Error>(::testing::HasSubstr("rest_share is " + fmt::format("{}", bad) +
                                                                         ", expected in (0, 1]")));
    }
    for (const double good : {1.0, 0.25, 1e-6}) {
        AttitudeFilterSettings s;
        s.rest_share = good;
        EXPECT_NO_THROW(AttitudeFilter{s}) << good;
    }
}

// The frame conventions, pose by pose, against tilt.hpp's own answer from the same readings.
TEST_P(AttitudeFilterTest, StaticPosesGiveTheTiltCompensatedHeadingPitchAndRoll) {
    struct Pose {
        double yaw, pitch, roll;
    };
    const Pose poses[] = {{0, 0, 0}, {90, 0, 0}, {200, 0, 0}, {315, 0, 0}, {30, 20, 0},
                          {30, -25, 0}, {120, 0, 30}, {250, 0, -35}, {75, 15, 25}, {340, -10, -20}};
    for (const Pose& p : poses) {
        SCOPED_TRACE(::testing::Message() << "yaw " << p.yaw << " pitch " << p.pitch << " roll " << p.roll);
        Scenario scenario;
        scenario.body_to_world = [p](double) { return pose(p.yaw, p.pitch, p.roll); };
        AttitudeFilter filter(settings());
        run(filter, scenario, 1, samples(6.0));
        const ImuSample reading = scenario.sample(1);
        const TiltHeading tilt_heading = tilt_compensated_heading(*reading.field, reading.specific_force_g);
        const Tilt tilt = *tilt_from_specific_force(reading.specific_force_g);
        ASSERT_TRUE(tilt_heading.heading_deg);
        EXPECT_NEAR(angle_difference(filter.heading_deg(), *tilt_heading.heading_deg), 0.0, 0.2);
        EXPECT_NEAR(angle_difference(filter.heading_deg(), p.yaw), 0.0, 0.2);
        EXPECT_NEAR(filter.pitch_deg(), tilt.pitch_deg, 0.1);
        EXPECT_NEAR(filter.roll_deg(), tilt.roll_deg, 0.1);
        EXPECT_LT(attitude_error_deg(filter.attitude(), scenario.truth(1)), 0.2);
        EXPECT_EQ(filter.state(), FilterState::Running);
        EXPECT_NEAR(filter.rate_of_turn_dps(), 0.0, 0.01);
    }
}

TEST_P(AttitudeFilterTest, TheSignsAreTheBodyFramesOfTiltHpp) {
    const auto settle = [this](const Eigen::Quaterniond& q) {
        Scenario scenario;
        scenario.body_to_world = [q](double) { return q; };
        AttitudeFilter filter(settings());
        run(filter, scenario, 1, samples(5.0));
        return filter;
    };
    // Level, x toward north: heading 0. x toward east (a clockwise quarter turn, a negative
    // turn about up): heading 90.
    EXPECT_NEAR(angle_difference(settle(Eigen::Quaterniond::Identity()).heading_deg(), 0.0), 0.0, 0.2);
    EXPECT_NEAR(settle(Eigen::Quaterniond(Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ()))).heading_deg(), 90.0,
                0.2);
    // Nose up: x tips toward up, a negative turn about y (left). Right side down: a positive
    // turn about x.
    EXPECT_GT(settle(Eigen::Quaterniond(Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()))).pitch_deg(), 17.0);
    EXPECT_GT(settle(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))).roll_deg(), 17.0);
}

TEST_P(AttitudeFilterTest, AConstantStarboardTurnIsAPositiveRateOfTurnAndARisingHeading) {
    Scenario scenario;
    scenario.body_to_world = [](double t) { return pose(10.0 * t, 0.0, 5.0); };   // 10 deg/s clockwise, heeled 5
    scenario.field_every = 4;   // a 25 Hz magnetometer beside the 100 Hz FIFO: the hold carries it
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(5.0));
    // Turning from the first sample, it never rested: the bias is not known, and the state says so.
    EXPECT_FALSE(filter.bias_known());
    EXPECT_EQ(filter.state(), FilterState::Initialising);
    filter.set_gyro_bias_dps(Eigen::Vector3d::Zero());  // calibrate's stored bias
    EXPECT_TRUE(filter.bias_known());
    double previous = filter.heading_deg();
    double worst_heading_error = 0.0, worst_rate_error = 0.0;
    run(filter, scenario, samples(5.0), samples(25.0), [&](int k, const AttitudeFilter& f) {
        EXPECT_GT(angle_difference(f.heading_deg(), previous), 0.0) << "sample " << k;
        previous = f.heading_deg();
        worst_heading_error = std::max(worst_heading_error, std::abs(angle_difference(f.heading_deg(), true_heading(scenario.truth(k)))));
        worst_rate_error = std::max(worst_rate_error, std::abs(f.rate_of_turn_dps() - 10.0));
    });
    EXPECT_LT(worst_heading_error, 0.5);
    EXPECT_LT(worst_rate_error, 0.05);
    EXPECT_EQ(filter.state(), FilterState::Running);
}

TEST_P(AttitudeFilterTest, AGyroBiasAtRestIsLearntAndTheHeadingThenHolds) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(40.0, 5.0, -8.0); };
    scenario.gyro_bias_dps = {0.5, -0.5, 0.5};
    const int end = samples(120.0);
    AttitudeFilter tracking(settings());
    double late_heading_error = 0.0;
    run(tracking, scenario, 1, end, [&](int k, const AttitudeFilter& f) {
        if (k > samples(100.0)) late_heading_error = std::max(late_heading_error, std::abs(angle_difference(f.heading_deg(), 40.0)));
    });
    EXPECT_LT((tracking.gyro_bias_dps() - scenario.gyro_bias_dps).cwiseAbs().maxCoeff(), 0.05)
        << tracking.gyro_bias_dps().transpose();
    EXPECT_LT(late_heading_error, 0.3);
    // Without the tracking the same bias holds the heading off by about bias / gain (5 deg).
    AttitudeFilterSettings untracked = settings();
    untracked.track_gyro_bias = false;
    AttitudeFilter blind(untracked);
    run(blind, scenario, 1, end);
    EXPECT_GT(std::abs(angle_difference(blind.heading_deg(), 40.0)), 2.0);
    EXPECT_EQ(blind.gyro_bias_dps(), Eigen::Vector3d::Zero());
    // A stored bias (calibrate's) does the tracking's work from the first sample.
    AttitudeFilter seeded(untracked);
    seeded.set_gyro_bias_dps(scenario.gyro_bias_dps);
    EXPECT_EQ(seeded.gyro_bias_dps(), scenario.gyro_bias_dps);
    run(seeded, scenario, 1, samples(10.0));
    EXPECT_LT(std::abs(angle_difference(seeded.heading_deg(), 40.0)), 0.3);
}

// The rest detector learns a bias of any size (FusionBias's own threshold is 3 deg/s; an
// MPU6050's bias is up to 20 deg/s) from one window of rest.
TEST_P(AttitudeFilterTest, TheRestDetectorLearnsALargeBiasFromOneWindowOfRest) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(200.0, -4.0, 6.0); };
    scenario.gyro_bias_dps = {12.0, -7.5, 4.0};
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(2.5));
    EXPECT_EQ(filter.rest_windows(), 1);
    EXPECT_LT((filter.gyro_bias_dps() - scenario.gyro_bias_dps).cwiseAbs().maxCoeff(), 1e-6);
    run(filter, scenario, samples(2.5), samples(30.0));
    EXPECT_LT(std::abs(angle_difference(filter.heading_deg(), 200.0)), 0.3);
    // A window under a second is a window too: half a second of rest, within the first second.
    AttitudeFilterSettings short_window = settings();
    short_window.rest_window_s = 0.5;
    AttitudeFilter quick(short_window);
    run(quick, scenario, 1, samples(1.0));
    EXPECT_GE(quick.rest_windows(), 1);
    EXPECT_LT((quick.gyro_bias_dps() - scenario.gyro_bias_dps).cwiseAbs().maxCoeff(), 1e-6);
    // Off, the same bias is far beyond what the gain can hold.
    AttitudeFilterSettings off = settings();
    off.rest_window_s = 0.0;
    AttitudeFilter blind(off);
    // With no rest detector there is no rest to wait for (FusionBias learns instead): the bias
    // counts as known from the start.
    EXPECT_TRUE(blind.bias_known());
    run(blind, scenario, 1, samples(30.0));
    EXPECT_EQ(blind.rest_windows(), 0);
    EXPECT_GT(std::abs(angle_difference(blind.heading_deg(), 200.0)), 5.0);
}

// The rest limits hold at their value: a window whose spread is exactly the limit is rest, one a
// hair under it is not. Ten samples (0.1 s at 100 Hz) of a still direction and field whose
// gyroscope x alternates 0.25 / 0.75 deg/s (spread 0.25 exactly) and whose force alternates
// 1.5 / 0.5 g along z (spread 0.5 g exactly): binary fractions, so the sums are exact. The
// directions (z up, the field along x) do not turn at all: a turn limit of 0 is met exactly.
// The mean rate, 0.5 deg/s exactly, meets a gyroscope range of 0.5 exactly.
TEST_P(AttitudeFilterTest, AWindowWhoseSpreadIsExactlyTheLimitIsRest) {
    const auto windows_of_rest = [this](double gyro_limit_dps, double force_limit_g, double turn_limit_deg,
                                        double gyro_range_dps = 500.0) {
        AttitudeFilterSettings s = settings();
        s.rest_window_s = 0.1;
        s.gyro_range_dps = gyro_range_dps;
        s.rest_gyro_spread_dps = gyro_limit_dps;
        s.rest_accel_spread_g = force_limit_g;
        s.rest_field_turn_deg = turn_limit_deg;
        AttitudeFilter filter(s);
        for (int k = 0; k < 10; ++k) {
            ImuSample sample;
            sample.gyro_dps = {k % 2 == 0 ? 0.25 : 0.75, 0.0, 0.0};
            sample.specific_force_g = {0.0, 0.0, k % 2 == 0 ? 1.5 : 0.5};
            sample.field = Eigen::Vector3d(32.0, 0.0, 0.0);
            filter.update(sample, 0.01);
        }
        return filter.rest_windows();
    };
    EXPECT_EQ(windows_of_rest(0.25, 0.5, 0.3), 1);
    EXPECT_EQ(windows_of_rest(std::nextafter(0.25, 0.0), 0.5, 0.3), 0) << "the gyroscope's spread a hair over its limit";
    EXPECT_EQ(windows_of_rest(0.25, std::nextafter(0.5, 0.0), 0.3), 0) << "the force's spread a hair over its limit";
    EXPECT_EQ(windows_of_rest(0.25, 0.5, 0.0), 1) << "no turn at all, a limit of none";
    // The mean rate (0.5 deg/s about x, exactly) may be the gyroscope's range but not beyond it.
    EXPECT_EQ(windows_of_rest(0.25, 0.5, 0.3, 0.5), 1) << "a mean rate of exactly the range";
    EXPECT_EQ(windows_of_rest(0.25, 0.5, 0.3, std::nextafter(0.5, 0.0)), 0) << "a mean rate a hair beyond the range";
}

// With a time constant the rate of turn is low-passed: a turn that starts at 10 deg/s shows
// about a tenth of it 0.1 s later with 1 s of time constant, and the whole of it after 5 s.
TEST_P(AttitudeFilterTest, TheRateOfTurnFollowsThroughItsLowPass) {
    const Scenario scenario = still_then_turning_after_2_s();
    AttitudeFilter filter(with_rate_of_turn_time_constant(settings(), 1.0));
    run(filter, scenario, 1, samples(2.1));
    EXPECT_GT(filter.rate_of_turn_dps(), 0.3);
    EXPECT_LT(filter.rate_of_turn_dps(), 2.0) << "0.1 s into the turn: 10 (1 - exp(-0.1)) = 0.95";
    run(filter, scenario, samples(2.1), samples(7.0));
    EXPECT_NEAR(filter.rate_of_turn_dps(), 10.0, 0.2);
    // A restart starts the low-pass again from the first rate after it, not from zero; until
    // that first update the rate is none (0), not the turn's from before the restart.
    filter.restart();
    EXPECT_EQ(filter.rate_of_turn_dps(), 0.0);
    run(filter, scenario, samples(7.0), samples(7.0) + 1);
    EXPECT_NEAR(filter.rate_of_turn_dps(), 10.0, 0.2);
}

// The low-pass is the first-order one of its time constant: n samples into a step of 10 deg/s,
// 10 (1 - (T / (T + dt))^n).
TEST_P(AttitudeFilterTest, TheRateOfTurnLowPassHasItsTimeConstant) {
    const Scenario scenario = still_then_turning_after_2_s();
    AttitudeFilter filter(with_rate_of_turn_time_constant(settings(), 0.5));
    run(filter, scenario, 1, samples(2.0) + 1);   // still: the rate 0
    EXPECT_NEAR(filter.rate_of_turn_dps(), 0.0, 0.01);
    run(filter, scenario, samples(2.0) + 1, samples(2.5) + 1);   // 50 samples of 10 deg/s
    const double expected = 10.0 * (1.0 - std::pow(0.5 / (0.5 + kDt), 50));
    EXPECT_NEAR(filter.rate_of_turn_dps(), expected, 0.05) << "about 6.3";
}

// A slow steady turn has a constant rate and a constant specific force, as rest has: the
// field turning in the body frame is what tells it from a bias.
TEST_P(AttitudeFilterTest, ASlowSteadyTurnIsNotTakenForABias) {
    Scenario scenario;
    scenario.body_to_world = [](double t) { return pose(1.0 * t); };  // 1 deg/s to starboard
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(20.0));
    EXPECT_EQ(filter.rest_windows(), 0);
    EXPECT_LT(filter.gyro_bias_dps().norm(), 0.05) << filter.gyro_bias_dps().transpose();
    EXPECT_NEAR(filter.rate_of_turn_dps(), 1.0, 0.05);
    // A roll of +-5 deg at 0.2 Hz moves the gyroscope and the accelerometer: no rest either.
    Scenario rolling;
    rolling.body_to_world = [](double t) { return pose(30.0, 0.0, 5.0 * std::sin(2 * M_PI * 0.2 * t)); };
    AttitudeFilter rolled(settings());
    run(rolled, rolling, 1, samples(20.0));
    EXPECT_EQ(rolled.rest_windows(), 0);
}

// A slow turn about the field's own direction leaves the field still in the body frame: gravity's
// turn is what tells it from a bias.
TEST_P(AttitudeFilterTest, ASlowTurnAboutTheFieldIsNotTakenForABiasEither) {
    Scenario scenario;
    const Eigen::Vector3d axis = world_field().normalized();
    scenario.body_to_world = [axis](double t) {
        return Eigen::Quaterniond(Eigen::AngleAxisd(1.0 * kDegToRad * t, axis)) * pose(0.0);  // gravity: 0.4 deg/s
    };
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(20.0));
    EXPECT_EQ(filter.rest_windows(), 0);
}

// The sensors' own noise: the HMC5883L's 2 mG a reading (0.2 deg of the field's direction) with
// a field every 12th sample, as the magnetometer at 8 Hz beside a 100 Hz FIFO gives, and the
// MPU6050's 0.05 deg/s and 3.3 mg. A board lying still finds rest within a few windows, and a
// slow turn under the same noise is still not taken for it.
ImuSample noisy(const ImuSample& clean, std::mt19937& rng) {
    std::normal_distribution<double> unit;
    const auto noise = [&](double sigma) -> Eigen::Vector3d {
        Eigen::Vector3d v;
        for (int i = 0; i < 3; ++i) v[i] = sigma * unit(rng);   // in order: the same draws on every compiler
        return v;
    };
    ImuSample s = clean;
    s.gyro_dps += noise(0.05);
    s.specific_force_g += noise(0.0033);
    if (s.field) *s.field += noise(50.0 * 0.002 / 0.5);
    return s;
}

TEST_P(AttitudeFilterTest, ANoisyBoardLyingStillFindsRestAndASlowTurnUnderTheSameNoiseDoesNot) {
    Scenario still;
    still.body_to_world = [](double) { return pose(130.0, -20.0, 10.0); };
    still.gyro_bias_dps = {1.5, -0.7, 2.0};
    still.field_every = 12;
    Scenario turning = still;   // 1 deg/s about the vertical: the field turns 0.85 deg a window
    turning.body_to_world = [](double t) { return pose(130.0 + 1.0 * t, -20.0, 10.0); };
    long rest = 0, windows = 0, turns_taken = 0;
    for (unsigned seed = 1; seed <= 20; ++seed) {
        std::mt19937 rng(seed);
        AttitudeFilter filter(settings()), turned(settings());
        double first_rest_s = -1.0;
        for (int k = 1; k <= samples(40.0); ++k) {
            filter.update(noisy(still.sample(k), rng), kDt);
            turned.update(noisy(turning.sample(k), rng), kDt);
            if (first_rest_s < 0.0 && filter.rest_windows() > 0) first_rest_s = k * kDt;
        }
        rest += filter.rest_windows();
        windows += 20;
        EXPECT_GT(first_rest_s, 0.0) << "seed " << seed;
        EXPECT_LE(first_rest_s, 8.0) << "seed " << seed << ": four windows";
        EXPECT_LT((filter.gyro_bias_dps() - still.gyro_bias_dps).norm(), 0.03) << filter.gyro_bias_dps().transpose();
        turns_taken += turned.rest_windows();
    }
    // The tenths at either end of a window passed half the still windows and 1.5 % of the
    // turning ones (6 of these 400); the line through all of them 69 % and 0.1 %.
    EXPECT_GE(static_cast<double>(rest) / static_cast<double>(windows), 0.6) << rest << " of " << windows;
    EXPECT_LE(turns_taken, 1) << "of " << windows << " windows of a turn";
}

// After the first window of rest, a later one moves the bias a share (rest_share) of the way: one
// window with some motion in its mean cannot set it alone.
TEST_P(AttitudeFilterTest, LaterWindowsOfRestMoveTheBiasAShareOfTheWay) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(70.0, 2.0, -3.0); };
    scenario.gyro_bias_dps = {1.0, 0.0, 0.0};
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(2.0) + 1);
    ASSERT_EQ(filter.rest_windows(), 1);
    EXPECT_NEAR(filter.gyro_bias_dps().x(), 1.0, 1e-6) << "the first window sets it";
    scenario.gyro_bias_dps = {2.0, 0.0, 0.0};  // the chip warmed: its bias moved
    run(filter, scenario, samples(2.0) + 1, samples(4.0) + 1);
    ASSERT_EQ(filter.rest_windows(), 2);
    EXPECT_NEAR(filter.gyro_bias_dps().x(), 1.0 + settings().rest_share * 1.0, 0.01);
    run(filter, scenario, samples(4.0) + 1, samples(30.0));
    EXPECT_NEAR(filter.gyro_bias_dps().x(), 2.0, 0.05) << "and follows a drift within a few windows";
}

// The field turned 30 deg (a passing car) for 3 s while at rest.
TEST_P(AttitudeFilterTest, ADisturbedFieldIsLeftOutAndTheHeadingHolds) {
    const int from = samples(10.0), to = samples(13.0);
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(120.0, 3.0, 4.0); };
    scenario.field_in_world = [from, to](double t) {
        const bool on = t >= from * kDt && t < to * kDt;
        return world_field(kInclinationDeg, on ? 30.0 : 0.0);
    };
    const auto disturbed_window = [from, to](int k) { return k >= from && k < to; };
    const auto heading_drift = [&](AttitudeFilter& filter, const std::function<bool(int)>& told,
                                   FilterState* state_in_window) {
        run(filter, scenario, 1, from);
        const double before = filter.heading_deg();
        double drift = 0.0;
        run(filter, scenario, from, to, [&](int k, const AttitudeFilter& f) {
            drift = std::max(drift, std::abs(angle_difference(f.heading_deg(), before)));
            if (k == to - 1) *state_in_window = f.state();
        }, told);
        return drift;
    };
    // Told by the caller, with the filter's own magnetic rejection off so that only being told
    // can hold it.
    AttitudeFilterSettings open = settings();
    open.magnetic_rejection_deg = 0.0;
    FilterState state = FilterState::Running;
    AttitudeFilter told(open);
    EXPECT_LT(heading_drift(told, disturbed_window, &state), 1.0);
    EXPECT_EQ(filter_state_word(state), "magnetically-disturbed");
    // Not told, its own magnetic rejection (30 deg > 10 deg) leaves the field out too.
    AttitudeFilter rejecting(settings());
    EXPECT_LT(heading_drift(rejecting, {}, &state), 1.0);
    EXPECT_EQ(state, FilterState::MagneticallyDisturbed);
    // With neither, the field pulls the heading toward its error.
    AttitudeFilter trusting(open);
    EXPECT_GT(heading_drift(trusting, {}, &state), 4.0);
    EXPECT_EQ(state, FilterState::Running);
    // And back to running once the field is good again.
    run(told, scenario, to, to + samples(1.0));
    EXPECT_EQ(told.state(), FilterState::Running);
}

// A car's turn: 0.3 g toward the centre for 2 s while turning at 15 deg/s to starboard.
TEST_P(AttitudeFilterTest, ALateralAccelerationInATurnIsRejectedAndTheTiltHolds) {
    const double start = 8.0, end = 10.0;
    Scenario scenario;
    scenario.body_to_world = [start, end](double t) {
        const double turning = std::clamp(t, start, end) - start;
        return pose(30.0 + 15.0 * turning);
    };
    // Starboard is body -y: the centre of a starboard turn.
    scenario.world_acceleration_g = [scenario, start, end](double t) -> Eigen::Vector3d {
        if (t < start || t >= end) return Eigen::Vector3d::Zero();
        return scenario.body_to_world(t) * Eigen::Vector3d(0.0, -0.3, 0.0);
    };
    const auto worst_tilt = [&](AttitudeFilter& filter, bool* saw_accelerating) {
        double worst = 0.0;
        *saw_accelerating = false;
        run(filter, scenario, 1, samples(end + 0.5), [&](int k, const AttitudeFilter& f) {
            if (k < samples(start)) return;
            worst = std::max({worst, std::abs(f.roll_deg()), std::abs(f.pitch_deg())});
            *saw_accelerating = *saw_accelerating || f.state() == FilterState::Accelerating;
        });
        return worst;
    };
    bool accelerating = false;
    AttitudeFilter rejecting(settings());
    EXPECT_LT(worst_tilt(rejecting, &accelerating), 0.5);
    EXPECT_TRUE(accelerating);
    EXPECT_NEAR(angle_difference(rejecting.heading_deg(), 60.0), 0.0, 0.5);
    AttitudeFilterSettings open = settings();
    open.acceleration_rejection_deg = 0.0;
    AttitudeFilter trusting(open);
    EXPECT_GT(worst_tilt(trusting, &accelerating), 1.5);
    EXPECT_FALSE(accelerating);
}

TEST_P(AttitudeFilterTest, RestartReturnsToInitialisingAndSettlesAgain) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(250.0, -5.0, 10.0); };
    AttitudeFilter filter(settings());
    EXPECT_EQ(filter.state(), FilterState::Initialising);
    EXPECT_EQ(filter.updates(), 0) << "none made yet";
    run(filter, scenario, 1, samples(1.0));
    EXPECT_EQ(filter.state(), FilterState::Initialising);   // still in the ramp
    run(filter, scenario, samples(1.0), samples(5.0));
    EXPECT_EQ(filter.state(), FilterState::Running);
    const long before = filter.updates();
    filter.restart();
    EXPECT_EQ(filter.state(), FilterState::Initialising);
    EXPECT_LT(attitude_error_deg(filter.attitude(), Eigen::Quaterniond::Identity()), 1e-9);
    run(filter, scenario, samples(5.0), samples(6.0));
    EXPECT_EQ(filter.state(), FilterState::Initialising);
    run(filter, scenario, samples(6.0), samples(10.0));
    EXPECT_EQ(filter.state(), FilterState::Running);
    EXPECT_NEAR(angle_difference(filter.heading_deg(), 250.0), 0.0, 0.2);
    EXPECT_EQ(filter.updates(), before + samples(5.0));
}

// A restart forgets the field too: without one since, the filter stays initialising past the
// ramp, and the first field after it runs the ramp again, so the heading settles quickly.
TEST_P(AttitudeFilterTest, ARestartWaitsForAFieldAgain) {
    Scenario with_field;
    with_field.body_to_world = [](double) { return pose(250.0, -5.0, 10.0); };
    Scenario without_field = with_field;
    without_field.field_from = std::numeric_limits<int>::max();
    AttitudeFilter filter(settings());
    run(filter, with_field, 1, samples(5.0));
    ASSERT_EQ(filter.state(), FilterState::Running);
    filter.restart();
    run(filter, without_field, samples(5.0), samples(11.0));
    EXPECT_EQ(filter.state(), FilterState::Initialising) << "no field since the restart";
    run(filter, with_field, samples(11.0), samples(15.0));
    EXPECT_EQ(filter.state(), FilterState::Running);
    EXPECT_NEAR(angle_difference(filter.heading_deg(), 250.0), 0.0, 0.5);
}

// The magnetometer starts 10 s after the FIFO: the ramp runs again for it.
TEST_P(AttitudeFilterTest, AFirstFieldAfterTheRampStillSettlesTheHeadingQuickly) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(180.0, 0.0, 5.0); };
    scenario.field_from = samples(10.0);
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(10.0));
    EXPECT_EQ(filter.state(), FilterState::Initialising);   // no field yet
    EXPECT_NEAR(filter.roll_deg(), 5.0, 0.1);               // the tilt is settled without it
    run(filter, scenario, samples(10.0), samples(14.0));
    EXPECT_EQ(filter.state(), FilterState::Running);
    EXPECT_NEAR(angle_difference(filter.heading_deg(), 180.0), 0.0, 0.5);
}

TEST_P(AttitudeFilterTest, NonFiniteSamplesAreSkippedAndDoNotPoisonTheAttitude) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(10.0, 2.0, 3.0); };
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(5.0));
    const Eigen::Quaterniond settled = filter.attitude();
    const long used = filter.updates();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    ImuSample bad = scenario.sample(samples(5.0));
    bad.gyro_dps.x() = nan;
    filter.update(bad, kDt);
    bad = scenario.sample(samples(5.0));
    bad.specific_force_g.z() = std::numeric_limits<double>::infinity();
    filter.update(bad, kDt);
    filter.update(scenario.sample(samples(5.0)), nan);
    filter.update(scenario.sample(samples(5.0)), 0.0);
    EXPECT_EQ(filter.skipped_samples(), 4);
    EXPECT_EQ(filter.updates(), used);
    EXPECT_EQ(filter.attitude().coeffs(), settled.coeffs());
    // A non-finite field is no field: the sample is used, the heading from the gyroscope.
    bad = scenario.sample(samples(5.0));
    bad.field = Eigen::Vector3d(nan, 1.0, 1.0);
    filter.update(bad, kDt);
    EXPECT_EQ(filter.updates(), used + 1);
    EXPECT_TRUE(filter.attitude().coeffs().allFinite());
    EXPECT_NEAR(angle_difference(filter.heading_deg(), 10.0), 0.0, 0.2);
    // A finite rate beyond float's range: the filter starts again rather than keep a NaN.
    bad = scenario.sample(samples(5.0));
    bad.gyro_dps.z() = 1e300;
    filter.update(bad, kDt);
    EXPECT_TRUE(filter.attitude().coeffs().allFinite());
    EXPECT_TRUE(std::isfinite(filter.heading_deg()));
    run(filter, scenario, samples(5.0), samples(10.0));
    EXPECT_NEAR(angle_difference(filter.heading_deg(), 10.0), 0.0, 0.2);
}

TEST_P(AttitudeFilterTest, ACopyCarriesOnExactlyAsTheOriginal) {
    Scenario scenario;
    scenario.body_to_world = [](double t) { return pose(5.0 * t, 0.0, 10.0 * std::sin(t)); };
    AttitudeFilter original(settings());
    run(original, scenario, 1, samples(4.0));
    AttitudeFilter copy(original);
    AttitudeFilter assigned(settings());
    assigned = original;
    run(original, scenario, samples(4.0), samples(6.0));
    run(copy, scenario, samples(4.0), samples(6.0));
    run(assigned, scenario, samples(4.0), samples(6.0));
    EXPECT_EQ(copy.attitude().coeffs(), original.attitude().coeffs());
    EXPECT_EQ(copy.updates(), original.updates());
    EXPECT_EQ(assigned.attitude().coeffs(), original.attitude().coeffs());
    EXPECT_EQ(assigned.updates(), original.updates());
}

// Only the field's direction is used: one given in gauss (every component under 1) gives the
// heading one in microtesla does.
TEST_P(AttitudeFilterTest, AFieldOfAnyScaleGivesTheSameHeading) {
    const auto heading_with_field_scaled = [this](double scale) {
        Scenario scenario;
        scenario.body_to_world = [](double) { return pose(130.0, 3.0, -4.0); };
        scenario.field_in_world = [scale](double) -> Eigen::Vector3d { return scale * world_field(); };
        AttitudeFilter filter(settings());
        run(filter, scenario, 1, samples(6.0));
        EXPECT_EQ(filter.state(), FilterState::Running) << "scale " << scale;
        return filter.heading_deg();
    };
    const double in_gauss = heading_with_field_scaled(0.01);
    EXPECT_NEAR(angle_difference(in_gauss, 130.0), 0.0, 0.2);
    EXPECT_NEAR(angle_difference(in_gauss, heading_with_field_scaled(1.0)), 0.0, 1e-6);
}

// A first window's bias change of more than 0.5 deg/s runs the start-up ramp again; one of
// exactly 0.5 does not. The samples are exact in doubles (a still, level board facing north:
// the gyroscope reads the bias alone), so the window's mean is the bias to the last bit.
TEST_P(AttitudeFilterTest, ABiasChangeOverHalfADegreeASecondRunsTheRampAgain) {
    const auto state_at_4_s = [this](double bias_dps) {
        ImuSample still;
        still.gyro_dps = Eigen::Vector3d(bias_dps, 0.0, 0.0);
        still.specific_force_g = Eigen::Vector3d::UnitZ();
        still.field = Eigen::Vector3d(20.0, 0.0, -40.0);
        AttitudeFilter filter(settings());
        for (int k = 1; k < samples(4.0); ++k) filter.update(still, kDt);
        EXPECT_EQ(filter.rest_windows(), 1) << bias_dps;
        EXPECT_NEAR(filter.gyro_bias_dps().x(), bias_dps, 1e-4);  // Mahony's integral has moved it since
        return filter.state();
    };
    EXPECT_EQ(state_at_4_s(0.5), FilterState::Running);
    EXPECT_EQ(state_at_4_s(0.5 + 1e-6), FilterState::Initialising) << "the ramp ran again at the window's end";
    // The change, not the bias: a stored 3 deg/s that a window of 3.2 moves a quarter of the way
    // (0.05 deg/s) runs no ramp, however large the bias itself.
    ImuSample still;
    still.gyro_dps = Eigen::Vector3d(3.2, 0.0, 0.0);
    still.specific_force_g = Eigen::Vector3d::UnitZ();
    still.field = Eigen::Vector3d(20.0, 0.0, -40.0);
    AttitudeFilter stored(settings());
    stored.set_gyro_bias_dps(Eigen::Vector3d(3.0, 0.0, 0.0));
    for (int k = 1; k < samples(4.0); ++k) stored.update(still, kDt);
    EXPECT_EQ(stored.rest_windows(), 1);
    EXPECT_NEAR(stored.gyro_bias_dps().x(), 3.05, 1e-3);
    EXPECT_EQ(stored.state(), FilterState::Running);
}

// Mahony's integral term is its bias estimate: with the rest detector off it is the bias the
// filter reports (Fusion's own bias estimator, which Mahony does not run, stays at zero).
TEST(AttitudeFilterMahony, ItsIntegralTermIsTheBiasItReports) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(40.0, 2.0, -3.0); };
    scenario.gyro_bias_dps = Eigen::Vector3d(0.2, -0.3, 0.5);
    AttitudeFilterSettings s = settings_for(AttitudeAlgorithm::Mahony);
    s.rest_window_s = 0.0;
    s.mahony_integral_gain = 0.05;
    AttitudeFilter filter(s);
    run(filter, scenario, 1, samples(300.0));
    EXPECT_EQ(filter.rest_windows(), 0);
    EXPECT_LT((filter.gyro_bias_dps() - scenario.gyro_bias_dps).norm(), 0.02) << filter.gyro_bias_dps().transpose();
}

// Before its first sample a filter has seen no turn: its rate of turn is 0 (as after a
// restart), not a turn it never saw.
TEST(AttitudeFilterFusion, ANewFilterHasNoRateOfTurn) {
    for (const AttitudeAlgorithm algorithm : {AttitudeAlgorithm::Fusion, AttitudeAlgorithm::Mahony})
        EXPECT_EQ(AttitudeFilter(settings_for(algorithm)).rate_of_turn_dps(), 0.0);
}

// With the rest detector off and the tracking on, Fusion's own bias estimator learns: a bias
// under its 3 deg/s threshold, held still for two minutes, is the bias the filter reports (its
// 0.02 Hz low-pass has long settled). With the tracking off nothing learns it.
TEST(AttitudeFilterFusion, WithoutTheRestDetectorFusionBiasLearnsASmallBias) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(40.0, 5.0, -8.0); };
    scenario.gyro_bias_dps = {0.5, -0.5, 0.5};
    AttitudeFilterSettings s = settings_for(AttitudeAlgorithm::Fusion);
    s.rest_window_s = 0.0;
    AttitudeFilter learning(s);
    run(learning, scenario, 1, samples(120.0));
    EXPECT_EQ(learning.rest_windows(), 0);
    EXPECT_LT((learning.gyro_bias_dps() - scenario.gyro_bias_dps).cwiseAbs().maxCoeff(), 0.05)
        << learning.gyro_bias_dps().transpose();
    s.track_gyro_bias = false;
    AttitudeFilter blind(s);
    run(blind, scenario, 1, samples(120.0));
    EXPECT_EQ(blind.gyro_bias_dps(), Eigen::Vector3d::Zero());
}

// A sample with no specific force (free fall, or an accelerometer that read zero) has no
// gravity to correct the tilt with: the accelerometer is ignored for it.
TEST_P(AttitudeFilterTest, ASampleWithoutSpecificForceIgnoresTheAccelerometer) {
    Scenario scenario;
    AttitudeFilter filter(settings());
    run(filter, scenario, 1, samples(6.0));
    ASSERT_EQ(filter.state(), FilterState::Running);
    ImuSample falling = scenario.sample(samples(6.0));
    falling.specific_force_g = Eigen::Vector3d::Zero();
    filter.update(falling, kDt);
    EXPECT_EQ(filter.state(), FilterState::Accelerating);
    run(filter, scenario, samples(6.0) + 1, samples(6.0) + 2);
    EXPECT_EQ(filter.state(), FilterState::Running);
}

// Brief jolts now and then (one sample in ten, half a g sideways) are rejected each time, for
// a minute: the accepted samples between them keep the recovery counter down, so the filter
// never falls back to trusting a jolt (after the 5 s rejection timeout it would).
TEST_P(AttitudeFilterTest, OccasionalJoltsAreRejectedForAsLongAsTheyCome) {
    Scenario scenario;
    scenario.world_acceleration_g = [](double t) {
        const int k = static_cast<int>(std::lround(t * kRateHz));
        return k > samples(6.0) && k % 10 == 0 ? Eigen::Vector3d(0.0, 0.5, 0.0) : Eigen::Vector3d::Zero();
    };
    AttitudeFilter filter(settings());
    int jolts_used = 0;
    run(filter, scenario, 1, samples(66.0), [&](int k, const AttitudeFilter& f) {
        if (k > samples(6.0) && k % 10 == 0 && f.state() != FilterState::Accelerating) ++jolts_used;
    });
    EXPECT_EQ(jolts_used, 0);
    EXPECT_LT(std::abs(filter.roll_deg()), 0.5);
}

// A held field is turned with the body by the gyroscope's rate: half a second of a 90 deg/s turn
// with no new field ends at 45 degrees, the last field not pulling the heading back toward 0.
TEST_P(AttitudeFilterTest, AHeldFieldTurnsWithTheBody) {
    Scenario scenario;
    scenario.body_to_world = [](double t) { return pose(t < 6.0 ? 0.0 : 90.0 * (t - 6.0)); };
    AttitudeFilterSettings s = settings();
    s.magnetic_rejection_deg = 0.0;  // so that a stale field would be used, not rejected
    s.field_hold_s = 1.0;
    AttitudeFilter filter(s);
    run(filter, scenario, 1, samples(6.0) + 1);
    ASSERT_EQ(filter.state(), FilterState::Running);
    for (int k = samples(6.0) + 1; k <= samples(6.5); ++k) {
        ImuSample turning = scenario.sample(k);
        turning.field.reset();
        filter.update(turning, kDt);
    }
    EXPECT_NEAR(angle_difference(filter.heading_deg(), 45.0), 0.0, 0.3);
}

// The held field turns by the gyroscope's rate with the bias taken off, as the attitude does: a
// still body whose gyroscope reads a known 10 deg/s bias keeps its heading through a second
// without a field (the held field does not turn at all).
TEST_P(AttitudeFilterTest, AHeldFieldTurnsByTheRateWithoutItsBias) {
    Scenario scenario;
    scenario.body_to_world = [](double) { return pose(30.0); };
    scenario.gyro_bias_dps = {0.0, 0.0, 10.0};
    AttitudeFilterSettings s = settings();
    s.magnetic_rejection_deg = 0.0;  // a held field that turned would be used, not rejected
    s.field_hold_s = 2.0;
    s.track_gyro_bias = false;
    AttitudeFilter filter(s);
    filter.set_gyro_bias_dps(scenario.gyro_bias_dps);
    run(filter, scenario, 1, samples(6.0));
    ASSERT_EQ(filter.state(), FilterState::Running);
    for (int k = samples(6.0); k <= samples(7.0); ++k) {
        ImuSample still = scenario.sample(k);
        still.field.reset();
        filter.update(still, kDt);
    }
    EXPECT_NEAR(angle_difference(filter.heading_deg(), 30.0), 0.0, 0.3);
}

// A field is held (and keeps correcting the heading) up to and including field_hold_s after
// the last one: with samples 0.25 s apart (exact in doubles) and a hold of 0.5 s, the second
// sample without a field still uses it, as a longer hold does; a shorter one does not.
TEST_P(AttitudeFilterTest, AFieldIsHeldUpToAndIncludingItsHoldTime) {
    // The last field 20 degrees away, then two fieldless samples; `refreshed`: then that field
    // once more and a third fieldless sample.
    const auto heading_after_fieldless_samples = [this](double hold_s, bool refreshed) {
        Scenario scenario;
        AttitudeFilterSettings s = settings();
        s.magnetic_rejection_deg = 0.0;
        s.field_hold_s = hold_s;
        AttitudeFilter filter(s);
        run(filter, scenario, 1, samples(6.0));
        ImuSample swung = scenario.sample(samples(6.0));
        swung.field = world_field(kInclinationDeg, 20.0);
        ImuSample none = swung;
        none.field.reset();
        filter.update(swung, kDt);
        filter.update(none, 0.25);
        filter.update(none, 0.25);
        if (refreshed) {
            filter.update(swung, kDt);
            filter.update(none, 0.25);
        }
        return filter.heading_deg();
    };
    const double held = heading_after_fieldless_samples(0.5, false);
    EXPECT_EQ(held, heading_after_fieldless_samples(0.6, false));
    EXPECT_NE(held, heading_after_fieldless_samples(0.4, false));
    // Each new field starts its hold afresh: after a whole hold of 0.5 s without one, a field,
    // then a quarter second more without: held, as with a hold of 10 s, not dropped for the
    // time before.
    EXPECT_EQ(heading_after_fieldless_samples(0.5, true), heading_after_fieldless_samples(10.0, true));
}
