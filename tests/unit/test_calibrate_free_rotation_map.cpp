// The free rotation's map as a person reads it: it shows only directions the readings reach
// (its figure is the one Enter's refusal names), and it says which way to turn next.
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/cli/calibrate_terminal.hpp"
#include "magcald/core/rotation.hpp"
#include "magcald/core/sphere_coverage.hpp"
#include "magcald/core/units.hpp"
#include "magcald/sim/guided_hand.hpp"
#include "magcald/sim/sensor_model.hpp"

#include "test_free_rotation_support.hpp"
#include "test_procedure_support.hpp"

#include <fmt/core.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <regex>

namespace magcald::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

ProcedureOptions ellipsoid_options() {
    ProcedureOptions options;
    options.method = CalibrationMethod::Ellipsoid;
    return options;
}

RawReading reading_of(sim::SensorModel& model) { return {model.sample_counts(), false, std::nullopt}; }

// The number in "cover only N % of the direction sphere", or -1.
int refused_coverage_percent(const std::string& message) {
    std::smatch match;
    static const std::regex kCover("cover only ([0-9]+) % of the direction sphere");
    return std::regex_search(message, match, kCover) ? std::stoi(match[1]) : -1;
}

TEST(FreeRotationMap, ASensorHeldStillFillsNoCellAndSaysWhy) {
    sim::SensorModel model = test::random_sensor_model(3);
    model.set_orientation(sim::level_orientation(30.0));
    Procedure procedure(ellipsoid_options());
    procedure.press(Key::Take);
    for (int i = 0; i < 1300; ++i) procedure.feed(reading_of(model));  // 17 s at 75 Hz, as the issue saw
    EXPECT_EQ(procedure.phase(), Phase::Rotating);
    EXPECT_EQ(procedure.free_coverage(), 0.0) << "noise about one point is no direction";
    EXPECT_FALSE(procedure.free_map_ready());
    EXPECT_LT(procedure.free_spread_ut(), 1.0);
    const std::string status = status_line(procedure);
    EXPECT_THAT(status, HasSubstr("map: not yet (turn it: the readings have hardly moved)"));
    EXPECT_THAT(status, HasSubstr("sphere covered [....................]   0 %"));
    EXPECT_THAT(status, Not(HasSubstr("#")));
    procedure.press(Key::Take);
    const auto notices = procedure.take_notices();
    ASSERT_EQ(notices.size(), 1u);
    EXPECT_EQ(notices[0].kind, Notice::Kind::NotYet);
    EXPECT_THAT(notices[0].message, HasSubstr("Not yet: the readings have hardly moved"));
}

// A hand that turns the sensor through less than half of the directions (those with the
// field's body z below -0.2): at every trial fit the map's cells are cells the true directions reach,
// and Enter's refusal names the map's own figure.
TEST(FreeRotationMap, TheMapCountsOnlyCellsTheReadingsReachAndTheRefusalNamesItsFigure) {
    for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
        sim::SensorModel model = test::random_sensor_model(seed);
        std::mt19937_64 rng(seed);
        Procedure procedure(ellipsoid_options());
        procedure.press(Key::Take);
        std::array<bool, kSphereCellCount> reached{};
        int checked = 0;
        for (int i = 0; i < 900; ++i) {
            do {
                model.set_orientation(test::random_orientation(rng));
            } while (model.body_field_ut().normalized().z() > -0.2);
            reached[static_cast<std::size_t>(sphere_cell_of(model.body_field_ut()))] = true;
            procedure.feed(reading_of(model));
            if (!procedure.free_map_ready()) continue;
            // A cell counted must hold, or border, a true direction: the sensor's own errors
            // (a few percent) move a direction by a few degrees, under a cell's 20.
            for (int cell = 0; cell < kSphereCellCount; ++cell) {
                if (!procedure.free_cells()[static_cast<std::size_t>(cell)]) continue;
                bool near = false;
                for (int other = 0; other < kSphereCellCount && !near; ++other)
                    near = reached[static_cast<std::size_t>(other)] &&
                           sphere_cell_centre(cell).dot(sphere_cell_centre(other)) > std::cos(30.0 * kDegToRad);
                ASSERT_TRUE(near) << "seed " << seed << ": cell " << cell << " counted, no reading near it";
            }
            ++checked;
        }
        EXPECT_GT(checked, 600) << "the map shows directions soon after the readings spread";
        EXPECT_LT(procedure.free_coverage(), 0.6) << "two fifths of the sphere, and the cells along its edge";
        procedure.press(Key::Take);
        const auto notices = procedure.take_notices();
        ASSERT_EQ(notices.size(), 1u);
        EXPECT_EQ(refused_coverage_percent(notices[0].message),
                  static_cast<int>(std::lround(100.0 * procedure.free_coverage())))
            << notices[0].message;
        EXPECT_THAT(status_line(procedure), HasSubstr(fmt::format("{:3.0f} %", 100.0 * procedure.free_coverage())));
    }
}

