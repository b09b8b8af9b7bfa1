// `magcald read --record` on a board with a gyroscope (the simulated GY-87: one row per FIFO
// frame, t on the FIFO's sample clock, gx, gy, gz) and `magcald apply` replaying such a
// recording through the attitude filter (fused_heading, fused_pitch, fused_roll, rate_of_turn,
// filter_state): a recording of a still board against its true pose, hand-written turns against
// the rate-of-turn sign convention (positive to starboard), and the refusals.
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/io/demo_sim.hpp"

#include <gmock/gmock.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

namespace magcald::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr double kRecordDegToRad = std::numbers::pi / 180.0;

std::vector<std::string> record_cells(const std::string& line) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    for (;;) {
        const std::size_t comma = line.find(',', start);
        cells.push_back(line.substr(start, comma - start));
        if (comma == std::string::npos) return cells;
        start = comma + 1;
    }
}

// A CSV as rows of cells, the header first; empty lines dropped.
std::vector<std::vector<std::string>> record_table(const std::string& text) {
    std::vector<std::vector<std::string>> rows;
    for (const std::string& line : lines_of(text))
        if (!line.empty()) rows.push_back(record_cells(line));
    return rows;
}

// The column named `name` of `header`; a failure (and npos) when there is none.
std::size_t record_column(const std::vector<std::string>& header, const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
        ADD_FAILURE() << "no column " << name;
        return std::string::npos;
    }
    return static_cast<std::size_t>(it - header.begin());
}

// The calibration that exactly undoes the demo board's magnetometer and accelerometer (seed 1,
// the default): the fused and tilt headings of a recording are then the simulated pose's.
Calibration record_exact_calibration() {
    io::DemoOptions options;
    const auto sim = io::make_demo_sim(options);
    const sim::SensorErrors& mag = sim->model().errors();
    const sim::AccelErrors accel = io::demo_accel_sensor(options.seed).errors();
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    cal.matrix = mag.distortion.inverse();
    cal.offset_ut = mag.offset_ut;
    cal.chip = ChipModel::Hmc5883l;
    cal.accel = AccelCalibration{.matrix = (accel.scale * accel.misalignment).inverse(),
                                 .offset_g = accel.offset_g,
                                 .model = AccelModel::Mpu6050,
                                 .expected_tilt_error_deg = 0.0};
    return cal;
}

class CliRecord : public CliTest {
protected:
    // The simulated GY-87 told `commands` first; `speed`: its time runs that many times faster.
    std::vector<std::string> gy87_env(const std::string& commands, int speed = 1) {
        return {"MAGCALD_SIM_CONTROL=" + write("control", commands), "MAGCALD_SIM_SPEED=" + std::to_string(speed)};
    }
};

