// The gyroscope's step of `magcald calibrate`: with a gyroscope, a first step holds the board
// still while the gyroscope's frames are averaged into its bias; a board that moves (a spread
// the gyroscope sees) is measured again, s skips it, and the steps after it are as before.
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/cli/calibrate_report.hpp"
#include "magcald/cli/calibrate_terminal.hpp"
#include "magcald/sim/sensor_model.hpp"

#include "test_fit_support.hpp"
#include "test_procedure_support.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

namespace magcald::cli {
namespace {
// Named apart from the other unit tests' helpers (unity units).
namespace gyro_step_test {

using Kind = Notice::Kind;
using test::has;
using ::testing::HasSubstr;

constexpr double kPeriodS = 0.01;  // the gyroscope's 100 Hz FIFO

// A still board: the magnetometer's readings with their noise, and per reading the gyroscope
// frames of one reading's time (75 Hz against 100 Hz: one or two), its bias plus white noise,
// and a tremor of `tremor_dps` (RMS per axis) when a hand holds it.
class StillBoard {
public:
    explicit StillBoard(Eigen::Vector3d bias_dps) : model_(test::random_model(7)), bias_(std::move(bias_dps)) {}
    RawReading reading() {
        RawReading r{model_.sample_counts(), false, std::nullopt};
        r.gyro_period_s = kPeriodS;
        int frames = (count_++ % 3 == 0) ? 2 : 1;  // 4 frames every 3 readings: 100 against 75 Hz
        if (frameless_every > 0 && count_ % frameless_every == 0) frames = 0;
        for (int i = 0; i < frames; ++i) {
            const Eigen::Vector3d noise(normal_(rng_), normal_(rng_), normal_(rng_));
            r.gyro.push_back({bias_ + (0.04 + tremor_dps) * noise, 25.0 + 0.001 * static_cast<double>(count_)});
        }
        return r;
    }
    double tremor_dps = 0.0;
    int frameless_every = 0;  // every n-th reading finds no new frame (0: none does)

private:
    sim::SensorModel model_;
    Eigen::Vector3d bias_;
    std::mt19937_64 rng_{3};
    std::normal_distribution<double> normal_{0.0, 1.0};
    int count_ = 0;
};

ProcedureOptions gyro_options() {
    ProcedureOptions options;
    options.method = CalibrationMethod::SixFace;
    options.gyro_bias_step = true;
    return options;
}

// Settles the live view, presses Enter and feeds until the step ends or `limit` readings.
std::vector<Notice> hold(Procedure& procedure, StillBoard& board, int limit = 2000) {
    for (int i = 0; i < 60; ++i) procedure.feed(board.reading());
    procedure.press(Key::Take);
    std::vector<Notice> seen;
    for (int i = 0; i < limit && procedure.step_index() == 0 && procedure.phase() != Phase::Waiting; ++i) {
        procedure.feed(board.reading());
        for (auto& n : procedure.take_notices()) seen.push_back(n);
    }
    for (auto& n : procedure.take_notices()) seen.push_back(n);
    return seen;
}

TEST(CalibrateGyroStep, WithAGyroscopeTheFirstStepIsToHoldStill) {
    Procedure procedure(gyro_options());
    ASSERT_EQ(procedure.steps().size(), 7u) << "the step, then the six whole turns";
    EXPECT_TRUE(procedure.steps()[0].gyro_still);
    EXPECT_FALSE(procedure.steps()[1].gyro_still);
    EXPECT_EQ(procedure.steps()[1].face, Face::PlusZ);
    EXPECT_THAT(step_prompt(procedure.steps()[0], 0, 7), HasSubstr("Step 1 of 7: hold still (the gyroscope)"));
    ProcedureOptions without = gyro_options();
    without.gyro_bias_step = false;
    EXPECT_EQ(Procedure(without).steps().size(), 6u) << "no gyroscope: the steps as they were";
    EXPECT_FALSE(Procedure(without).steps()[0].gyro_still);
}

TEST(CalibrateGyroStep, TheBiasIsTheMeanOfThreeSecondsOfFramesWithTheirTemperature) {
    Procedure procedure(gyro_options());
    StillBoard board(Eigen::Vector3d(1.5, -2.25, 0.75));
    const std::vector<Notice> seen = hold(procedure, board);
    ASSERT_TRUE(has(seen, Kind::Taken)) << (seen.empty() ? "" : seen.back().message);
    EXPECT_EQ(procedure.step_index(), 1u);
    EXPECT_EQ(procedure.step().face, Face::PlusZ) << "then the faces, as before";
    const std::optional<GyroBiasMeasurement> m = procedure.gyro_bias();
    ASSERT_TRUE(m.has_value());
    EXPECT_GE(m->seconds, 3.0);
    EXPECT_LT(m->seconds, 3.1) << "ends once it has the time asked for";
    EXPECT_EQ(static_cast<double>(m->frames) * kPeriodS, m->seconds);
    // 300 frames of 0.04 deg/s noise: the mean within 0.01 (4 standard deviations).
    EXPECT_LT((m->bias_dps - Eigen::Vector3d(1.5, -2.25, 0.75)).cwiseAbs().maxCoeff(), 0.01) << m->bias_dps.transpose();
    EXPECT_NEAR(m->spread_dps.maxCoeff(), 0.04, 0.01);
    EXPECT_GT(m->temperature_c, 25.0);
    EXPECT_LT(m->temperature_c, 25.5);
    EXPECT_TRUE(procedure.samples().empty()) << "its magnetometer readings go into no fit";
    EXPECT_THAT(describe_gyro_bias(GyroBias{.model = AccelModel::Mpu6050, .bias_dps = m->bias_dps,
                                            .temperature_c = m->temperature_c},
                                   *m),
                HasSubstr(fmt::format("Gyroscope bias {:.3f} {:.3f} {:.3f} deg/s at {:.1f} C (MPU6050's own axes; held "
                                      "still 3.0 s",
                                      m->bias_dps.x(), m->bias_dps.y(), m->bias_dps.z(), m->temperature_c)));
}

TEST(CalibrateGyroStep, AHandsTremorIsMovementAndTheStepIsMeasuredAgain) {
    Procedure procedure(gyro_options());
    StillBoard board(Eigen::Vector3d(0.5, 0.5, 0.5));
    board.tremor_dps = 1.0;  // the magnetometer does not see it: only the gyroscope can
    const std::vector<Notice> seen = hold(procedure, board);
    ASSERT_TRUE(has(seen, Kind::Moved));
    EXPECT_THAT(seen.back().message, HasSubstr("The board moved while the gyroscope's bias was being measured"));
    EXPECT_THAT(seen.back().message, HasSubstr("at most 0.30 deg/s at rest"));
    EXPECT_EQ(procedure.step_index(), 0u);
    EXPECT_EQ(procedure.phase(), Phase::Waiting);
    EXPECT_FALSE(procedure.gyro_bias().has_value());
    board.tremor_dps = 0.0;  // put down
    ASSERT_TRUE(has(hold(procedure, board), Kind::Taken));
    EXPECT_TRUE(procedure.gyro_bias().has_value());
}

TEST(CalibrateGyroStep, AnAxisAtItsRailIsMovement) {
    Procedure procedure(gyro_options());
    StillBoard board(Eigen::Vector3d::Zero());
    for (int i = 0; i < 60; ++i) procedure.feed(board.reading());
    procedure.press(Key::Take);
    for (int i = 0; i < 100 && procedure.phase() != Phase::Measuring; ++i) procedure.feed(board.reading());
    ASSERT_EQ(procedure.phase(), Phase::Measuring);
    RawReading fast = board.reading();
    fast.gyro.front().rate_dps.x() = std::nan("");
    procedure.feed(fast);
    const std::vector<Notice> seen = procedure.take_notices();
    ASSERT_TRUE(has(seen, Kind::Moved));
    EXPECT_THAT(seen.back().message, HasSubstr("faster than the gyroscope's range"));
}

TEST(CalibrateGyroStep, SSkipsItAndOnlyIt) {
    Procedure procedure(gyro_options());
    procedure.press(Key::Skip);
    std::vector<Notice> seen = procedure.take_notices();
    ASSERT_TRUE(has(seen, Kind::Skipped));
    EXPECT_THAT(seen.back().message, HasSubstr("the daemon learns it while the body rests"));
    EXPECT_EQ(procedure.step_index(), 1u);
    EXPECT_FALSE(procedure.gyro_bias().has_value());
    procedure.press(Key::Skip);  // on a face: nothing
    seen = procedure.take_notices();
    ASSERT_TRUE(has(seen, Kind::Nothing));
    EXPECT_THAT(seen.back().message, HasSubstr("s skips only the gyroscope's step"));
    EXPECT_EQ(procedure.step_index(), 1u);
    EXPECT_EQ(input_from_byte('s'), Input::Skip);
}

// b on the first face goes back to the gyroscope's step (its own group, though its unused face
// is +z like the first face's), and taking it again replaces the bias.
TEST(CalibrateGyroStep, BackFromTheFirstFaceIsTheGyroscopesStep) {
    Procedure procedure(gyro_options());
    StillBoard board(Eigen::Vector3d(1, 1, 1));
    ASSERT_TRUE(has(hold(procedure, board), Kind::Taken));
    ASSERT_EQ(procedure.step_index(), 1u);
    procedure.press(Key::Back);
    const std::vector<Notice> seen = procedure.take_notices();
    ASSERT_TRUE(has(seen, Kind::Back));
    EXPECT_EQ(seen.back().message, "Back to the gyroscope's step.");
    EXPECT_EQ(procedure.step_index(), 0u);
    EXPECT_FALSE(procedure.gyro_bias().has_value()) << "dropped with its step";
}

// A reading that finds no new frame in the FIFO (read again before the gyroscope's next one)
// still carries the recording's time, the same as the reading before on the gyroscope's clock,
// and no rate: every recorded row has its time.
TEST(CalibrateGyroStep, AReadingWithoutANewFrameKeepsTheTime) {
    ProcedureOptions options = gyro_options();
    options.method = CalibrationMethod::Seed;  // positions: a step that ends by itself on a still board
    Procedure procedure(options);
    procedure.press(Key::Skip);
    StillBoard board(Eigen::Vector3d(1, 1, 1));
    board.frameless_every = 4;
    for (int i = 0; i < 60; ++i) procedure.feed(board.reading());
    procedure.press(Key::Take);
    for (int i = 0; i < 400 && procedure.samples().empty(); ++i) procedure.feed(board.reading());
    const Samples samples = procedure.samples();
    ASSERT_GE(samples.size(), 8u);
    int without_rate = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        ASSERT_TRUE(samples[i].time_s.has_value()) << "row " << i;
        if (i > 0) {
            EXPECT_GE(*samples[i].time_s, *samples[i - 1].time_s) << "row " << i;
        }
        if (!samples[i].gyro_dps) ++without_rate;
    }
    EXPECT_GT(without_rate, 0) << "the frameless readings carry no rate";
}

// auto's f finishes after the free rotation, not after the gyroscope's step before it.
TEST(CalibrateGyroStep, AutoFinishesOnlyAfterTheFreeRotation) {
    ProcedureOptions options = gyro_options();
    options.method.reset();
    Procedure procedure(options);
    ASSERT_TRUE(procedure.steps()[1].free_rotation);
    procedure.press(Key::Skip);
    EXPECT_FALSE(procedure.can_finish()) << "at the free rotation itself";
}

TEST(CalibrateGyroStep, TheMeasurementsSpreadIsPerAxisAboutTheMean) {
    const std::vector<GyroFrame> frames{{Eigen::Vector3d(1, 0, 5), 20}, {Eigen::Vector3d(3, 0, 5), 22}};
    const GyroBiasMeasurement m = measure_gyro_bias(frames, 0.5);
    EXPECT_EQ(m.bias_dps, Eigen::Vector3d(2, 0, 5));
    EXPECT_EQ(m.spread_dps, Eigen::Vector3d(1, 0, 0));
    EXPECT_EQ(m.temperature_c, 21.0);
    EXPECT_EQ(m.frames, 2u);
    EXPECT_EQ(m.seconds, 1.0);
}

}  // namespace gyro_step_test
}  // namespace
}  // namespace magcald::cli