TEST(FreeRotationMap, TheRowsAreLabelledWithThePoseThatShowsThem) {
    std::array<bool, kSphereCellCount> cells{};
    const std::string north = sphere_map(cells, 65.0);
    EXPECT_THAT(north.substr(0, north.find('\n')), HasSubstr("upside down"));
    EXPECT_THAT(north.substr(north.rfind('\n', north.size() - 2) + 1), HasSubstr("level"));
    const std::string south = sphere_map(cells, -65.0);
    EXPECT_THAT(south.substr(0, south.find('\n')), HasSubstr("level"));
    EXPECT_THAT(south.substr(south.rfind('\n', south.size() - 2) + 1), HasSubstr("upside down"));
}

TEST(TurnWords, NameTheSideToPointDownUpOrNorth) {
    const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(), z = Eigen::Vector3d::UnitZ();
    EXPECT_THAT(turn_words(-z, 65.0), HasSubstr("level, the right way up (-Z down)"));
    EXPECT_THAT(turn_words(z, 65.0), HasSubstr("upside down (+Z down)"));
    EXPECT_THAT(turn_words(x, 65.0), HasSubstr("nose down (+X down)"));
    EXPECT_THAT(turn_words(-x, 65.0), HasSubstr("nose up (-X down)"));
    EXPECT_THAT(turn_words(y, 65.0), HasSubstr("on its left side (+Y down)"));
    EXPECT_THAT(turn_words(-y, 65.0), HasSubstr("on its right side (-Y down)"));
    // South of the magnetic equator the field rises: the opposite side goes down.
    EXPECT_THAT(turn_words(-z, -65.0), HasSubstr("upside down (+Z down)"));
    EXPECT_THAT(turn_words(x, -65.0), HasSubstr("nose up (-X down)"));
    // Near the equator the field is nearly level: the side points north.
    EXPECT_THAT(turn_words(x, 20.0), HasSubstr("so that its nose (+X) points to magnetic north, and round about that line"));
    EXPECT_THAT(turn_words((x + y).normalized(), 65.0), HasSubstr("on an edge: its nose and left side both down (+X +Y)"));
    EXPECT_THAT(turn_words((x - y + z).normalized(), 65.0),
                HasSubstr("on a corner: its nose, right side and top all down (+X -Y +Z)"));
}

TEST(TurnWords, TheAimIsWhatTheWordsSay) {
    // Pointing the named side where the words say puts the field along the asked direction.
    sim::WorldField field{50.0, 65.0};
    for (const Eigen::Vector3d& asked : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1)}) {
        for (double dip : {65.0, -65.0}) {
            field.inclination_deg = dip;
            const sim::HandAim aim = turn_aim(asked, dip);
            const Eigen::Quaterniond pose = rotation_between(aim.body_axis, aim.world_direction);
            const Eigen::Vector3d body_field = pose.conjugate() * field.vector_ut().normalized();
            EXPECT_GT(body_field.dot(asked), std::cos(26.0 * kDegToRad)) << "dip " << dip << " asked " << asked.transpose();
        }
    }
}

