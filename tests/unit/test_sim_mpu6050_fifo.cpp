// The simulated MPU6050's FIFO at register level (fusion.md section 1): what FIFO_EN puts in a
// frame, the count by sample, a burst read at FIFO_R_W returning evenly timed frames of the truth,
// FIFO_RESET, overflow (the newest bytes kept, FIFO_OFLOW_INT), the empty FIFO repeating its last
// byte, the count's latch, the MPU6500's 512 bytes, bounded work over a long gap, and the
// control channel's fifo-overflow and scenario commands on a board.
#include "magcald/core/error.hpp"
#include "magcald/sim/motion_scenario.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_board.hpp"
#include "magcald/sim/sim_control.hpp"
#include "magcald/sim/sim_mpu6050.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;

// The register map's addresses and bits (S7), the test's own copy.
constexpr std::uint8_t kFifoTestSmplrtDiv = 0x19, kFifoTestConfig = 0x1A, kFifoTestFifoEn = 0x23,
                       kFifoTestIntStatus = 0x3A, kFifoTestAccelXoutH = 0x3B, kFifoTestUserCtrl = 0x6A,
                       kFifoTestPwrMgmt1 = 0x6B, kFifoTestCountH = 0x72, kFifoTestCountL = 0x73, kFifoTestRw = 0x74;
constexpr std::uint8_t kFifoTestEverything = 0xF8;  // TEMP XG YG ZG ACCEL
constexpr std::uint8_t kFifoTestEnable = 0x40, kFifoTestReset = 0x04, kFifoTestOverflow = 0x10;

std::int16_t fifo_test_word(const std::uint8_t* b) { return static_cast<std::int16_t>((b[0] << 8) | b[1]); }

// A noiseless MPU6050 on a hand-driven clock sampling at 100 Hz (1 kHz / 10), moving: its nose
// rising ever faster while it turns, so every sample differs from the one before.
class SimMpu6050FifoTest : public ::testing::Test {
protected:
    SimMpu6050FifoTest() : mpu(AccelSensorModel({}, 3), [this] { return now; }) {
        mpu.set_noise_scale(0.0);
        mpu.set_motion([](double s) { return euler_orientation(10 * std::sin(s), 20 * s * s, 35 * s); });
        start(AccelModel::Mpu6050);
    }

    void start(AccelModel variant) {
        mpu.select_variant(variant);
        mpu.write_register(kFifoTestPwrMgmt1, 0x01);
        mpu.write_register(kFifoTestConfig, 0x03);
        mpu.write_register(kFifoTestSmplrtDiv, 9);  // the samples fall on k * 10 ms from here
        origin = now;
        mpu.write_register(kFifoTestFifoEn, kFifoTestEverything);
        mpu.write_register(kFifoTestUserCtrl, kFifoTestEnable);
    }
    std::uint8_t reg(std::uint8_t r) {
        std::array<std::uint8_t, 1> b{};
        mpu.read_registers(r, b);
        return b[0];
    }
    int count() {
        std::array<std::uint8_t, 2> b{};
        mpu.read_registers(kFifoTestCountH, b);
        return (b[0] << 8) | b[1];
    }
    std::vector<std::uint8_t> drain(std::size_t bytes) {
        std::vector<std::uint8_t> out(bytes);
        mpu.read_registers(kFifoTestRw, out);
        return out;
    }
    // The 14 bytes sample k (1, 2, ...) must hold: the truth at its own instant.
    std::array<std::int16_t, 7> expected_frame(long k) {
        const double s = std::chrono::duration<double>(origin + k * 10ms).count();
        const SimAccelerometer::Truth truth = mpu.truth_at(s);
        std::array<std::int16_t, 7> words{};
        for (int i = 0; i < 3; ++i) {
            words[static_cast<std::size_t>(i)] = static_cast<std::int16_t>(std::lround(truth.specific_force_g[i] * 16384));
            words[static_cast<std::size_t>(4 + i)] =
                static_cast<std::int16_t>(std::lround(truth.angular_rate_dps[i] * 131));
        }
        words[3] = static_cast<std::int16_t>(std::lround((mpu.temperature_c_at(s) - 36.53) * 340));
        return words;
    }
    static std::array<std::int16_t, 7> frame_at(const std::vector<std::uint8_t>& bytes, std::size_t offset) {
        std::array<std::int16_t, 7> words{};
        for (std::size_t i = 0; i < 7; ++i) words[i] = fifo_test_word(&bytes[offset + 2 * i]);
        return words;
    }

