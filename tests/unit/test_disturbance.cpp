// The disturbance check (core/disturbance.hpp) with a made-up clock, and the sign of the
// measured inclination against the simulator's truth.
#include "magcald/core/compass.hpp"
#include "magcald/core/disturbance.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace magcald {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr std::uint64_t kMs = 1000;
constexpr double kInf = std::numeric_limits<double>::infinity();

// --- the inclination a level body measures ------------------------------------------------

TEST(LevelInclination, IsPositiveDownInTheBodyFrameAndMatchesTheSimulatedWorld) {
    // The simulator's world: x north, y west, z up; inclination positive down. A level body at
    // any heading must measure the world's inclination, whatever the hemisphere.
    for (double inclination : {65.0, 72.0, 0.0, -40.0, -81.6}) {
        sim::SensorModel model(sim::WorldField{50.0, inclination}, sim::SensorErrors{}, 1090.0, 1);
        for (double heading : {0.0, 37.0, 90.0, 181.0, 300.0}) {
            model.set_orientation(sim::level_orientation(heading));
            const Eigen::Vector3d b = model.body_field_ut();
            EXPECT_NEAR(level_inclination_degrees(b.x(), b.y(), b.z()), inclination, 1e-9)
                << "inclination " << inclination << " heading " << heading;
        }
    }
}

TEST(LevelInclination, ZUpMeansAFieldDippingDownHasANegativeZ) {
    EXPECT_NEAR(level_inclination_degrees(20.0, 0.0, -20.0), 45.0, 1e-12) << "northern hemisphere: field down";
    EXPECT_NEAR(level_inclination_degrees(0.0, 20.0, 20.0), -45.0, 1e-12) << "southern hemisphere: field up";
    EXPECT_NEAR(level_inclination_degrees(0.0, 0.0, -1.0), 90.0, 1e-12);
    EXPECT_TRUE(std::isnan(level_inclination_degrees(0.0, 0.0, 0.0)));
    EXPECT_TRUE(std::isnan(level_inclination_degrees(NAN, 0.0, 1.0)));
    EXPECT_TRUE(std::isnan(level_inclination_degrees(kInf, 0.0, 1.0))) << "not 0: an overflowed horizontal";
    EXPECT_TRUE(std::isnan(level_inclination_degrees(1.0, 0.0, -kInf))) << "not 90";
}

TEST(LevelInclination, ComputeSampleCarriesIt) {
    RawSample raw;
    raw.counts = {200, 0, -200};
    const CompassSample s = compute_sample(raw, CompassSettings{}, 1);
    EXPECT_NEAR(s.inclination_deg, 45.0, 1e-12);
    raw.saturated = true;
    EXPECT_TRUE(std::isnan(compute_sample(raw, CompassSettings{}, 1).inclination_deg));
}

// --- the monitor ----------------------------------------------------------------------------

FieldReference model_reference() { return {50.0, 65.0, "the World Magnetic Model"}; }

DisturbanceLimits limits(std::uint64_t hold_usec = 1000 * kMs) {
    DisturbanceLimits l;
    l.hold_usec = hold_usec;
    return l;
}

// Feeds a constant field every 100 ms from `from` for `duration`; the time after the last.
std::uint64_t feed(DisturbanceMonitor& m, std::uint64_t from, std::uint64_t duration, double strength,
                   double inclination) {
    std::uint64_t t = from;
    for (; t < from + duration; t += 100 * kMs) m.observe(t, strength, inclination);
    return t;
}

TEST(Disturbance, DefaultLimitsAreTenPercentAndTheMatchingAngle) {
    const DisturbanceLimits l;
    EXPECT_EQ(l.strength_percent, 10.0);
    EXPECT_NEAR(l.inclination_deg, 5.7106, 1e-4) << "atan(0.1): a 10 % field at right angles";
    EXPECT_EQ(l.hold_usec, 1'000'000u);
    EXPECT_EQ(l.leave_share, 0.8);
    EXPECT_NEAR(default_inclination_limit_deg(25.0), 14.036, 1e-3);
    EXPECT_TRUE(std::isinf(default_inclination_limit_deg(kInf)));
}

TEST(Disturbance, NoReferenceJudgesNothing) {
    DisturbanceMonitor m(limits());
    EXPECT_FALSE(m.judging());
    feed(m, 0, 5000 * kMs, 500.0, 0.0);
    EXPECT_FALSE(m.disturbed());
    EXPECT_TRUE(std::isnan(m.departure().strength_percent));
    EXPECT_TRUE(std::isnan(m.departure().inclination_change_deg));
}