TEST(LargestEmptyRegion, NamesTheSideWhoseCapIsEmpty) {
    std::array<bool, kSphereCellCount> cells{};
    cells.fill(true);
    EXPECT_FALSE(largest_empty_region(cells));
    for (int cell = 0; cell < kSphereCellCount; ++cell)
        if (sphere_cell_centre(cell).x() > 0.7) cells[static_cast<std::size_t>(cell)] = false;
    const auto region = largest_empty_region(cells);
    ASSERT_TRUE(region);
    EXPECT_NEAR(region->direction.x(), 1.0, 1e-12);
    EXPECT_EQ(region->named_axes, 1);
    EXPECT_GT(region->empty_cells, 0);
}

// One empty cell, 20 degrees from +x toward +y: within 40 degrees of the side +x and of the
// edge +x+y alike. On the tie the side is named (fewer axes to turn to), whichever comes later.
TEST(LargestEmptyRegion, OnATieTheSideIsNamedBeforeAnEdge) {
    std::array<bool, kSphereCellCount> cells{};
    cells.fill(true);
    const Eigen::Vector3d aim(std::cos(20.0 * kDegToRad), std::sin(20.0 * kDegToRad), 0.0);
    int nearest = 0;
    for (int cell = 1; cell < kSphereCellCount; ++cell)
        if (sphere_cell_centre(cell).dot(aim) > sphere_cell_centre(nearest).dot(aim)) nearest = cell;
    cells[static_cast<std::size_t>(nearest)] = false;
    const Eigen::Vector3d edge = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
    ASSERT_GT(sphere_cell_centre(nearest).dot(edge), std::cos(kEmptyRegionRadiusDeg * kDegToRad));
    ASSERT_GT(sphere_cell_centre(nearest).x(), std::cos(kEmptyRegionRadiusDeg * kDegToRad));
    const auto region = largest_empty_region(cells);
    ASSERT_TRUE(region);
    EXPECT_EQ(region->empty_cells, 1);
    EXPECT_EQ(region->named_axes, 1);
    EXPECT_NEAR(region->direction.x(), 1.0, 1e-12);
}

// Readings (75 a second) until a person who does what the map's "next:" says, re-reading it
// every 1.5 s, has the free rotation end by itself; -1 if it has not after `limit`.
int readings_until_done(std::uint64_t seed, double dip_deg, int limit) {
    sim::SensorModel model(sim::WorldField{50.0, dip_deg}, [&] {
        std::mt19937_64 rng(seed);
        return sim::random_sensor(sim::RandomSensorSpec{}, rng);
    }(), 1090.0, seed);
    sim::GuidedHand hand(sim::GuidedHandOptions{}, seed);
    Procedure procedure(ellipsoid_options());
    procedure.press(Key::Take);
    for (int i = 0; i < limit; ++i) {
        if (i % 112 == 0) {
            const auto region = procedure.free_next_turn();
            hand.aim(region ? std::optional(turn_aim(region->direction, procedure.free_dip_deg())) : std::nullopt);
        }
        model.set_orientation(hand.next());
        procedure.feed(reading_of(model));
        if (procedure.phase() == Phase::Review) return i + 1;
    }
    return -1;
}

// One case a hemisphere, so ctest runs them side by side (a sanitizer build fits slowly).
class FreeRotationGuidance : public ::testing::TestWithParam<double> {};

TEST_P(FreeRotationGuidance, APersonFollowingTheNamedTurnsFinishesWithinTheMinuteAndAHalfPromised) {
    // bench/free_rotation_guidance measures the spread over many people; this is its promise.
    const double dip = GetParam();
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const int readings = readings_until_done(seed, dip, 90 * 75);
        EXPECT_GT(readings, 0) << "seed " << seed << " dip " << dip << ": not done in 90 s";
    }
}

INSTANTIATE_TEST_SUITE_P(Dips, FreeRotationGuidance, ::testing::Values(65.0, -65.0),
                         [](const ::testing::TestParamInfo<double>& info) {
                             return info.param > 0 ? std::string("North65") : std::string("South65");
                         });

}  // namespace
}  // namespace magcald::cli
