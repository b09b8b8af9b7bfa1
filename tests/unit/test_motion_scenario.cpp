// The motion scenarios (motion_scenario.hpp): their rest, their figures against fusion.md
// section 4's derivation and the numbers, the angular rate against the orientation, the
// acceleration against the sensor's path, smoothness, determinism, and the adapters.
#include "magcald/sim/motion_scenario.hpp"

#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace magcald::sim {
namespace {

constexpr double kScenarioG = 9.80665;
constexpr double kScenarioDeg = M_PI / 180;
constexpr std::array<ScenarioKind, 4> kAllScenarios{ScenarioKind::Boat, ScenarioKind::Car, ScenarioKind::Walk,
                                                    ScenarioKind::BoatDisturbed};

// The orientation's change over one step from a body-frame rate (deg/s).
Eigen::Quaterniond scenario_test_step(const Eigen::Vector3d& rate_dps, double dt) {
    const Eigen::Vector3d angle = rate_dps * kScenarioDeg * dt;
    if (angle.norm() == 0) return Eigen::Quaterniond::Identity();
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle.norm(), angle.normalized()));
}

// The largest |value(t)| over [from, to] sampled every `step`.
template <typename F>
double scenario_test_peak(F value, double from, double to, double step = 0.005) {
    double peak = 0;
    for (double t = from; t <= to; t += step) peak = std::max(peak, std::abs(value(t)));
    return peak;
}

TEST(MotionScenarioNames, RoundTripAndRefuseOthers) {
    for (ScenarioKind kind : kAllScenarios) EXPECT_EQ(scenario_named(scenario_name(kind)), kind);
    EXPECT_EQ(scenario_named("boat-disturbed"), ScenarioKind::BoatDisturbed);
    EXPECT_FALSE(scenario_named("plane"));
    EXPECT_FALSE(scenario_named("Boat"));
    EXPECT_FALSE(scenario_named(""));
}

TEST(MotionScenarioRest, EveryScenarioStartsStillAndLevelAtItsHeading) {
    for (ScenarioKind kind : kAllScenarios) {
        const MotionScenario scenario(kind, 3, 50);
        const Eigen::Quaterniond start = level_orientation(scenario.parameters().initial_heading_deg);
        for (double t = -1.0; t < MotionScenario::kRestSeconds; t += 0.25) {
            const ScenarioTruth truth = scenario.at(t);
            EXPECT_LT(truth.body_to_world.angularDistance(start), 1e-12) << scenario_name(kind) << " t " << t;
            EXPECT_EQ(truth.angular_rate_body_dps.norm(), 0.0);
            EXPECT_EQ(truth.linear_acceleration_world_g.norm(), 0.0);
            EXPECT_EQ(truth.field_disturbance_world.norm(), 0.0);
        }
        const auto moving = [&](double t) {
            const ScenarioTruth truth = scenario.at(t);
            return truth.angular_rate_body_dps.norm() + truth.linear_acceleration_world_g.norm();
        };
        EXPECT_GT(moving(MotionScenario::kRestSeconds + 0.5), 0.0) << scenario_name(kind) << ": moving after the rest";
    }
}

// The angles reported are the project's conventions of the orientation itself.
TEST(MotionScenarioTruth, TheAnglesAndTheRateOfTurnAreThoseOfTheOrientation) {
    for (ScenarioKind kind : kAllScenarios) {
        const MotionScenario scenario(kind, 5, 50);
        for (double t = 0; t < 120; t += 0.37) {
            const ScenarioTruth truth = scenario.at(t);
            const Eigen::Vector3d gravity_only = specific_force_g(truth.body_to_world);
            EXPECT_NEAR(truth.pitch_deg, pitch_of_specific_force_deg(gravity_only), 1e-9);
            EXPECT_NEAR(truth.roll_deg, roll_of_specific_force_deg(gravity_only), 1e-9);
            const double heading_error = std::remainder(truth.heading_deg - heading_of(truth.body_to_world), 360.0);
            EXPECT_NEAR(heading_error, 0, 1e-9) << scenario_name(kind) << " t " << t;
            EXPECT_GE(truth.heading_deg, 0);
            EXPECT_LT(truth.heading_deg, 360);
            const Eigen::Vector3d world_rate = truth.body_to_world * truth.angular_rate_body_dps;
            EXPECT_NEAR(truth.rate_of_turn_dps, -world_rate.z(), 1e-9);
        }
    }
}

