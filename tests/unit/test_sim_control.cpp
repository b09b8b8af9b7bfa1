// The simulator's text control channel, the control file, the demo sim and open_i2c_device.
#include "magcald/chip/hmc5883l.hpp"
#include "magcald/core/error.hpp"
#include "magcald/io/device_opener.hpp"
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
    EXPECT_EQ(message("   # only a comment"), "(accepted)");
}

TEST(ControlFile, ReadsAPlainFileIncrementallyAndWaitsForAMissingOne) {
    const std::string path = ::testing::TempDir() + "magcald_sim_control_" + std::to_string(::getpid());
    ::unlink(path.c_str());
    ControlFile file(path);
    EXPECT_TRUE(file.poll().empty());
    std::ofstream out(path);
    out << "heading 10\nspin" << std::flush;
    EXPECT_EQ(file.poll(), std::vector<std::string>{"heading 10"});
    out << " 3\n" << std::flush;
    EXPECT_EQ(file.poll(), std::vector<std::string>{"spin 3"});
    EXPECT_TRUE(file.poll().empty());
    ::unlink(path.c_str());
}

TEST(ControlFile, ReadsAFifoWithoutBlocking) {
    const std::string path = ::testing::TempDir() + "magcald_sim_fifo_" + std::to_string(::getpid());
    ::unlink(path.c_str());
    ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
    ControlFile file(path);
    EXPECT_TRUE(file.poll().empty()) << "no writer yet: must not block";
    {
        std::ofstream writer(path);
        writer << "unplug\n" << std::flush;
        EXPECT_EQ(file.poll(), std::vector<std::string>{"unplug"});
    }
    EXPECT_TRUE(file.poll().empty()) << "writer gone: must not block";
    ::unlink(path.c_str());
}

TEST(DemoSim, IsSeededTurnsAndAppliesTheControlFileBeforeEachTransaction) {
    const std::string path = ::testing::TempDir() + "magcald_demo_control_" + std::to_string(::getpid());
    { std::ofstream(path) << ""; }
    std::chrono::nanoseconds now{0};
    DemoOptions options;
    options.seed = 99;
    options.control_path = path;
    options.clock = [&] { return now; };
    auto sim = make_demo_sim(options);
    EXPECT_THAT(sim->description(), HasSubstr("seed 99"));
    const double start = sim->truth().heading_deg;
    now += 5s;
    EXPECT_NEAR(std::remainder(sim->truth().heading_deg - start - 30.0, 360.0), 0, 1e-6) << "6 deg/s";

    auto again = make_demo_sim(options);
    EXPECT_EQ(sim->model().errors().offset_ut, again->model().errors().offset_ut) << "same seed, same sensor";
    options.seed = 100;
    EXPECT_NE(make_demo_sim(options)->model().errors().offset_ut, sim->model().errors().offset_ut);

    { std::ofstream(path, std::ios::app) << "chip qmc5883l\n"; }
    EXPECT_FALSE(chip::Hmc5883l::probe(*sim).has_value()) << "the command applied before the probe's read";
    ::unlink(path.c_str());
}

TEST(DemoSim, SeedComesFromTheEnvironment) {
    ::setenv("MAGCALD_SIM_SEED", "1234", 1);
    ::setenv("MAGCALD_SIM_CONTROL", "/tmp/somewhere", 1);
    const auto options = demo_options_from_environment();
    EXPECT_EQ(options.seed, 1234u);
    EXPECT_EQ(options.control_path, std::optional<std::string>("/tmp/somewhere"));
    ::setenv("MAGCALD_SIM_SEED", "12x", 1);
    EXPECT_THROW(demo_options_from_environment(), ParseError);
    ::unsetenv("MAGCALD_SIM_SEED");
    ::unsetenv("MAGCALD_SIM_CONTROL");
}

// The error sizes of the demo's sensor from MAGCALD_SIM_SENSOR; what is not named keeps its default.
TEST(DemoSim, SensorErrorSizesComeFromTheEnvironment) {
    ::setenv("MAGCALD_SIM_SENSOR", " gain_mismatch=0, soft_iron = 0,noise_counts=0.5,", 1);
    const auto options = demo_options_from_environment();
    ::unsetenv("MAGCALD_SIM_SENSOR");
    const RandomSensorSpec defaults;
    EXPECT_EQ(options.sensor.gain_mismatch, 0.0);
    EXPECT_EQ(options.sensor.soft_iron, 0.0);
    EXPECT_EQ(options.sensor.noise_counts, 0.5);
    EXPECT_EQ(options.sensor.nonorthogonality_deg, defaults.nonorthogonality_deg);
    EXPECT_EQ(options.sensor.mount_error_deg, defaults.mount_error_deg);
    EXPECT_EQ(options.sensor.offset_counts, defaults.offset_counts);

    ::setenv("MAGCALD_SIM_SENSOR", "nonorthogonality_deg=3,mount_error_deg=0.5,offset_counts=20", 1);
    const auto more = demo_options_from_environment();
    ::unsetenv("MAGCALD_SIM_SENSOR");
    EXPECT_EQ(more.sensor.nonorthogonality_deg, 3.0);
    EXPECT_EQ(more.sensor.mount_error_deg, 0.5);
    EXPECT_EQ(more.sensor.offset_counts, 20.0);
    EXPECT_EQ(more.sensor.gain_mismatch, defaults.gain_mismatch);
}

