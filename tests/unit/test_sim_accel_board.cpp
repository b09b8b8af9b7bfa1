// The accelerometer model, the boards that carry an accelerometer (GY-87's bypass gate, GY-85),
// their control commands, simulated_board() and the demo board's seeded accelerometer.
#include "magcald/core/error.hpp"
#include "magcald/io/demo_sim.hpp"
#include "magcald/io/device_opener.hpp"
#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/sim_board.hpp"
#include "magcald/sim/sim_control.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

constexpr std::uint8_t kBoardMpuAddress = 0x68, kBoardAdxlAddress = 0x53, kBoardHmcAddress = 0x1E;
constexpr std::uint8_t kBoardMpuIntPinCfg = 0x37, kBoardMpuUserCtrl = 0x6A, kBoardMpuPwrMgmt1 = 0x6B;

// --- the model -----------------------------------------------------------------------------

TEST(SimAccelBoardModel, TheSpecificForceIsUpAndTheLinearAccelerationInTheBodyFrame) {
    EXPECT_LT((specific_force_g(Eigen::Quaterniond::Identity()) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
    const Eigen::Vector3d nose_up = specific_force_g(euler_orientation(0, 30, 0));
    EXPECT_NEAR(nose_up.x(), 0.5, 1e-12);
    EXPECT_NEAR(pitch_of_specific_force_deg(nose_up), 30, 1e-9);
    const Eigen::Vector3d right_down = specific_force_g(euler_orientation(30, 0, 0));
    EXPECT_NEAR(right_down.y(), 0.5, 1e-12);
    EXPECT_NEAR(roll_of_specific_force_deg(right_down), 30, 1e-9);
    // Facing east (body x = world -y, body y = world +x north), accelerating north: on body y.
    const Eigen::Vector3d east = specific_force_g(level_orientation(90), Eigen::Vector3d(0.2, 0, 0));
    EXPECT_LT((east - Eigen::Vector3d(0, 0.2, 1)).norm(), 1e-12);
    // Free fall reads nothing.
    EXPECT_LT(specific_force_g(euler_orientation(10, 20, 30), Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
}

TEST(SimAccelBoardModel, TheReadingIsScaleTimesMisalignedForcePlusOffset) {
    AccelErrors errors;
    errors.scale << 1.02, 0.01, 0, 0, 0.98, 0, 0, 0, 1.0;
    errors.misalignment = Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    errors.offset_g = {0.05, -0.03, 0.08};
    const AccelSensorModel model(errors, 1);
    const Eigen::Vector3d f(1, 0, 0);
    // Rotated 2 degrees about z: (cos 2, sin 2, 0); then the scale and cross-axis, then the offset.
    const double c = std::cos(2 * M_PI / 180), s = std::sin(2 * M_PI / 180);
    const Eigen::Vector3d expected(1.02 * c + 0.01 * s + 0.05, 0.98 * s - 0.03, 0.08);
    EXPECT_LT((model.ideal_g(f) - expected).norm(), 1e-12);
}

TEST(SimAccelBoardModel, RandomErrorsStayWithinTheMpu6050Specification) {
    std::mt19937_64 rng(11);
    const RandomAccelSpec spec;
    double largest_offset_x = 0;
    for (int i = 0; i < 200; ++i) {
        const AccelErrors e = random_accel_errors(spec, rng);
        EXPECT_LE(std::abs(e.offset_g.x()), 0.050);
        EXPECT_LE(std::abs(e.offset_g.y()), 0.050);
        EXPECT_LE(std::abs(e.offset_g.z()), 0.080);
        largest_offset_x = std::max(largest_offset_x, std::abs(e.offset_g.x()));
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                EXPECT_LE(std::abs(e.scale(r, c) - (r == c ? 1.0 : 0.0)), r == c ? 0.03 : 0.02);
        const double angle_deg = Eigen::AngleAxisd(e.misalignment).angle() * 180 / M_PI;
        EXPECT_GE(angle_deg, 1.0 - 1e-9);
        EXPECT_LE(angle_deg, 2.0 + 1e-9);
        EXPECT_NEAR(e.misalignment.determinant(), 1.0, 1e-12) << "a rotation";
        EXPECT_EQ(e.noise_g, 0.0033);
    }
    EXPECT_GT(largest_offset_x, 0.04) << "the draws use the whole range";
}

// --- the boards ----------------------------------------------------------------------------

// A perfect (noiseless) board of a kind on a hand-driven clock, level and facing north.
class SimAccelBoardTest : public ::testing::Test {
protected:
    void make(const BoardSpec& spec) {
        board = std::make_shared<SimBoard>(SensorModel({50, 65}, {}, 1090, 7), [this] { return now; }, spec,
                                           "test board");
        control = std::make_unique<SimController>(*board);
    }
    SimAccelBoardTest() { make(*simulated_board("sim:gy87")); }

    std::uint8_t read(std::uint8_t address, std::uint8_t reg) {
        std::array<std::uint8_t, 1> b{};
        board->open(address)->read_registers(reg, b);
        return b[0];
    }
    void write(std::uint8_t address, std::uint8_t reg, std::uint8_t value) {
        board->open(address)->write_register(reg, value);
    }
    // The errno of a read at `address`, 0 when it answered.
    int nack(std::uint8_t address) {
        try {
            read(address, 0x00);
        } catch (const i2c::BusError& error) {
            return error.error_number();
        }
        return 0;
    }
    std::array<std::int16_t, 3> board_words(std::uint8_t first) {
        std::array<std::uint8_t, 6> b{};
        board->open(kBoardMpuAddress)->read_registers(first, b);
        auto word = [&](std::size_t i) { return static_cast<std::int16_t>((b[i] << 8) | b[i + 1]); };
        return {word(0), word(2), word(4)};
    }
    // The MPU awake at 1 kHz, +-2 g, a sample landed.
    void wake_mpu() {
        write(kBoardMpuAddress, kBoardMpuPwrMgmt1, 0x01);
        write(kBoardMpuAddress, 0x1A, 0x03);
        now += 1ms;
    }
    Eigen::Vector3d mpu_g() {
        now += 1ms;
        const auto a = board_words(0x3B);
        return Eigen::Vector3d(a[0], a[1], a[2]) / 16384.0;
    }

    std::chrono::nanoseconds now{0};
    std::shared_ptr<SimBoard> board;
    std::unique_ptr<SimController> control;
};

TEST_F(SimAccelBoardTest, OnAGy87TheMagnetometerAnswersOnlyThroughAnOpenBypass) {
    EXPECT_EQ(read(kBoardMpuAddress, 0x75), 0x68) << "the MPU6050 at 0x68";
    try {
        read(kBoardHmcAddress, 0x0A);
        FAIL() << "0x1e answered with the bypass closed";
    } catch (const i2c::BusError& error) {
        EXPECT_EQ(error.error_number(), EREMOTEIO);
        EXPECT_THAT(error.what(), HasSubstr("behind its I2C bypass, which is closed"));
        EXPECT_THAT(error.what(), HasSubstr("INT_PIN_CFG 0x37 bit 1"));
    }
    write(kBoardMpuAddress, kBoardMpuIntPinCfg, 0x02);
    EXPECT_EQ(nack(kBoardHmcAddress), EREMOTEIO) << "bypass enabled but the MPU asleep: still closed";
    write(kBoardMpuAddress, kBoardMpuPwrMgmt1, 0x01);
    EXPECT_EQ(read(kBoardHmcAddress, 0x0A), 'H') << "awake, bypass on, master off: the HMC5883L on the bus";
    write(kBoardMpuAddress, kBoardMpuUserCtrl, 0x20);  // I2C_MST_EN
    EXPECT_EQ(nack(kBoardHmcAddress), EREMOTEIO) << "the MPU's master owns the auxiliary bus";
    write(kBoardMpuAddress, kBoardMpuUserCtrl, 0x00);
    EXPECT_EQ(nack(kBoardHmcAddress), 0);
    write(kBoardMpuAddress, kBoardMpuPwrMgmt1, 0x80);  // DEVICE_RESET
    EXPECT_EQ(nack(kBoardHmcAddress), EREMOTEIO) << "DEVICE_RESET closes the bypass";

    // A power cycle closes it too.
    write(kBoardMpuAddress, kBoardMpuPwrMgmt1, 0x01);
    write(kBoardMpuAddress, kBoardMpuIntPinCfg, 0x02);
    ASSERT_EQ(nack(kBoardHmcAddress), 0);
    control->apply("unplug");
    EXPECT_EQ(nack(kBoardMpuAddress), ENXIO) << "the whole board";
    control->apply("replug");
    EXPECT_EQ(nack(kBoardMpuAddress), 0);
    EXPECT_EQ(nack(kBoardHmcAddress), EREMOTEIO);
    EXPECT_EQ(nack(kBoardAdxlAddress), EREMOTEIO) << "no ADXL345 on a GY-87";
}

TEST_F(SimAccelBoardTest, AGy85CarriesAnAdxl345BesideTheMagnetometer) {
    make(*simulated_board("sim:gy85"));
    EXPECT_EQ(read(kBoardAdxlAddress, 0x00), 0xE5);
    EXPECT_EQ(read(kBoardHmcAddress, 0x0A), 'H') << "on the main bus";
    EXPECT_EQ(nack(kBoardMpuAddress), EREMOTEIO);
    try {
        read(kBoardMpuAddress, 0x75);
        FAIL();
    } catch (const i2c::BusError& error) {
        EXPECT_THAT(error.what(), HasSubstr("(the board carries a HMC5883L and an ADXL345 at 0x53)"));
    }
}

TEST_F(SimAccelBoardTest, AGy271IsTheMagnetometerAlone) {
    make(*simulated_board("sim"));
    EXPECT_EQ(nack(kBoardMpuAddress), EREMOTEIO);
    EXPECT_EQ(nack(kBoardAdxlAddress), EREMOTEIO);
    EXPECT_EQ(read(kBoardHmcAddress, 0x0A), 'H');
    EXPECT_EQ(board->accelerometer(), nullptr);
}

// tilt.md section 4: body x forward, y left, z up; +1 g up at rest.
TEST_F(SimAccelBoardTest, TheAccelerometerFollowsOrientWithGravityUp) {
    wake_mpu();
    const struct {
        const char* command;
        Eigen::Vector3d expected;
    } poses[] = {
        {"orient 0 0 0", {0, 0, 1}},
        {"orient 0 30 0", {0.5, 0, std::sqrt(3) / 2}},    // nose up 30: +0.5 g on x
        {"orient 30 0 0", {0, 0.5, std::sqrt(3) / 2}},    // right side down 30: +0.5 g on y
        {"orient 0 -30 0", {-0.5, 0, std::sqrt(3) / 2}},  // nose down
        {"orient 0 0 200", {0, 0, 1}},                    // the heading changes nothing
        {"face +x", {1, 0, 0}},
        {"face -y 45", {0, -1, 0}},
    };
    for (const auto& pose : poses) {
        control->apply(pose.command);
        EXPECT_LT((mpu_g() - pose.expected).norm(), 2.0 / 16384) << pose.command;
        EXPECT_LT((board->accel_truth().specific_force_g - pose.expected).norm(), 1e-9) << pose.command;
        EXPECT_LT(board->accel_truth().orientation.angularDistance(board->truth().orientation), 1e-12)
            << "one body for both chips";
    }
    control->apply("orient 20 -35 70");
    EXPECT_NEAR(board->accel_truth().pitch_deg, -35, 1e-9);
    EXPECT_NEAR(board->accel_truth().roll_deg, 20, 1e-9);
}

TEST_F(SimAccelBoardTest, AnAccelerometerTurnedAQuarterOnTheBoardReadsTheForceInItsOwnAxes) {
    wake_mpu();
    // Turned 90 degrees about z: its x along the body's y (left), its y along the body's -x.
    control->apply("accel-mount 0 0 90");
    control->apply("orient 0 30 0");  // nose up 30: the body feels +0.5 g on x
    EXPECT_LT((mpu_g() - Eigen::Vector3d(0, -0.5, std::sqrt(3) / 2)).norm(), 2.0 / 16384);
    control->apply("accel-mount 0 0 0");
    EXPECT_LT((mpu_g() - Eigen::Vector3d(0.5, 0, std::sqrt(3) / 2)).norm(), 2.0 / 16384) << "mounted straight again";
    EXPECT_THROW(control->apply("accel-mount 0 90"), ParseError);
}

TEST_F(SimAccelBoardTest, ASpinClockwiseSeenFromAboveIsANegativeZRate) {
    wake_mpu();
    control->apply("spin 30");  // heading increasing at 30 deg/s
    now += 100ms;
    const auto w = board_words(0x43);
    EXPECT_NEAR(w[2], -30 * 131.0, 2);
    EXPECT_NEAR(w[0], 0, 1);
    EXPECT_NEAR(w[1], 0, 1);
    EXPECT_NEAR(board->accel_truth().angular_rate_dps.z(), -30, 1e-6);
    control->apply("spin 0");
    now += 1ms;
    EXPECT_EQ(board_words(0x43), (std::array<std::int16_t, 3>{0, 0, 0})) << "still again";
}

TEST_F(SimAccelBoardTest, AccelerateAddsAConstantWorldFrameAcceleration) {
    wake_mpu();
    control->apply("accelerate 0.5 0 0");  // northward, facing north: forward
    EXPECT_LT((mpu_g() - Eigen::Vector3d(0.5, 0, 1)).norm(), 2.0 / 16384);
    control->apply("heading 90");  // facing east, north is to the left
    EXPECT_LT((mpu_g() - Eigen::Vector3d(0, 0.5, 1)).norm(), 2.0 / 16384);
    control->apply("accelerate 0 0 0.25");  // upward
    EXPECT_LT((mpu_g() - Eigen::Vector3d(0, 0, 1.25)).norm(), 2.0 / 16384);
    control->apply("accelerate 0 0 0");
    EXPECT_LT((mpu_g() - Eigen::Vector3d(0, 0, 1)).norm(), 2.0 / 16384);
}

TEST_F(SimAccelBoardTest, Shake3DrivesAPlusMinus2gRangeOntoBothRails) {
    wake_mpu();
    control->apply("shake 3");
    int highest = 0, lowest = 0;
    for (int i = 0; i < 200; ++i) {  // one 5 Hz period at 1 kHz
        now += 1ms;
        const int x = board_words(0x3B)[0];
        highest = std::max(highest, x);
        lowest = std::min(lowest, x);
    }
    EXPECT_EQ(highest, 32767);
    EXPECT_EQ(lowest, -32768);
    write(kBoardMpuAddress, 0x1C, 0x18);  // +-16 g: 3 g fits
    highest = 0;
    for (int i = 0; i < 200; ++i) {
        now += 1ms;
        highest = std::max(highest, static_cast<int>(board_words(0x3B)[0]));
    }
    EXPECT_NEAR(highest, 3 * 2048, 2048 * 0.01) << "the amplitude";
    control->apply("shake 0");
    write(kBoardMpuAddress, 0x1C, 0x00);
    EXPECT_LT((mpu_g() - Eigen::Vector3d(0, 0, 1)).norm(), 2.0 / 16384) << "still again";
}

TEST_F(SimAccelBoardTest, TheAccelCommandSwapsTheAccelerometer) {
    wake_mpu();
    control->apply("accel mpu6500");
    EXPECT_EQ(read(kBoardMpuAddress, 0x75), 0x70);
    EXPECT_EQ(read(kBoardMpuAddress, kBoardMpuPwrMgmt1), 0x40) << "powered up with the reset values";
    control->apply("accel mpu9250");
    EXPECT_EQ(read(kBoardMpuAddress, 0x75), 0x71);
    control->apply("accel adxl345");
    EXPECT_EQ(read(kBoardAdxlAddress, 0x00), 0xE5);
    EXPECT_EQ(nack(kBoardMpuAddress), EREMOTEIO);
    EXPECT_EQ(nack(kBoardHmcAddress), 0) << "no MPU, no bypass to hide behind";
    control->apply("accel none");
    EXPECT_EQ(nack(kBoardAdxlAddress), EREMOTEIO);
    EXPECT_EQ(board->spec(), (BoardSpec{ChipModel::Hmc5883l, std::nullopt, false}));
    control->apply("accel mpu6050");
    EXPECT_EQ(read(kBoardMpuAddress, 0x75), 0x68);
}

TEST_F(SimAccelBoardTest, TheBoardCommandSwapsTheBoard) {
    control->apply("board gy85");
    EXPECT_EQ(board->spec(), (BoardSpec{ChipModel::Hmc5883l, AccelModel::Adxl345, false}));
    EXPECT_EQ(nack(kBoardHmcAddress), 0);
    control->apply("board gy271");
    EXPECT_EQ(nack(kBoardAdxlAddress), EREMOTEIO);
    control->apply("chip qmc5883l");
    control->apply("board gy87");
    EXPECT_EQ(board->spec(), (BoardSpec{ChipModel::Qmc5883l, AccelModel::Mpu6050, true})) << "the chip stays";
    now += 1ms;  // the QMC5883L's power-on time
    EXPECT_EQ(nack(0x0D), EREMOTEIO) << "behind the closed bypass";
    write(kBoardMpuAddress, kBoardMpuPwrMgmt1, 0x01);
    write(kBoardMpuAddress, kBoardMpuIntPinCfg, 0x02);
    EXPECT_EQ(nack(0x0D), 0);
}

TEST_F(SimAccelBoardTest, BadAccelerometerCommandsSayWhatIsWrong) {
    auto message = [&](const char* line) {
        try {
            control->apply(line);
        } catch (const ParseError& error) {
            return std::string(error.what());
        }
        return std::string("(accepted)");
    };
    EXPECT_THAT(message("accel mpu1234"),
                HasSubstr("the accelerometer must be mpu6050, mpu6500, mpu9250, adxl345 or none, not \"mpu1234\""));
    EXPECT_THAT(message("accel"), HasSubstr("usage: accel mpu6050|mpu6500|mpu9250|adxl345|none"));
    EXPECT_THAT(message("board gy88"), HasSubstr("the board must be gy271, gy87 or gy85, not \"gy88\""));
    EXPECT_THAT(message("accelerate 1 2"), HasSubstr("usage: accelerate AX AY AZ"));
    EXPECT_THAT(message("accelerate 1 x 0"), HasSubstr("AY must be a number, not \"x\""));
    EXPECT_THAT(message("accelerate inf 0 0"), HasSubstr("AX must be a finite number"));
    EXPECT_THAT(message("shake -1"), HasSubstr("the amplitude must be >= 0 g"));
    EXPECT_THAT(message("shake lots"), HasSubstr("must be a number, not \"lots\""));
    EXPECT_THAT(message("shake"), HasSubstr("usage: shake G"));
    EXPECT_THAT(message("jump 1"), HasSubstr("accel, board, accelerate, accel-mount, shake"));
}

TEST(SimAccelControl, ALoneHmc5883lCarriesNoAccelerometer) {
    std::chrono::nanoseconds now{0};
    SimHmc5883l hmc(SensorModel({50, 65}, {}, 1090, 7), [&] { return now; });
    SimController control(hmc);
    for (const char* line : {"accel mpu6050", "board gy87", "accelerate 0.1 0 0", "shake 1"}) {
        try {
            control.apply(line);
            ADD_FAILURE() << line << " was accepted";
        } catch (const ParseError& error) {
            EXPECT_EQ(std::string(error.what()),
                      "the simulated HMC5883L alone carries no accelerometer (use --device sim:gy87)")
                << line;
        }
    }
    control.apply("heading 10");  // the rest still works
}

TEST(SimAccelControl, SimulatedBoardNamesEveryBoard) {
    EXPECT_EQ(simulated_board("sim"), (BoardSpec{ChipModel::Hmc5883l, std::nullopt, false}));
    EXPECT_EQ(simulated_board("sim:hmc5883l"), (BoardSpec{ChipModel::Hmc5883l, std::nullopt, false}));
    EXPECT_EQ(simulated_board("sim:qmc5883l"), (BoardSpec{ChipModel::Qmc5883l, std::nullopt, false}));
    EXPECT_EQ(simulated_board("sim:gy271"), (BoardSpec{ChipModel::Hmc5883l, std::nullopt, false}));
    EXPECT_EQ(simulated_board("sim:gy87"), (BoardSpec{ChipModel::Hmc5883l, AccelModel::Mpu6050, true}));
    EXPECT_EQ(simulated_board("sim:gy85"), (BoardSpec{ChipModel::Hmc5883l, AccelModel::Adxl345, false}));
    EXPECT_EQ(simulated_board("/dev/i2c-1"), std::nullopt);
    EXPECT_EQ(simulated_chip("sim:gy87"), ChipModel::Hmc5883l) << "the board's magnetometer";
    EXPECT_EQ(simulated_chip("sim:qmc5883l"), ChipModel::Qmc5883l);
    try {
        simulated_chip("sim:gy88");
        FAIL();
    } catch (const ParseError& error) {
        EXPECT_THAT(error.what(), HasSubstr("\"sim:gy88\" names an unknown chip or board (use sim, sim:hmc5883l, "
                                            "sim:qmc5883l, sim:gy271, sim:gy87 or sim:gy85)"));
    }
}

TEST(SimAccelControl, TheDemoBoardsAccelerometerIsSeededApartFromTheMagnetometer) {
    std::chrono::nanoseconds now{0};
    io::DemoOptions options;
    options.seed = 21;
    options.clock = [&] { return now; };
    const auto gy87 = io::make_demo_board(options, *simulated_board("sim:gy87"));
    const auto alone = io::make_demo_board(options, ChipModel::Hmc5883l);
    EXPECT_EQ(gy87->model().errors().offset_ut, alone->model().errors().offset_ut)
        << "the magnetometer's draws as without an accelerometer";
    EXPECT_EQ(gy87->model().errors().offset_ut, io::make_demo_sim(options)->model().errors().offset_ut);
    EXPECT_EQ(gy87->spec(), (BoardSpec{ChipModel::Hmc5883l, AccelModel::Mpu6050, true}));

    const AccelErrors errors = gy87->mpu().sensor().errors();
    EXPECT_GT(errors.offset_g.norm(), 0.0) << "an imperfect accelerometer";
    EXPECT_LE(std::abs(errors.offset_g.z()), 0.080);
    EXPECT_EQ(errors.noise_g, 0.0033);
    EXPECT_EQ(io::make_demo_board(options, *simulated_board("sim:gy85"))->adxl().sensor().errors().offset_g,
              errors.offset_g)
        << "same seed, same accelerometer errors";
    options.seed = 22;
    EXPECT_NE(io::make_demo_board(options, *simulated_board("sim:gy87"))->mpu().sensor().errors().offset_g,
              errors.offset_g);
}

TEST(SimAccelControl, OpenI2cDeviceServesTheGy87) {
    auto mpu = io::open_i2c_device("sim:gy87", kBoardMpuAddress);
    std::array<std::uint8_t, 1> who{};
    mpu->read_registers(0x75, who);
    EXPECT_EQ(who[0], 0x68);
    auto hmc = io::open_i2c_device("sim:gy87", kBoardHmcAddress);
    std::array<std::uint8_t, 3> id{};
    EXPECT_THROW(hmc->read_registers(0x0A, id), i2c::BusError) << "behind the closed bypass";
    mpu->write_register(kBoardMpuPwrMgmt1, 0x01);
    mpu->write_register(kBoardMpuIntPinCfg, 0x02);
    hmc->read_registers(0x0A, id);
    EXPECT_EQ(id, (std::array<std::uint8_t, 3>{'H', '4', '3'}));
    mpu->write_register(kBoardMpuPwrMgmt1, 0x80);  // leave the process's board as it was made
    EXPECT_EQ(io::demo_board("sim:gy87")->spec().accel, AccelModel::Mpu6050);
}

}  // namespace
}  // namespace magcald::sim