// Integrating the body-frame rate from the start reproduces the orientation at every instant.
TEST(MotionScenarioTruth, TheAngularRateIntegratesToTheOrientation) {
    for (ScenarioKind kind : kAllScenarios) {
        const MotionScenario scenario(kind, 9, 50);
        Eigen::Quaterniond q = scenario.at(0).body_to_world;
        const double dt = 0.001;
        double worst_deg = 0;
        for (int k = 0; k < 120000; ++k) {
            const double t = k * dt;
            q = (q * scenario_test_step(scenario.at(t + dt / 2).angular_rate_body_dps, dt)).normalized();
            if (k % 1000 == 999)
                worst_deg = std::max(worst_deg, q.angularDistance(scenario.at(t + dt).body_to_world) / kScenarioDeg);
        }
        EXPECT_LT(worst_deg, 0.01) << scenario_name(kind) << ": 120 s integrated";
    }
}

// The sensor's linear acceleration is the second derivative of its path: on a straight leg at a
// steady speed the platform does not accelerate, so the path is the lever arm turned by the body.
TEST(MotionScenarioBoat, TheAccelerationIsTheSecondDerivativeOfTheSensorsPath) {
    const MotionScenario boat(ScenarioKind::Boat, 4, 50);
    const ScenarioParameters& p = boat.parameters();
    const double steady = p.speed_rate_mps2.back().end(), first_turn = p.course_rate_dps.front().start;
    ASSERT_LT(steady + 5, first_turn);
    const auto position = [&](double t) { return Eigen::Vector3d(boat.at(t).body_to_world * p.lever_arm_body_m); };
    const double h = 1e-3;
    for (double t = steady + 0.5; t < first_turn; t += 0.29) {
        const Eigen::Vector3d path_g = (position(t + h) - 2 * position(t) + position(t - h)) / (h * h) / kScenarioG;
        EXPECT_LT((boat.at(t).linear_acceleration_world_g - path_g).norm(), 2e-5) << "t " << t;
    }
}