    std::chrono::nanoseconds now{0}, origin{0};
    SimMpu6050 mpu;
};

TEST_F(SimMpu6050FifoTest, TheCountGrowsByAFramePerSample) {
    EXPECT_EQ(count(), 0);
    EXPECT_EQ(mpu.fifo_capacity(), 1024u);
    for (int k = 1; k <= 5; ++k) {
        now += 5ms;
        EXPECT_EQ(count(), 14 * (k - 1)) << "between samples";
        now += 5ms;
        EXPECT_EQ(count(), 14 * k) << "sample " << k;
    }
    now += 50ms;
    EXPECT_EQ(count(), 14 * 10) << "five more samples landed at once, each in the FIFO";
    EXPECT_EQ(mpu.samples(), 10);
}

TEST_F(SimMpu6050FifoTest, ABurstReadAtTheFifoPortReturnsEvenlyTimedFramesInOrder) {
    now += 100ms;
    ASSERT_EQ(count(), 140);
    const std::vector<std::uint8_t> bytes = drain(140);
    for (long k = 1; k <= 10; ++k) {
        const auto frame = frame_at(bytes, 14 * static_cast<std::size_t>(k - 1));
        EXPECT_EQ(frame, expected_frame(k)) << "frame " << k << " is the truth at " << 10 * k << " ms";
        if (k > 1) {
            EXPECT_NE(frame, frame_at(bytes, 14 * static_cast<std::size_t>(k - 2))) << "a moving body";
        }
    }
    EXPECT_EQ(count(), 0) << "drained";
    // The data registers hold the latest sample, the FIFO's last frame.
    std::array<std::uint8_t, 14> data{};
    mpu.read_registers(kFifoTestAccelXoutH, data);
    EXPECT_TRUE(std::equal(data.begin(), data.end(), bytes.end() - 14));
}

TEST_F(SimMpu6050FifoTest, ABurstFromTheCountRunsOnIntoTheFifoAndStaysThere) {
    now += 20ms;
    std::array<std::uint8_t, 2 + 28> b{};
    mpu.read_registers(kFifoTestCountH, b);
    EXPECT_EQ((b[0] << 8) | b[1], 28);
    const std::vector<std::uint8_t> fifo(b.begin() + 2, b.end());
    EXPECT_EQ(frame_at(fifo, 0), expected_frame(1));
    EXPECT_EQ(frame_at(fifo, 14), expected_frame(2));
    // The SMBus shapes agree: the pointer stays at FIFO_R_W.
    now += 10ms;
    mpu.set_pointer(kFifoTestRw);
    std::vector<std::uint8_t> bytes;
    for (int i = 0; i < 14; ++i) bytes.push_back(mpu.read_byte());
    EXPECT_EQ(frame_at(bytes, 0), expected_frame(3));
}

TEST_F(SimMpu6050FifoTest, FifoEnPicksTheFramesContentInRegisterOrder) {
    struct Case {
        std::uint8_t enable;
        std::vector<std::size_t> words;  // which of accel x y z, temperature, gyro x y z
    };
    const std::vector<Case> cases{{0x08, {0, 1, 2}}, {0x80, {3}}, {0x70, {4, 5, 6}},
                                  {0x50, {4, 6}},    {0x20, {5}}, {0xA8, {0, 1, 2, 3, 5}}};
    for (const Case& c : cases) {
        mpu.write_register(kFifoTestUserCtrl, kFifoTestEnable | kFifoTestReset);
        mpu.write_register(kFifoTestFifoEn, c.enable);
        const auto before = mpu.samples();
        now += 10ms;
        ASSERT_EQ(count(), static_cast<int>(2 * c.words.size())) << "FIFO_EN " << int(c.enable);
        const std::vector<std::uint8_t> bytes = drain(2 * c.words.size());
        const auto expected = expected_frame((now - origin) / 10ms);
        for (std::size_t i = 0; i < c.words.size(); ++i)
            EXPECT_EQ(fifo_test_word(&bytes[2 * i]), expected[c.words[i]]) << "FIFO_EN " << int(c.enable);
        EXPECT_EQ(mpu.samples(), before + 1);
    }
    mpu.write_register(kFifoTestFifoEn, 0x07);  // the slaves only: none is modelled
    now += 50ms;
    EXPECT_EQ(count(), 0);
    EXPECT_FALSE(mpu.fifo_writing());
}