// A reference strength of 0 is no reference: no percentage is made of it (a division by zero).
TEST(Disturbance, AZeroReferenceStrengthIsNotJudged) {
    DisturbanceMonitor m(limits());
    m.set_reference({0.0, std::nullopt, "the calibration"});
    feed(m, 0, 5000 * kMs, 50.0, 0.0);
    EXPECT_TRUE(std::isnan(m.departure().strength_percent));
    EXPECT_FALSE(m.disturbed());
    // Any strength above 0 is one, however small: a departure is a share of it.
    DisturbanceMonitor weak(limits(0));
    weak.set_reference({0.5, std::nullopt, "the calibration"});
    EXPECT_TRUE(weak.observe(0, 0.6, 0.0));
    EXPECT_NEAR(weak.departure().strength_percent, 20.0, 1e-12);
}

TEST(Disturbance, EntersOnlyAfterTheDepartureLastsTheHoldTime) {
    DisturbanceMonitor m(limits(1000 * kMs));
    m.set_reference(model_reference());
    EXPECT_FALSE(m.observe(0, 50.0, 65.0));
    EXPECT_NEAR(m.departure().strength_percent, 0.0, 1e-12);
    EXPECT_FALSE(m.observe(100 * kMs, 56.0, 65.0)) << "12 % above: departing, not yet disturbed";
    EXPECT_NEAR(m.departure().strength_percent, 12.0, 1e-9);
    EXPECT_FALSE(m.observe(1099 * kMs, 56.0, 65.0));
    EXPECT_FALSE(m.disturbed());
    EXPECT_TRUE(m.observe(1100 * kMs, 56.0, 65.0)) << "one hold time after the first departing sample";
    EXPECT_TRUE(m.disturbed());
    EXPECT_THAT(m.detail(), HasSubstr("the field is 56.0 uT, 12.0 % above the 50.0 uT expected from the World "
                                      "Magnetic Model"));
    EXPECT_THAT(m.detail(), HasSubstr("its inclination is 65.0 deg, 0.0 deg off the expected 65.0 deg"));
    EXPECT_THAT(m.detail(), HasSubstr("(limits 10.0 % and 5.7 deg)"));
}

// Only the inclination departs: the strength's part still says where it stands (none off).
TEST(Disturbance, AnInclinationAloneDepartingIsDescribedWithTheStrengthOnTarget) {
    DisturbanceMonitor m(limits(1000 * kMs));
    m.set_reference(model_reference());
    feed(m, 0, 1200 * kMs, 50.0, 75.0);
    ASSERT_TRUE(m.disturbed());
    EXPECT_THAT(m.detail(), HasSubstr("the field is 50.0 uT, 0.0 % above the 50.0 uT expected from the World "
                                      "Magnetic Model; its inclination is 75.0 deg, 10.0 deg off the expected 65.0 deg"));
}

// The second counts from the last description, not from the clock's zero: disturbed at 1.0 s
// (TheDetailIsRefreshedAtMostOnceASecond starts at 0, where the two cannot be told apart).
TEST(Disturbance, TheDetailsSecondCountsFromItsLastDescription) {
    DisturbanceMonitor m(limits(1000 * kMs));
    m.set_reference(model_reference());
    const std::uint64_t t = feed(m, 0, 1200 * kMs, 56.0, 65.0);  // disturbed at 1.0 s, described
    ASSERT_TRUE(m.disturbed());
    EXPECT_FALSE(m.observe(t, 60.0, 65.0));
    EXPECT_THAT(m.detail(), HasSubstr("the field is 56.0 uT")) << "0.2 s after the description";
    EXPECT_FALSE(m.observe(1900 * kMs, 61.0, 65.0));
    EXPECT_THAT(m.detail(), HasSubstr("the field is 56.0 uT")) << "0.9 s after";
    EXPECT_FALSE(m.observe(2000 * kMs, 62.0, 65.0));
    EXPECT_THAT(m.detail(), HasSubstr("the field is 62.0 uT")) << "a second after";
    EXPECT_FALSE(m.observe(2500 * kMs, 63.0, 65.0));
    EXPECT_THAT(m.detail(), HasSubstr("the field is 62.0 uT")) << "and again not before the next second";
}