// fusion.md section 4: rolling phi = A sin(wt) about an axis h below the sensor adds h w^2 A
// across the body at the extremes (tangential) and -h (A w)^2 along the mast when upright
// (centripetal): 0.095 g and 0.033 g for h = 3 m, A = 20 deg, 0.15 Hz.
TEST(MotionScenarioBoat, RollsTwentyDegreesAndTheLeverArmAcceleratesTheSensorAsDerived) {
    EXPECT_NEAR(3 * std::pow(2 * M_PI * 0.15, 2) * 20 * kScenarioDeg / kScenarioG, 0.095, 0.001)
        << "the test's own derivation against the reference's figure";
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        const MotionScenario boat(ScenarioKind::Boat, seed, 50);
        const ScenarioParameters& p = boat.parameters();
        EXPECT_GE(p.roll_deg.hz, 0.1);
        EXPECT_LE(p.roll_deg.hz, 0.2);
        EXPECT_DOUBLE_EQ(p.lever_arm_body_m.z(), 3.0);
        const double peak_roll = scenario_test_peak([&](double t) { return boat.at(t).roll_deg; }, 20, 120);
        EXPECT_GT(peak_roll, 19.9);
        EXPECT_LE(peak_roll, 20.0 + 1e-9);
        EXPECT_LE(scenario_test_peak([&](double t) { return boat.at(t).pitch_deg; }, 0, 120), 5.0 + 1e-9);

        const double w = 2 * M_PI * p.roll_deg.hz, amplitude = p.roll_deg.amplitude * kScenarioDeg, h = 3.0;
        const double tangential_g = h * w * w * amplitude / kScenarioG, centripetal_g = h * w * w * amplitude * amplitude / kScenarioG;
        // The extremes and the upright instants of the first straight leg, wave fully grown.
        const double from = p.speed_rate_mps2.back().end(), to = p.course_rate_dps.front().start;
        int extremes = 0, uprights = 0;
        const double step = 0.001;
        for (double t = from; t < to; t += step) {
            const ScenarioTruth before = boat.at(t - step), now = boat.at(t), after = boat.at(t + step);
            const Eigen::Vector3d body_g = now.body_to_world.conjugate() * now.linear_acceleration_world_g;
            if (std::abs(now.roll_deg) > std::abs(before.roll_deg) && std::abs(now.roll_deg) >= std::abs(after.roll_deg)) {
                ++extremes;
                // Right side down (+) swings back to the left (+y); pitch and yaw add a little.
                EXPECT_NEAR(body_g.y() * (now.roll_deg > 0 ? 1 : -1), tangential_g, 0.004) << "t " << t;
            }
            if ((before.roll_deg < 0) != (now.roll_deg < 0)) {
                ++uprights;
                // The pitch rate swings the sensor too: its own centripetal part is at most h w_p^2.
                const double w_pitch = 2 * M_PI * p.pitch_deg.hz * p.pitch_deg.amplitude * kScenarioDeg;
                EXPECT_LE(body_g.z(), -centripetal_g + 0.002) << "t " << t;
                EXPECT_GE(body_g.z(), -centripetal_g - h * w_pitch * w_pitch / kScenarioG - 0.002) << "t " << t;
            }
        }
        EXPECT_GE(extremes, 3) << "seed " << seed;
        EXPECT_GE(uprights, 3) << "seed " << seed;
    }
}

TEST(MotionScenarioBoat, ChangesCourseByNinetyDegreesAtAFewDegreesPerSecond) {
    const MotionScenario boat(ScenarioKind::Boat, 6, 50);
    const ScenarioParameters& p = boat.parameters();
    ASSERT_GE(p.course_rate_dps.size(), 3u);
    double previous_end = MotionScenario::kRestSeconds + MotionScenario::kRampSeconds;
    for (std::size_t i = 0; i < 3; ++i) {
        const ScenarioPulse& turn = p.course_rate_dps[i];
        EXPECT_NEAR(std::abs(turn.integral()), 90.0, 1e-9);
        EXPECT_GE(turn.start - previous_end, 20.0);
        EXPECT_LE(turn.start - previous_end, 30.0);
        const double leg_from = previous_end;
        previous_end = turn.end();
        // The heading moves by 90 (the yaw swing aside: compare at equal phases of it).
        const double yaw_period = 1 / p.yaw_deg.hz;
        const double before = turn.start - 0.01, after = before + std::ceil((turn.end() - before) / yaw_period) * yaw_period;
        const double moved = std::remainder(boat.at(after).heading_deg - boat.at(before).heading_deg, 360.0);
        EXPECT_NEAR(std::abs(moved), 90.0, 1e-6) << "turn " << i;
        EXPECT_NEAR(std::abs(turn.amplitude), 5.0, 1e-12) << "deg/s";
        // On the leg before it the course held: the heading only swings by the yaw's +-5 degrees.
        double low = 1e9, high = -1e9;
        for (double t = leg_from; t < turn.start; t += 0.05) {
            const double offset = std::remainder(boat.at(t).heading_deg - boat.at(turn.start).heading_deg, 360.0);
            low = std::min(low, offset), high = std::max(high, offset);
        }
        EXPECT_LE(high - low, 10.0 + 1e-9) << "turn " << i;
    }
}