TEST_F(CliRecord, ReadRecordOnAGy87WritesEveryFifoFrameWithItsTimeAndTheGyroscope) {
    // Level, turning at 30 deg/s to starboard: about the body's up axis that is -30 deg/s.
    const std::string recording = path("rec.csv");
    const ProcessResult r = run_magcald(
        {"read", "--device", "sim:gy87", "--record", recording, "--count", "5", "--interval-ms", "50"},
        gy87_env("heading 0\nspin 30\n"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.err, HasSubstr("recording the gyroscope too"));
    const auto rows = record_table(io::read_file(recording, io::kMaxSampleCsvBytes));
    ASSERT_GE(rows.size(), 2u);
    EXPECT_EQ(fmt::format("{}", fmt::join(rows[0], ",")), "t,x,y,z,face,turn,ax,ay,az,gx,gy,gz");
    const std::size_t frames = rows.size() - 1;
    EXPECT_THAT(r.err, HasSubstr(fmt::format("recorded {} rows to {}", frames, recording)));
    // Five reads 50 ms apart: at least the 200 ms between the first and the last at 100 Hz.
    EXPECT_GE(frames, 15u);
    for (std::size_t i = 1; i < rows.size(); ++i) {
        const std::vector<std::string>& row = rows[i];
        ASSERT_EQ(row.size(), 12u) << i;
        // The FIFO's own clock: 10 ms a frame (100 Hz), from the first frame.
        EXPECT_NEAR(std::stod(row[0]), 0.01 * static_cast<double>(i - 1), 1e-9) << i;
        for (std::size_t c : {1u, 2u, 3u, 6u, 7u, 8u, 9u, 10u, 11u}) ASSERT_TRUE(std::isfinite(std::stod(row[c]))) << i;
        EXPECT_NEAR(std::stod(row[8]), 1.0, 0.15) << "level: +1 g up (the MPU6050's offsets and scale)";
        // The gyroscope's bias is up to 3 deg/s a axis and its scale off by up to 3 %.
        EXPECT_NEAR(std::stod(row[9]), 0.0, 4.0) << i;
        EXPECT_NEAR(std::stod(row[10]), 0.0, 4.0) << i;
        EXPECT_NEAR(std::stod(row[11]), -30.0, 5.0) << i;
    }
}

// One FIFO read takes at most 16 frames (160 ms at 100 Hz): a reading every 400 ms must take
// the backlog in several, or the FIFO (73 frames) overflows and frames are lost.
TEST_F(CliRecord, ReadingsSlowerThanABatchStillRecordEveryFrame) {
    const std::string recording = path("rec.csv");
    const ProcessResult r = run_magcald(
        {"read", "--device", "sim:gy87", "--record", recording, "--count", "4", "--interval-ms", "400"},
        gy87_env("heading 0\n"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.err, Not(HasSubstr("FIFO overflowed")));
    const std::size_t frames = record_table(io::read_file(recording, io::kMaxSampleCsvBytes)).size() - 1;
    // The 1.2 s between the first reading and the last, at 100 Hz (the first takes what came before it).
    EXPECT_GE(frames, 120u) << r.err;
}

TEST_F(CliRecord, RecordWithoutAnEndIsRefusedAndWritesNothing) {
    const ProcessResult r =
        run_magcald({"read", "--device", "sim:gy87", "--record", path("rec.csv"), "--count", "0"}, gy87_env(""));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--record needs an end: give --count N"));
    EXPECT_FALSE(std::filesystem::exists(path("rec.csv")));
}

TEST_F(CliRecord, ApplyReplaysARecordingOfAStillBoardToItsTruePose) {
    const double roll = 10, pitch = -20, yaw = 130;
    const std::string recording = path("rec.csv");
    // 140 reads 25 ms apart on a clock twice as fast: about 8 s of frames in 4 s, a magnetometer
    // reading every 6 or so frames (as at --interval-ms 50 in real time): the filter's ramp
    // (3 s), the rest detector's bias (a 2 s window) and the ramp run again. The rest detector
    // finds about 90 % of the windows at this rate (69 % with the reading every 12 frames, when
    // a loaded machine missed all four in one CI run).
    const ProcessResult read = run_magcald(
        {"read", "--device", "sim:gy87", "--record", recording, "--count", "140", "--interval-ms", "25"},
        gy87_env(fmt::format("orient {} {} {}\n", roll, pitch, yaw), 2));
    ASSERT_EQ(read.exit_code, 0) << read.err;
    const std::size_t recorded = record_table(io::read_file(recording, io::kMaxSampleCsvBytes)).size() - 1;
    ASSERT_GE(recorded, 700u) << read.err;

    const std::string cal = write("cal.conf", format_calibration(record_exact_calibration()));
    const ProcessResult apply = run_magcald({"apply", "--calibration", cal, "--input", recording});
    ASSERT_EQ(apply.exit_code, 0) << apply.err;
    EXPECT_EQ(apply.err, "");
    const auto rows = record_table(apply.out);
    ASSERT_EQ(rows.size(), recorded + 1) << "a row out for every row in";
    EXPECT_EQ(fmt::format("{}", fmt::join(rows[0], ",")),
              "x,y,z,magnitude,heading,pitch,roll,tilt_heading,fused_heading,fused_pitch,fused_roll,rate_of_turn,"
              "filter_state");
    const std::size_t state = record_column(rows[0], "filter_state");
    ASSERT_NE(state, std::string::npos);
    EXPECT_EQ(rows[1][state], "initialising");
    EXPECT_EQ(rows.back()[state], "running");
    // The last second: the fused attitude is the pose in every row, and agrees with the
    // accelerometer's tilt compensation on average (its rows carry the accelerometer's noise:
    // 3.3 mg is 0.2 deg of tilt, near a degree of heading at 65 deg of inclination).
    double tilt_east = 0, tilt_north = 0;
    for (std::size_t i = rows.size() - 100; i < rows.size(); ++i) {
        const std::vector<std::string>& row = rows[i];
        ASSERT_EQ(row.size(), 13u) << i;
        EXPECT_EQ(row[12], "running") << i;
        EXPECT_NEAR(heading_difference(std::stod(row[8]), yaw), 0.0, 1.0) << i;
        EXPECT_NEAR(std::stod(row[9]), pitch, 0.5) << i;
        EXPECT_NEAR(std::stod(row[10]), roll, 0.5) << i;
        EXPECT_NEAR(std::stod(row[11]), 0.0, 0.5) << "still: no rate of turn once the bias is learnt";
        tilt_north += std::cos(std::stod(row[7]) * kRecordDegToRad);
        tilt_east += std::sin(std::stod(row[7]) * kRecordDegToRad);
    }
    const double tilt_mean = std::atan2(tilt_east, tilt_north) / kRecordDegToRad;
    EXPECT_NEAR(heading_difference(std::stod(rows.back()[8]), tilt_mean), 0.0, 0.5);
}

TEST_F(CliRecord, ApplyRefusesAGyroscopeRecordingWithoutItsTimeColumnNamingIt) {
    const std::string cal = write("cal.conf", format_calibration(Calibration{}));
    const std::string input = write("rec.csv", "x,y,z,ax,ay,az,gx,gy,gz\n200,0,-400,0,0,1,0,0,0\n");
    const ProcessResult apply = run_magcald({"apply", "--calibration", cal, "--input", input});
    EXPECT_EQ(apply.exit_code, 1);
    EXPECT_THAT(apply.err, HasSubstr("need the time column t"));
    EXPECT_EQ(apply.out, "");
}

// A level body turning at `rate_dps` about its up axis (right hand: + turns to port) for
// `seconds` at 100 Hz, from north, with the field turning in the body as it must: 20 uT north,
// 45 uT down, in counts at 1090 LSB/G (the identity calibration's gain).
struct HandTurn {
    std::string csv;
    std::vector<double> headings_deg;  // the truth per row, clockwise from north
};
HandTurn record_hand_turn(double rate_dps, double seconds) {
    const Eigen::Vector3d field_world_ut(20.0, 0.0, -45.0);  // NWU
    HandTurn turn{"t,x,y,z,ax,ay,az,gx,gy,gz\n", {}};
    const int rows = static_cast<int>(std::lround(seconds * 100));
    for (int i = 0; i < rows; ++i) {
        const double t = i * 0.01;
        const double yaw_deg = rate_dps * t;  // about up, counterclockwise
        const Eigen::Matrix3d body_to_world = Eigen::AngleAxisd(yaw_deg * kRecordDegToRad, Eigen::Vector3d::UnitZ()).matrix();
        const Eigen::Vector3d counts = body_to_world.transpose() * field_world_ut * 10.9;
        turn.csv += fmt::format("{:.2f},{:.4f},{:.4f},{:.4f},0,0,1,0,0,{}\n", t, counts.x(), counts.y(), counts.z(), rate_dps);
        turn.headings_deg.push_back(std::fmod(360.0 - std::fmod(yaw_deg, 360.0), 360.0));
    }
    return turn;
}

TEST_F(CliRecord, AHandWrittenTurnReplaysWithTheMarineRateOfTurnSignAndTheHeadingFollows) {
    // The turn starts with the recording: no rest tells the bias, calibrate's stored one does.
    Calibration with_bias;
    with_bias.gyro_bias = GyroBias{.model = AccelModel::Mpu6050, .bias_dps = Eigen::Vector3d::Zero(), .temperature_c = 25.0};
    const std::string cal = write("cal.conf", format_calibration(with_bias));
    {
        const std::string unseeded = write("plain.conf", format_calibration(Calibration{}));
        const std::string input = write("turn.csv", record_hand_turn(10.0, 5.0).csv);
        const ProcessResult apply = run_magcald({"apply", "--calibration", unseeded, "--input", input});
        ASSERT_EQ(apply.exit_code, 0) << apply.err;
        EXPECT_EQ(record_table(apply.out).back()[12], "initialising") << "never at rest, no stored bias: not settled";
    }
    for (const double rate : {10.0, -10.0}) {
        const HandTurn turn = record_hand_turn(rate, 5.0);
        const std::string input = write("turn.csv", turn.csv);
        const ProcessResult apply = run_magcald({"apply", "--calibration", cal, "--input", input});
        ASSERT_EQ(apply.exit_code, 0) << apply.err;
        const auto rows = record_table(apply.out);
        ASSERT_EQ(rows.size(), turn.headings_deg.size() + 1);
        EXPECT_EQ(rows[1][12], "initialising");
        EXPECT_EQ(rows.back()[12], "running");
        for (std::size_t i = 1; i < rows.size(); ++i) {
            ASSERT_EQ(rows[i].size(), 13u) << i;
            // + about up is a turn to port: the rate of turn is minus it (+ to starboard), in every row
            // (the field turns, so the rest detector takes none of it for a bias).
            EXPECT_NEAR(std::stod(rows[i][11]), -rate, 0.01) << "rate " << rate << " row " << i;
            EXPECT_NEAR(heading_difference(std::stod(rows[i][4]), turn.headings_deg[i - 1]), 0.0, 0.1) << i;
        }
        // Past the 3 s ramp the fused heading is the turn's.
        for (std::size_t i = 350; i < rows.size(); ++i)
            EXPECT_NEAR(heading_difference(std::stod(rows[i][8]), turn.headings_deg[i - 1]), 0.0, 0.5)
                << "rate " << rate << " row " << i;
        // The same file gives the same output: nothing but the rows goes in.
        EXPECT_EQ(run_magcald({"apply", "--calibration", cal, "--input", input}).out, apply.out);
    }
}

}  // namespace
}  // namespace magcald::test