TEST(DemoSim, WithoutGainMismatchAndSoftIronTheSensorKeepsOnlyItsOtherErrors) {
    DemoOptions options;
    options.seed = 5;
    options.sensor.gain_mismatch = 0;
    options.sensor.soft_iron = 0;
    options.sensor.mount_error_deg = 0;
    options.sensor.offset_counts = 0;
    options.sensor.noise_counts = 0;
    const auto skewed = make_demo_sim(options)->model().errors();
    EXPECT_EQ(skewed.offset_ut, Eigen::Vector3d::Zero());
    EXPECT_EQ(skewed.noise_counts, 0.0);
    // Only non-orthogonality is left: every sensing axis still has unit gain, X is the reference.
    EXPECT_NEAR((skewed.distortion.rowwise().norm() - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff(), 0, 1e-12);
    EXPECT_NEAR((skewed.distortion.row(0) - Eigen::RowVector3d::UnitX()).norm(), 0, 1e-12);
    EXPECT_GT((skewed.distortion - Eigen::Matrix3d::Identity()).norm(), 1e-3) << "2 degrees of skew";

    options.sensor.nonorthogonality_deg = 0;
    EXPECT_NEAR((make_demo_sim(options)->model().errors().distortion - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12)
        << "every size 0: a perfect sensor";

    // The same seed draws the same offsets whatever the other sizes.
    DemoOptions defaults;
    defaults.seed = 5;
    DemoOptions matched = defaults;
    matched.sensor.gain_mismatch = 0;
    matched.sensor.soft_iron = 0;
    EXPECT_EQ(make_demo_sim(matched)->model().errors().offset_ut, make_demo_sim(defaults)->model().errors().offset_ut);
}

TEST(DemoSim, ABadSensorSpecNamesTheVariableAndTheKey) {
    auto message = [](const char* value) {
        ::setenv("MAGCALD_SIM_SENSOR", value, 1);
        std::string what = "(accepted)";
        try {
            demo_options_from_environment();
        } catch (const ParseError& error) {
            what = error.what();
        }
        ::unsetenv("MAGCALD_SIM_SENSOR");
        return what;
    };
    EXPECT_THAT(message("gain_mismatch=lots"),
                HasSubstr("MAGCALD_SIM_SENSOR: gain_mismatch must be a number >= 0, not \"lots\""));
    EXPECT_THAT(message("soft_iron=-0.1"), HasSubstr("soft_iron must be a number >= 0, not \"-0.1\""));
    EXPECT_THAT(message("noise_counts="), HasSubstr("noise_counts must be a number >= 0, not \"\""));
    EXPECT_THAT(message("offset_counts=inf"), HasSubstr("offset_counts must be a number >= 0"));
    EXPECT_THAT(message("gain=0"), HasSubstr("MAGCALD_SIM_SENSOR: unknown key \"gain\" (known: gain_mismatch"));
    EXPECT_THAT(message("gain_mismatch"), HasSubstr("MAGCALD_SIM_SENSOR: \"gain_mismatch\" is not KEY=VALUE"));
    EXPECT_EQ(message(""), "(accepted)");
}

TEST(OpenI2cDevice, SimGivesTheDemoSimulatorAndOtherAddressesDoNotAnswer) {
    auto device = open_i2c_device("sim", 0x1E);
    ASSERT_NE(dynamic_cast<SimHmc5883l*>(device.get()), nullptr);
    EXPECT_TRUE(chip::Hmc5883l::probe(*device).has_value());
    auto elsewhere = open_i2c_device("sim", 0x0D);
    try {
        chip::Hmc5883l::probe(*elsewhere);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("QMC5883L"));
    }
}

TEST(OpenI2cDevice, AnythingElseIsALinuxBusPath) {
    try {
        open_i2c_device("/dev/i2c-magcald-missing", 0x1E);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), ENOENT);
    }
}

}  // namespace
}  // namespace magcald::sim