TEST(MotionScenarioCar, TurnsAtThirtyDegreesPerSecondWithThreeTenthsOfAGAcrossAndBrakesAtTwoTenths) {
    const MotionScenario car(ScenarioKind::Car, 2, 50);
    const ScenarioParameters& p = car.parameters();
    ASSERT_GE(p.course_rate_dps.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
        const ScenarioPulse& turn = p.course_rate_dps[i];
        EXPECT_NEAR(std::abs(turn.integral()), 90.0, 1e-9);
        for (double t = turn.start + turn.rise; t <= turn.start + turn.rise + turn.hold; t += 0.1) {
            const ScenarioTruth truth = car.at(t);
            EXPECT_NEAR(truth.rate_of_turn_dps, turn.amplitude, 0.05) << "t " << t;
            // Across the heading, horizontal, toward the inside of the turn.
            const Eigen::Vector3d a = truth.linear_acceleration_world_g;
            const double heading = truth.heading_deg * kScenarioDeg;
            const Eigen::Vector3d starboard(-std::sin(heading), -std::cos(heading), 0);
            EXPECT_NEAR(a.dot(starboard), turn.amplitude > 0 ? 0.3 : -0.3, 0.005) << "t " << t;
            EXPECT_NEAR(a.z(), 0, 1e-12);
            EXPECT_LT(truth.roll_deg * turn.amplitude, 0) << "the body rolls out of the turn";
            EXPECT_NEAR(std::abs(truth.roll_deg), 0.3 * 4, 0.05);
        }
    }
    double hardest_braking_g = 0;
    for (double t = 0; t < 120; t += 0.01) {
        const ScenarioTruth truth = car.at(t);
        const double heading = truth.heading_deg * kScenarioDeg;
        const double along_g = truth.linear_acceleration_world_g.dot(Eigen::Vector3d(std::cos(heading), -std::sin(heading), 0));
        hardest_braking_g = std::min(hardest_braking_g, along_g);
    }
    EXPECT_NEAR(hardest_braking_g, -0.2, 0.002);
}

TEST(MotionScenarioWalk, BobsAtATenthOfAGAtOneToTwoHertzWithTiltsOfFiveDegrees) {
    for (std::uint64_t seed : {1u, 8u}) {
        const MotionScenario walk(ScenarioKind::Walk, seed, 50);
        const ScenarioParameters& p = walk.parameters();
        const double from = MotionScenario::kRestSeconds + MotionScenario::kRampSeconds, to = from + 30;
        const auto vertical = [&](double t) { return walk.at(t).linear_acceleration_world_g.z(); };
        EXPECT_NEAR(scenario_test_peak(vertical, from, to, 0.002), 0.1, 0.001);
        int crossings = 0;
        for (double t = from; t < to; t += 0.002) crossings += (vertical(t) < 0) != (vertical(t + 0.002) < 0);
        const double hz = crossings / 2.0 / (to - from);
        EXPECT_GE(hz, 1.0 - 0.05) << "seed " << seed;
        EXPECT_LE(hz, 2.0 + 0.05);
        EXPECT_NEAR(hz, p.heave_g.hz, 0.05);
        EXPECT_NEAR(scenario_test_peak([&](double t) { return walk.at(t).roll_deg; }, from, to), 5.0, 0.05);
        EXPECT_NEAR(scenario_test_peak([&](double t) { return walk.at(t).pitch_deg; }, from, to), 5.0, 0.05);
    }
}

