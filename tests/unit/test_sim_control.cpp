// The simulator's text control channel.
#include "magcald/chip/hmc5883l.hpp"
#include "magcald/core/error.hpp"
#include "magcald/sim/sim_control.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

class SimControlTest : public ::testing::Test {
protected:
    SimControlTest() : sim(SensorModel({50, 65}, {}, 1090, 7), [this] { return now; }), control(sim) {}

    void advance(std::chrono::nanoseconds d) { now += d; }
    double heading() { return sim.truth().heading_deg; }

    std::chrono::nanoseconds now{0};
    SimHmc5883l sim;
    SimController control;
};

TEST_F(SimControlTest, HeadingFaceTiltAndSpinMoveTheBody) {
    control.apply("heading 120");
    EXPECT_NEAR(heading(), 120, 1e-9);
    EXPECT_NEAR(sim.truth().body_field_ut.z(), (WorldField{50, 65}).vertical_ut(), 1e-9);

    control.apply("face +x 90  # x up");
    const Eigen::Vector3d up = sim.truth().orientation * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(up.z(), 1.0, 1e-9);

    control.apply("heading 0");
    control.apply("spin 6");
    advance(10s);
    EXPECT_NEAR(heading(), 60, 1e-6);
    control.apply("spin 0");
    advance(10s);
    EXPECT_NEAR(heading(), 60, 1e-6) << "spin 0 holds the pose reached";

    control.apply("tilt 10 0");
    const Eigen::Vector3d z = sim.truth().orientation * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(std::acos(z.z()) * 180 / M_PI, 10, 1e-6);
    control.apply("heading 5");
    EXPECT_NEAR((sim.truth().orientation * Eigen::Vector3d::UnitZ()).z(), 1.0, 1e-12) << "heading clears tilt";
}

TEST_F(SimControlTest, FaultsUnplugChipIdAndSaturation) {
    control.apply("fault eremoteio 1");
    std::array<std::uint8_t, 3> id{};
    try {
        sim.read_registers(0x0A, id);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
    }
    sim.read_registers(0x0A, id);
    control.apply("fault 110 1");
    EXPECT_THROW(sim.read_registers(0x0A, id), i2c::BusError);

    control.apply("unplug");
    EXPECT_FALSE(sim.plugged());
    control.apply("replug");
    EXPECT_TRUE(sim.plugged());

    control.apply("chip qmc5883l");
    EXPECT_EQ(sim.id(), SimHmc5883l::kQmcId);
    control.apply("id 48 34 34");
    EXPECT_EQ(sim.id(), (std::array<std::uint8_t, 3>{'H', '4', '4'}));
    control.apply("chip hmc5883l");
    EXPECT_EQ(sim.id(), SimHmc5883l::kHmcId);

    control.apply("saturate on");
    sim.write_register(0x02, 0x01);
    advance(10ms);
    std::array<std::uint8_t, 2> x{};
    sim.read_registers(0x03, x);
    EXPECT_EQ(x, (std::array<std::uint8_t, 2>{0xF0, 0x00}));
}

// Where a body axis points in the world (x north, y west, z up).
Eigen::Vector3d world_of(const SimHmc5883l& sim, const Eigen::Vector3d& body_axis) {
    return sim.truth().orientation * body_axis;
}

TEST_F(SimControlTest, OrientPutsTheBodyAtAnyRollPitchAndYaw) {
    control.apply("orient 0 0 30");
    EXPECT_NEAR(heading(), 30, 1e-9) << "no roll or pitch: a level body at heading YAW";
    EXPECT_NEAR(world_of(sim, Eigen::Vector3d::UnitZ()).z(), 1.0, 1e-12);

    control.apply("orient 0 40 90");  // facing east, nose 40 degrees up
    const Eigen::Vector3d nose = world_of(sim, Eigen::Vector3d::UnitX());
    EXPECT_NEAR(nose.z(), std::sin(40 * M_PI / 180), 1e-12);
    EXPECT_NEAR(nose.y(), -std::cos(40 * M_PI / 180), 1e-12) << "east is world -y";

    control.apply("orient 25 0 0");  // facing north, right side 25 degrees down
    const Eigen::Vector3d left = world_of(sim, Eigen::Vector3d::UnitY());
    EXPECT_NEAR(left.z(), std::sin(25 * M_PI / 180), 1e-12);
    EXPECT_NEAR(world_of(sim, Eigen::Vector3d::UnitX()).x(), 1.0, 1e-12);

    // The field the sensor sees follows: the world field in the body frame.
    control.apply("orient -70 130 200");
    const Eigen::Vector3d expected = sim.truth().orientation.conjugate() * (WorldField{50, 65}).vector_ut();
    EXPECT_LT((sim.truth().body_field_ut - expected).norm(), 1e-9);

    control.apply("spin 10");  // from an orientation, a spin turns it about the vertical
    const Eigen::Vector3d up_before = world_of(sim, Eigen::Vector3d::UnitZ());
    const double heading_before = heading();
    advance(3s);
    const Eigen::Vector3d up_after = world_of(sim, Eigen::Vector3d::UnitZ());
    EXPECT_NEAR(up_after.z(), up_before.z(), 1e-9) << "every body axis keeps its height";
    EXPECT_NEAR(std::remainder(std::atan2(up_after.y(), up_after.x()) - std::atan2(up_before.y(), up_before.x()), 2 * M_PI),
                -30 * M_PI / 180, 1e-9)
        << "and turns 30 degrees clockwise seen from above";
    EXPECT_NEAR(std::remainder(heading() - heading_before, 360.0), 30, 1e-6);

    control.apply("face +z 0");
    EXPECT_NEAR(world_of(sim, Eigen::Vector3d::UnitZ()).z(), 1.0, 1e-12) << "face leaves the orientation";
}

TEST_F(SimControlTest, FieldChangesTheWorldField) {
    control.apply("field 30 0");
    EXPECT_NEAR(sim.model().field().horizontal_ut(), 30, 1e-9);
}

TEST_F(SimControlTest, BadLinesSayWhatIsWrong) {
    auto message = [&](const char* line) {
        try {
            control.apply(line);
        } catch (const ParseError& error) {
            return std::string(error.what());
        }
        return std::string("(accepted)");
    };
    EXPECT_THAT(message("wobble 3"), HasSubstr("unknown command \"wobble\""));
    EXPECT_THAT(message("heading north"), HasSubstr("the heading must be a number, not \"north\""));
    EXPECT_THAT(message("face +w"), HasSubstr("+x -x +y -y +z -z"));
    EXPECT_THAT(message("fault eio"), HasSubstr("usage: fault ERR N"));
    EXPECT_THAT(message("fault eboom 2"), HasSubstr("eboom"));
    EXPECT_THAT(message("saturate maybe"), HasSubstr("on or off"));
    EXPECT_THAT(message("id 48 34 zz"), HasSubstr("\"zz\""));
    EXPECT_THAT(message("orient 10 20"), HasSubstr("usage: orient ROLL PITCH YAW"));
    EXPECT_THAT(message("orient 10 up 0"), HasSubstr("PITCH must be a number, not \"up\""));
    EXPECT_THAT(message("orient 0 0 inf"), HasSubstr("finite"));
    EXPECT_EQ(message("   # only a comment"), "(accepted)");
}

}  // namespace
}  // namespace magcald::sim
