// The io layer's edges of the simulator: the control file, the demo sim behind --device sim,
// its environment, and open_i2c_device.
#include "magcald/chip/hmc5883l/hmc5883l.hpp"
#include "magcald/chip/qmc5883l/qmc5883l.hpp"
#include "magcald/core/error.hpp"
#include "magcald/io/control_file.hpp"
#include "magcald/io/demo_sim.hpp"
#include "magcald/io/device_opener.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace magcald::io {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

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
    const sim::RandomSensorSpec defaults;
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

TEST(DemoSim, TheSpeedComesFromTheEnvironmentAndIsBounded) {
    EXPECT_EQ(demo_options_from_environment().time_scale, 1.0);
    ::setenv("MAGCALD_SIM_SPEED", "10", 1);
    EXPECT_EQ(demo_options_from_environment().time_scale, 10.0);
    for (const char* bad : {"0.5", "51", "fast", "10x", "nan"}) {
        ::setenv("MAGCALD_SIM_SPEED", bad, 1);
        try {
            demo_options_from_environment();
            ADD_FAILURE() << bad << " was accepted";
        } catch (const ParseError& error) {
            EXPECT_THAT(error.what(), HasSubstr(std::string("MAGCALD_SIM_SPEED must be a number from 1 to 50, not \"") +
                                                bad + "\""));
        }
    }
    ::unsetenv("MAGCALD_SIM_SPEED");
}

// A faster simulator: its clock runs N times the steady clock's pace, and the driver's waits are
// cut by N, so a reading's worth of simulated time passes in 1/N of the wall time.
TEST(DemoSim, AScaledClockRunsFasterAndTheSleeperWaitsLess) {
    EXPECT_FALSE(scaled_steady_clock(1.0)) << "at 1 the chips keep their own steady clock";
    EXPECT_FALSE(scaled_sleeper(1.0)) << "at 1 the driver sleeps for real";
    const auto clock = scaled_steady_clock(20.0);
    const auto sleeper = scaled_sleeper(20.0);
    const auto wall_start = std::chrono::steady_clock::now();
    const auto sim_start = clock();
    sleeper(std::chrono::microseconds(400'000));  // 400 ms of simulated time
    const auto sim_elapsed = clock() - sim_start;
    const auto wall_elapsed = std::chrono::steady_clock::now() - wall_start;
    EXPECT_GE(sim_elapsed, 400ms);
    EXPECT_LT(wall_elapsed, 200ms) << "20 ms asked; the wall clock must not see 400";
    EXPECT_NEAR(static_cast<double>(sim_elapsed.count()) / static_cast<double>(wall_elapsed.count()), 20.0, 0.5);
}

TEST(OpenI2cDevice, SimGivesTheDemoBoardWhoseChipAloneAnswers) {
    auto device = open_i2c_device("sim", 0x1E);
    EXPECT_TRUE(chip::Hmc5883l::probe(*device).has_value());
    auto elsewhere = open_i2c_device("sim", 0x0D);
    try {
        chip::Hmc5883l::probe(*elsewhere);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("nothing acknowledged the address (the board carries a HMC5883L)"));
    }
    // sim:qmc5883l is the same body under a QMC5883L at 0x0d, and 0x1e is silent there.
    auto qmc = open_i2c_device("sim:qmc5883l", 0x0D);
    EXPECT_TRUE(chip::Qmc5883l::probe(*qmc).has_value());
    EXPECT_THROW(chip::Hmc5883l::probe(*open_i2c_device("sim:qmc5883l", 0x1E)), i2c::BusError);
    EXPECT_TRUE(chip::Hmc5883l::probe(*open_i2c_device("sim:hmc5883l", 0x1E)).has_value());
    // Every open of one name is a view of one board: a swap seen on one is seen on all.
    demo_board("sim:qmc5883l")->select_chip(ChipModel::Hmc5883l);
    EXPECT_THROW(chip::Qmc5883l::probe(*qmc), i2c::BusError);
    demo_board("sim:qmc5883l")->select_chip(ChipModel::Qmc5883l);
    EXPECT_THROW(open_i2c_device("sim:xyz", 0x1E), ParseError);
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
}  // namespace magcald::io