TEST_F(SimMpu6050FifoTest, FifoResetEmptiesItAndClearsItself) {
    now += 30ms;
    ASSERT_EQ(count(), 42);
    mpu.write_register(kFifoTestUserCtrl, kFifoTestEnable | kFifoTestReset);
    EXPECT_EQ(count(), 0);
    EXPECT_EQ(reg(kFifoTestUserCtrl), kFifoTestEnable) << "FIFO_RESET clears itself";
    now += 10ms;
    EXPECT_EQ(count(), 14) << "still being written";
    EXPECT_EQ(frame_at(drain(14), 0), expected_frame(4));
}

TEST_F(SimMpu6050FifoTest, WithTheFifoOffNothingIsWrittenAndWhatIsThereStays) {
    now += 20ms;
    mpu.write_register(kFifoTestUserCtrl, 0x00);
    now += 100ms;
    EXPECT_EQ(count(), 28);
    EXPECT_EQ(frame_at(drain(14), 0), expected_frame(1));
    mpu.write_register(kFifoTestUserCtrl, kFifoTestEnable);
    now += 10ms;
    EXPECT_EQ(count(), 28) << "one frame left, one new";
    drain(14);
    EXPECT_EQ(frame_at(drain(14), 0), expected_frame(13));
}

TEST_F(SimMpu6050FifoTest, AnOverflowKeepsTheNewestBytesAndRaisesFifoOflowInt) {
    EXPECT_EQ(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
    now += 2000ms;  // 200 samples, 2800 bytes
    EXPECT_EQ(count(), 1024);
    EXPECT_EQ(reg(kFifoTestIntStatus), kFifoTestOverflow | 0x01) << "FIFO_OFLOW_INT and DATA_RDY";
    EXPECT_EQ(reg(kFifoTestIntStatus), 0) << "cleared by the read";
    EXPECT_EQ(mpu.samples(), 200);
    // 1024 = 73 frames and 2 bytes: the last two bytes of frame 127 (gyro z), then frames 128..200.
    const std::vector<std::uint8_t> bytes = drain(1024);
    EXPECT_EQ(fifo_test_word(&bytes[0]), expected_frame(127)[6]);
    for (long k = 128; k <= 200; ++k)
        EXPECT_EQ(frame_at(bytes, 2 + 14 * static_cast<std::size_t>(k - 128)), expected_frame(k)) << "frame " << k;
}

TEST_F(SimMpu6050FifoTest, AnOverflowByAFewBytesLosesOnlyThem) {
    now += 730ms;  // 73 frames: 1022 bytes, room for 2
    EXPECT_EQ(count(), 1022);
    EXPECT_EQ(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
    now += 10ms;
    EXPECT_EQ(count(), 1024);
    EXPECT_NE(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
    const std::vector<std::uint8_t> bytes = drain(1024);
    EXPECT_EQ(fifo_test_word(&bytes[0]), expected_frame(1)[6]) << "frame 1 lost all but its last 2 bytes";
}

TEST_F(SimMpu6050FifoTest, ALongGapCostsOnlyAFifosWorthOfSamples) {
    mpu.set_motion([](double s) { return euler_orientation(10 * std::sin(s), 20 * std::sin(0.3 * s), 35 * s); });
    mpu.write_register(kFifoTestConfig, 0x01);  // the gyro at 1 kHz, every sample: 1 kHz
    mpu.write_register(kFifoTestSmplrtDiv, 0);
    origin = now;
    now += 3600s;  // 3.6 million samples due
    EXPECT_EQ(count(), 1024);
    EXPECT_NE(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
    EXPECT_EQ(mpu.samples(), 3'600'000);
    const std::vector<std::uint8_t> bytes = drain(1024);
    // The last frame is the last boundary's (1 ms period now, so expected_frame's 10 ms does not
    // apply: use the truth directly).
    const SimAccelerometer::Truth truth = mpu.truth_at(std::chrono::duration<double>(now).count());
    EXPECT_EQ(fifo_test_word(&bytes[1024 - 2]), std::lround(truth.angular_rate_dps.z() * 131));
    EXPECT_EQ(fifo_test_word(&bytes[1024 - 14]), std::lround(truth.specific_force_g.x() * 16384));
}

TEST_F(SimMpu6050FifoTest, ReadingAnEmptyFifoRepeatsTheLastByteAndAWriteAppends) {
    EXPECT_EQ(drain(3), (std::vector<std::uint8_t>{0, 0, 0})) << "nothing read yet";
    now += 10ms;
    const std::vector<std::uint8_t> bytes = drain(20);
    for (std::size_t i = 14; i < 20; ++i) EXPECT_EQ(bytes[i], bytes[13]) << "byte " << i;
    EXPECT_EQ(count(), 0);
    mpu.write_register(kFifoTestUserCtrl, 0x00);
    mpu.write_register(kFifoTestRw, 0xAB);
    mpu.write_register(kFifoTestRw, 0xCD);
    EXPECT_EQ(count(), 2);
    EXPECT_EQ(drain(3), (std::vector<std::uint8_t>{0xAB, 0xCD, 0xCD}));
}

TEST_F(SimMpu6050FifoTest, ReadingTheHighCountByteLatchesTheLowOne) {
    now += 190ms;  // 266 bytes: 0x010A
    EXPECT_EQ(reg(kFifoTestCountH), 0x01);
    now += 100ms;  // 406 bytes land before the next transaction
    EXPECT_EQ(reg(kFifoTestCountL), 0x0A) << "the latched count";
    EXPECT_EQ(reg(kFifoTestCountL), 406 & 0xFF) << "unlatched: the count now";
    EXPECT_EQ(mpu.peek(kFifoTestCountH), 406 >> 8);
}

TEST_F(SimMpu6050FifoTest, TheMpu6500HoldsHalfAsMuch) {
    start(AccelModel::Mpu6500);
    EXPECT_EQ(mpu.fifo_capacity(), 512u);
    now += 1000ms;
    EXPECT_EQ(count(), 512);
    EXPECT_NE(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
    start(AccelModel::Mpu9250);
    EXPECT_EQ(count(), 0) << "a power-up empties it";
    now += 360ms;  // 36 frames, 504 bytes
    EXPECT_EQ(count(), 504);
    EXPECT_EQ(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
}

TEST_F(SimMpu6050FifoTest, TheForcedOverflowFillsItUp) {
    now += 10ms;
    mpu.force_fifo_overflow();
    EXPECT_EQ(mpu.fifo_size(), 1024u);
    EXPECT_NE(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
    mpu.write_register(kFifoTestUserCtrl, kFifoTestReset);  // reset, and off
    mpu.force_fifo_overflow();
    EXPECT_EQ(mpu.fifo_size(), 0u) << "not being written: nothing to overflow";
    EXPECT_EQ(reg(kFifoTestIntStatus) & kFifoTestOverflow, 0);
}

TEST_F(SimMpu6050FifoTest, ADeviceResetEmptiesTheFifo) {
    now += 50ms;
    mpu.write_register(kFifoTestPwrMgmt1, 0x80);
    EXPECT_EQ(count(), 0);
    EXPECT_EQ(reg(kFifoTestFifoEn), 0);
}

// --- on a board, through the control channel ------------------------------------------------

class SimScenarioBoardTest : public ::testing::Test {
protected:
    SimScenarioBoardTest()
        : board(std::make_shared<SimBoard>(SensorModel({50, 65}, {}, 1090, 7), [this] { return now; },
                                           *simulated_board("sim:gy87"), "test board")),
          control(*board) {}

    std::chrono::nanoseconds now{0};
    std::shared_ptr<SimBoard> board;
    SimController control;
};

TEST_F(SimScenarioBoardTest, FifoOverflowNeedsAnMpuWritingItsFifo) {
    auto mpu = board->open(SimMpu6050::kAddress);
    mpu->write_register(kFifoTestPwrMgmt1, 0x01);
    mpu->write_register(kFifoTestFifoEn, kFifoTestEverything);
    mpu->write_register(kFifoTestUserCtrl, kFifoTestEnable);
    now += 1ms;
    control.apply("fifo-overflow");
    std::array<std::uint8_t, 1> status{};
    mpu->read_registers(kFifoTestIntStatus, status);
    EXPECT_NE(status[0] & kFifoTestOverflow, 0);
    EXPECT_THROW(control.apply("fifo-overflow now"), ParseError);
    control.apply("board gy85");
    EXPECT_THROW(control.apply("fifo-overflow"), ParseError) << "an ADXL345 has no FIFO of this kind";
}

TEST_F(SimScenarioBoardTest, AScenarioDrivesTheBoardFromNowAndNoneReturnsToRest) {
    now = 20s;
    control.apply("scenario boat-disturbed 4");
    EXPECT_EQ(control.scenario(), ScenarioKind::BoatDisturbed);
    const MotionScenario expected(ScenarioKind::BoatDisturbed, 4, 50);
    for (double tau : {1.0, 12.0, 31.5, 45.0}) {
        now = 20s + std::chrono::nanoseconds(static_cast<std::int64_t>(tau * 1e9));
        const ScenarioTruth truth = expected.at(tau);
        EXPECT_LT(board->accel_truth().orientation.angularDistance(truth.body_to_world), 1e-9) << tau;
        EXPECT_LT((board->accel_truth().linear_acceleration_g - truth.linear_acceleration_world_g).norm(), 1e-12);
        EXPECT_LT((board->accel_truth().angular_rate_dps - truth.angular_rate_body_dps).norm(), 1e-4);
        const Eigen::Vector3d field = WorldField{50, 65}.vector_ut() + truth.field_disturbance_world;
        EXPECT_LT((board->truth().body_field_ut - truth.body_to_world.conjugate() * field).norm(), 1e-9) << tau;
        EXPECT_LT((board->qmc().truth().body_field_ut - board->truth().body_field_ut).norm(), 1e-12)
            << "both magnetometers see the disturbance";
    }
    EXPECT_GT(expected.at(31.5).field_disturbance_world.norm(), 9.9);

    control.apply("scenario none");
    EXPECT_FALSE(control.scenario());
    EXPECT_LT(board->accel_truth().orientation.angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
    EXPECT_EQ(board->accel_truth().linear_acceleration_g, Eigen::Vector3d::Zero());
    now = 20s + 31s;  // the disturbance's window, had it gone on
    EXPECT_LT((board->truth().body_field_ut - WorldField{50, 65}.vector_ut()).norm(), 1e-12);
}

TEST_F(SimScenarioBoardTest, APoseOrAccelerationCommandEndsTheScenario) {
    control.apply("scenario car");
    now = 30s;
    EXPECT_GT(board->accel_truth().angular_rate_dps.norm() + board->accel_truth().linear_acceleration_g.norm(), 0);
    control.apply("heading 90");
    EXPECT_FALSE(control.scenario());
    EXPECT_NEAR(board->truth().heading_deg, 90, 1e-9);
    EXPECT_EQ(board->accel_truth().linear_acceleration_g, Eigen::Vector3d::Zero()) << "the car's acceleration went too";

    control.apply("scenario walk 3");
    control.apply("accelerate 0 0.1 0");
    EXPECT_FALSE(control.scenario());
    now = 40s;
    EXPECT_NEAR(board->truth().heading_deg, 90, 1e-9) << "the pose the other commands had set";
    EXPECT_LT((board->accel_truth().linear_acceleration_g - Eigen::Vector3d(0, 0.1, 0)).norm(), 1e-12);
}

TEST_F(SimScenarioBoardTest, BadScenarioCommandsAreRefusedAndChangeNothing) {
    for (const char* bad : {"scenario", "scenario plane", "scenario boat x", "scenario boat -1", "scenario none 3",
                            "scenario boat 1 2", "scenario Boat"})
        EXPECT_THROW(control.apply(bad), ParseError) << bad;
    EXPECT_FALSE(control.scenario());
    control.apply("scenario boat 18446744073709551615");
    EXPECT_EQ(control.scenario(), ScenarioKind::Boat);

    SimHmc5883l lone(SensorModel({50, 65}, {}, 1090, 7), [&] { return now; });
    SimController lone_control(lone);
    EXPECT_THROW(lone_control.apply("scenario boat"), ParseError) << "no accelerometer to accelerate";
    EXPECT_FALSE(lone_control.scenario());
}

}  // namespace
}  // namespace magcald::sim