TEST(MotionScenarioDisturbance, TwentyPercentOfTheFieldForThreeSecondsAtFortyFiveDegrees) {
    const double field_ut = 48;
    const MotionScenario disturbed(ScenarioKind::BoatDisturbed, 5, field_ut);
    const MotionScenario plain(ScenarioKind::Boat, 5, field_ut);
    const ScenarioParameters& p = disturbed.parameters();
    EXPECT_DOUBLE_EQ(p.disturbance_start_s, 30);
    EXPECT_DOUBLE_EQ(p.disturbance_seconds, 3);
    for (double t = 0; t < 90; t += 0.01) {
        const Eigen::Vector3d d = disturbed.at(t).field_disturbance_world;
        if (t <= 30 || t >= 33) {
            EXPECT_EQ(d.norm(), 0.0) << "t " << t;
        }
        if (t > 30.25 && t < 32.75) {
            EXPECT_NEAR(d.norm(), 0.2 * field_ut, 1e-9) << "t " << t;
            EXPECT_NEAR(d.z(), 0, 1e-12) << "horizontal";
            EXPECT_NEAR(std::atan2(-d.y(), d.x()) / kScenarioDeg, 45, 1e-9) << "north-east: clockwise from north";
        }
        EXPECT_EQ(plain.at(t).field_disturbance_world.norm(), 0.0);
        EXPECT_LT(disturbed.at(t).body_to_world.angularDistance(plain.at(t).body_to_world), 1e-12)
            << "the same boat";
    }
}

TEST(MotionScenarioSmoothness, NoJumpsInTheAccelerationOrTheRate) {
    for (ScenarioKind kind : kAllScenarios) {
        const MotionScenario scenario(kind, 12, 50);
        ScenarioTruth previous = scenario.at(0);
        double worst_acceleration_step = 0, worst_rate_step = 0;
        for (double t = 0.001; t < 150; t += 0.001) {
            const ScenarioTruth truth = scenario.at(t);
            worst_acceleration_step = std::max(
                worst_acceleration_step, (truth.linear_acceleration_world_g - previous.linear_acceleration_world_g).norm());
            worst_rate_step =
                std::max(worst_rate_step, (truth.angular_rate_body_dps - previous.angular_rate_body_dps).norm());
            previous = truth;
        }
        // A jump of 0.3 g or 30 deg/s would stand out against steps of a millisecond.
        EXPECT_LT(worst_acceleration_step, 0.003) << scenario_name(kind);
        EXPECT_LT(worst_rate_step, 0.5) << scenario_name(kind);
    }
}

TEST(MotionScenarioSeeds, TheSameSeedGivesTheSameTruthAndAnotherAnother) {
    for (ScenarioKind kind : kAllScenarios) {
        const MotionScenario a(kind, 21, 50), b(kind, 21, 50), c(kind, 22, 50);
        double differs = 0;
        for (double t = 0; t < 100; t += 1.3) {
            const ScenarioTruth ta = a.at(t), tb = b.at(t), tc = c.at(t);
            EXPECT_EQ(ta.body_to_world.coeffs(), tb.body_to_world.coeffs());
            EXPECT_EQ(ta.linear_acceleration_world_g, tb.linear_acceleration_world_g);
            EXPECT_EQ(ta.angular_rate_body_dps, tb.angular_rate_body_dps);
            differs = std::max(differs, ta.body_to_world.angularDistance(tc.body_to_world));
        }
        EXPECT_GT(differs / kScenarioDeg, 1.0) << scenario_name(kind);
    }
}

TEST(MotionScenarioAdapters, FollowTheScenarioFromTheirStart) {
    const MotionScenario scenario(ScenarioKind::BoatDisturbed, 3, 50);
    const double start = 100;
    const auto motion = scenario.motion(start);
    const auto acceleration = scenario.acceleration(start);
    const auto disturbance = scenario.field_disturbance(start);
    for (double tau : {0.0, 7.5, 31.25, 64.125}) {  // exact sums with the start: the same arguments
        const ScenarioTruth truth = scenario.at(tau);
        EXPECT_EQ(motion(start + tau).coeffs(), truth.body_to_world.coeffs());
        EXPECT_EQ(acceleration(start + tau), truth.linear_acceleration_world_g);
        EXPECT_EQ(disturbance(start + tau), truth.field_disturbance_world);
    }
    EXPECT_GT(disturbance(start + 31).norm(), 9.0);
}

}  // namespace
}  // namespace magcald::sim