TEST(Disturbance, ABriefReturnRestartsTheHold) {
    DisturbanceMonitor m(limits(1000 * kMs));
    m.set_reference(model_reference());
    std::uint64_t t = feed(m, 0, 900 * kMs, 40.0, 65.0);  // 20 % below
    m.observe(t, 50.0, 65.0);                             // one good sample
    t = feed(m, t + 100 * kMs, 900 * kMs, 40.0, 65.0);
    EXPECT_FALSE(m.disturbed()) << "never 1 s of departing samples in a row";
    feed(m, t, 200 * kMs, 40.0, 65.0);
    EXPECT_TRUE(m.disturbed());
    EXPECT_THAT(m.detail(), HasSubstr("20.0 % below"));
}

TEST(Disturbance, LeavesAfterTheHoldOnceBackWellWithinTheLimit) {
    DisturbanceMonitor m(limits(1000 * kMs));
    m.set_reference(model_reference());
    std::uint64_t t = feed(m, 0, 1200 * kMs, 60.0, 65.0);
    ASSERT_TRUE(m.disturbed());
    // 9 % above: under the limit but over 0.8 of it: hysteresis, still disturbed however long.
    t = feed(m, t, 10'000 * kMs, 54.5, 65.0);
    EXPECT_TRUE(m.disturbed()) << "between 8 % and 10 % nothing changes";
    // 7 % above: back within; leaves one hold time later.
    EXPECT_FALSE(m.observe(t, 53.5, 65.0));
    EXPECT_FALSE(m.observe(t + 999 * kMs, 53.5, 65.0));
    EXPECT_TRUE(m.disturbed());
    EXPECT_TRUE(m.observe(t + 1000 * kMs, 53.5, 65.0));
    EXPECT_FALSE(m.disturbed());
    EXPECT_EQ(m.detail(), "");
}

TEST(Disturbance, AFieldAtTheLimitDoesNotFlap) {
    DisturbanceMonitor m(limits(500 * kMs));
    m.set_reference(model_reference());
    // Noise of +-1.5 % around 10 % above the expected: about half of the samples depart.
    const auto noisy = [](std::uint64_t i) { return 50.0 * (1.10 + ((i * 2) % 13 / 12.0 * 3.0 - 1.5) / 100.0); };
    int changes = 0;
    for (std::uint64_t i = 0; i < 1000; ++i) changes += m.observe(i * 50 * kMs, noisy(i), 65.0) ? 1 : 0;
    EXPECT_EQ(changes, 0) << "never half a second of departing samples in a row";
    // A clear departure enters; the same noise afterwards never gets under 8 %: it stays.
    std::uint64_t t = feed(m, 50'000 * kMs, 1000 * kMs, 57.5, 65.0);
    ASSERT_TRUE(m.disturbed());
    for (std::uint64_t i = 0; i < 1000; ++i) changes += m.observe(t + i * 50 * kMs, noisy(i), 65.0) ? 1 : 0;
    EXPECT_TRUE(m.disturbed());
    EXPECT_EQ(changes, 0);
}

// A part is described only when both the reference and the sample have it: with the strength
// expected but no strength measured (NaN), only the inclination is told.
TEST(Disturbance, TheDescriptionTellsOnlyWhatBothTheReferenceAndTheSampleHave) {
    FieldReference reference;
    reference.strength_ut = 50.0;
    reference.inclination_deg = 65.0;
    const auto expect_only = [&](const FieldDeparture& departure, const std::string& told, const std::string& untold) {
        const std::string text = describe_disturbance(departure, reference, DisturbanceLimits{});
        EXPECT_THAT(text, HasSubstr(told));
        EXPECT_THAT(text, Not(HasSubstr(untold))) << text;
        EXPECT_THAT(text, Not(HasSubstr("nan"))) << text;
    };
    FieldDeparture inclination_only;
    inclination_only.inclination_deg = 72.0;
    inclination_only.inclination_change_deg = 7.0;
    expect_only(inclination_only, "its inclination is 72.0 deg, 7.0 deg off the expected 65.0 deg", "the field is");
    // And the other way round: the inclination expected, none measured (no gravity known).
    FieldDeparture strength_only;
    strength_only.strength_ut = 57.5;
    strength_only.strength_percent = 15.0;
    expect_only(strength_only, "the field is 57.5 uT, 15.0 % above the 50.0 uT expected", "inclination is");
}

TEST(Disturbance, InclinationAloneDisturbsAndIsJudgedOnlyWithAReference) {
    DisturbanceMonitor m(limits(0));
    m.set_reference(model_reference());
    EXPECT_TRUE(m.observe(0, 50.0, 72.0)) << "7 deg off 65, limit 5.7; hold 0 enters at once";
    EXPECT_NEAR(m.departure().inclination_change_deg, 7.0, 1e-12);
    EXPECT_THAT(m.detail(), HasSubstr("its inclination is 72.0 deg, 7.0 deg off the expected 65.0 deg"));
    EXPECT_FALSE(m.observe(1, 50.0, 60.0)) << "5 deg off: over 0.8 * 5.71 = 4.57, not back";
    EXPECT_TRUE(m.observe(2, 50.0, 61.0)) << "4 deg off: back (hold 0)";

    DisturbanceMonitor strength_only(limits(0));
    strength_only.set_reference({50.0, std::nullopt, "the calibration"});
    EXPECT_FALSE(strength_only.observe(0, 50.0, 20.0)) << "no expected inclination: not judged";
    EXPECT_TRUE(std::isnan(strength_only.departure().inclination_change_deg));
    EXPECT_TRUE(strength_only.observe(1, 40.0, 20.0));
    EXPECT_THAT(strength_only.detail(), HasSubstr("expected from the calibration"));
    EXPECT_THAT(strength_only.detail(), ::testing::Not(HasSubstr("inclination is")));
}

TEST(Disturbance, LimitsCanBeOff) {
    DisturbanceLimits l = limits(0);
    l.inclination_deg = kInf;
    DisturbanceMonitor m(l);
    m.set_reference(model_reference());
    EXPECT_FALSE(m.observe(0, 50.0, 10.0)) << "inclination off";
    EXPECT_TRUE(m.observe(1, 70.0, 10.0));
    EXPECT_THAT(m.detail(), HasSubstr("(limits 10.0 % and off)"));
}

TEST(Disturbance, ResetForgetsAndANewReferenceKeepsTheTimers) {
    DisturbanceMonitor m(limits(1000 * kMs));
    m.set_reference(model_reference());
    feed(m, 0, 1200 * kMs, 60.0, 65.0);
    ASSERT_TRUE(m.disturbed());
    m.reset();  // a saturated sample, a lost device
    EXPECT_FALSE(m.disturbed());
    EXPECT_TRUE(std::isnan(m.departure().strength_percent));
    EXPECT_FALSE(m.observe(2000 * kMs, 60.0, 65.0)) << "the hold starts again";

    m.set_reference({60.0, 65.0, "the World Magnetic Model"});  // the model's next day, say
    EXPECT_FALSE(m.observe(2100 * kMs, 60.0, 65.0));
    EXPECT_NEAR(m.departure().strength_percent, 0.0, 1e-12);

    m.set_reference({});  // nothing to judge against: reset
    EXPECT_FALSE(m.judging());
    EXPECT_FALSE(m.disturbed());
}

// A new reference (the model's next day) keeps a disturbance the field still shows; no
// reference at all ends it, as nothing can be judged.
TEST(Disturbance, ANewReferenceKeepsADisturbanceAndNoReferenceEndsIt) {
    DisturbanceMonitor m(limits(1000 * kMs));
    m.set_reference(model_reference());
    feed(m, 0, 1200 * kMs, 60.0, 65.0);
    ASSERT_TRUE(m.disturbed());
    m.set_reference({50.5, 65.0, "the World Magnetic Model"});
    EXPECT_TRUE(m.disturbed()) << "60 uT is still 19 % off";
    EXPECT_FALSE(m.detail().empty());
    m.set_reference({});
    EXPECT_FALSE(m.disturbed());
    EXPECT_TRUE(std::isnan(m.departure().strength_percent));
}

TEST(Disturbance, TheDetailIsRefreshedAtMostOnceASecond) {
    DisturbanceMonitor m(limits(0));
    m.set_reference(model_reference());
    m.observe(0, 60.0, 65.0);
    const std::string first = m.detail();
    EXPECT_THAT(first, HasSubstr("60.0 uT, 20.0 %"));
    m.observe(500 * kMs, 70.0, 65.0);
    EXPECT_EQ(m.detail(), first) << "the words do not change with every sample";
    EXPECT_NEAR(m.departure().strength_percent, 40.0, 1e-9) << "the figures do";
    m.observe(1000 * kMs, 70.0, 65.0);
    EXPECT_THAT(m.detail(), HasSubstr("70.0 uT, 40.0 % above"));
}

}  // namespace
}  // namespace magcald
