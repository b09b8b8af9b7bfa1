// `magcald calibrate` while the daemon owns the sensor: readings come through ReadRaw on the
// daemon's bus and the result is handed over with SetCalibration, so it applies at once.
#include "calibrate_pty.hpp"
#include "dbus_harness.hpp"

#include "magcald/io/calibration_store.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <thread>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;

// The daemon samples in wall time (SampleRate): these runs are the real pacing of the daemon's
// path. The brick turns at kSpinDegPerS, about 1.2 degrees a reading at kSampleRateHz, as a
// person's slow turn is at the HMC5883L's 75 Hz; the QMC5883L's 200 Hz is the fastest a daemon
// samples, so a whole turn takes 1.5 s instead of 4.
constexpr int kSampleRateHz = 200;
constexpr int kSpinDegPerS = 240;

DaemonOptions fast_qmc5883l() {
    DaemonOptions options = sim_options(fmt::format("[Sensor]\nSampleRate={}\n", kSampleRateHz), {"heading 0"});
    options.device = "sim:qmc5883l";
    return options;
}

// The six faces turned whole on the simulated brick (steps first_step.. of total_steps), then
// the result saved through the daemon; `handed_over` is what calibrate says the daemon did.
void turn_the_faces_and_hand_over(DaemonFixture& f, test::PtySession& pty, int first_step, int total_steps,
                                  const std::string& handed_over) {
    const char* faces[] = {"+z", "-z", "+x", "-x", "+y", "-y"};
    for (int i = 0; i < 6; ++i) {
        ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of {}", i + first_step, total_steps)))
            << test::screen_text(pty.output());
        f.control(std::string("face ") + faces[i] + " 0");
        std::this_thread::sleep_for(150ms);  // the hand's pause: 30 readings, the stillness window and more
        pty.send("\r");
        f.control(fmt::format("spin {}", kSpinDegPerS));
        ASSERT_TRUE(pty.wait_for(fmt::format("Face {} done.", faces[i]), 40s)) << test::screen_text(pty.output());
    }
    ASSERT_TRUE(pty.wait_for("Save to")) << test::screen_text(pty.output());
    pty.send("y");
    ASSERT_TRUE(pty.wait_for("The running daemon took the new calibration (SetCalibration) and applies it now; " +
                             handed_over + "\r\n"))
        << test::screen_text(pty.output());
    EXPECT_EQ(pty.wait_exit(), 0);
}

TEST(DbusCalibrate, ASixFaceRunThroughTheDaemonIsAppliedAtOnce) {
    DaemonFixture f(fast_qmc5883l());
    ASSERT_FALSE(f.client().get_bool("Calibrated"));
    test::PtySession pty({"calibrate", "--method", "six-face", "--bus", f.address(), "--samples", "60"},
                         {"TERM=dumb"});
    ASSERT_TRUE(pty.wait_for("readings come through its ReadRaw")) << test::screen_text(pty.output());
    // It said "keeping the previous one as .bak" with no previous one, and not where it saved.
    turn_the_faces_and_hand_over(f, pty, 1, 6,
                                 "it saved it to " + f.calibration_path() + " (there was no calibration file before).");
    if (HasFatalFailure()) return;

    EXPECT_TRUE(f.client().get_bool("Calibrated"));
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "six-face");
    // The daemon is the one writer: it stored the whole calibration it was handed, the quality
    // figures and the date included (calibrate itself wrote nothing).
    const Calibration stored = io::load_calibration(f.calibration_path());
    const double rms = test::demo_sim_heading_rms_error(stored, 1);
    std::printf("six-face run through the daemon: heading error %.3f deg RMS\n", rms);
    EXPECT_LE(rms, 0.5);
    EXPECT_EQ(stored.method, CalibrationMethod::SixFace);
    EXPECT_GT(stored.quality.sample_count, 300);
    EXPECT_GT(stored.quality.mean_field_ut, 20.0);
    EXPECT_GT(stored.quality.noise_ut, 0.0);
    EXPECT_FALSE(stored.date.empty());
    EXPECT_FALSE(exists(f.calibration_path() + ".bak")) << "there was no calibration before this one"; 
}

// The default method, hybrid, through the daemon: the free rotation scripted on the daemon's
// simulator, then the six whole turns; the daemon takes a hybrid calibration and applies it.
// It replaces a calibration the daemon had, which the daemon keeps as .bak, and calibrate says so.
TEST(DbusCalibrate, AHybridRunThroughTheDaemonIsAppliedAtOnce) {
    DaemonFixture f(fast_qmc5883l());
    std::string refused;
    ASSERT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {1, 2, 3}, "six-face", &refused), "") << refused;
    const std::string previous = read_text(f.calibration_path());
    test::PtySession pty({"calibrate", "--bus", f.address(), "--samples", "60"}, {"TERM=dumb"});
    ASSERT_TRUE(pty.wait_for("readings come through its ReadRaw")) << test::screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 1 of 7: free rotation")) << test::screen_text(pty.output());
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("sphere covered")) << test::screen_text(pty.output());
    for (const std::string& line : test::scripted_orientations(1500, 78)) {
        if (pty.printed("Free rotation done:")) break;
        f.control(line);
        pty.read_for(15ms);  // about 3 readings an orientation, as 40 ms at 75 Hz
    }
    ASSERT_TRUE(pty.wait_for("Free rotation done: ")) << test::screen_text(pty.output());
    turn_the_faces_and_hand_over(f, pty, 2, 7,
                                 fmt::format("it saved it to {}, keeping the previous file as {}.bak.",
                                             f.calibration_path(), f.calibration_path()));
    if (HasFatalFailure()) return;

    EXPECT_EQ(read_text(f.calibration_path() + ".bak"), previous);
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "hybrid");
    const Calibration stored = io::load_calibration(f.calibration_path());
    EXPECT_EQ(stored.method, CalibrationMethod::Hybrid);
    const double rms = test::demo_sim_heading_rms_error(stored, 1);
    std::printf("hybrid run through the daemon: heading error %.3f deg RMS\n", rms);
    EXPECT_LE(rms, 0.5);
}

// On a GY-87 the daemon owns the MPU6050 as well: calibrate cannot read its gyroscope, says so,
// and goes on with the magnetometer's steps (no gyroscope step).
TEST(DbusCalibrate, ThroughTheDaemonTheGyroscopesBiasIsNotMeasuredAndSaid) {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=50\n", {"heading 0"});
    options.device = "sim:gy87";
    DaemonFixture f(options);
    ASSERT_TRUE(eventually([&] { return f.client().get_string("AccelerometerChip") == "MPU6050"; }, 10s));
    test::PtySession pty({"calibrate", "--method", "six-face", "--bus", f.address(), "--samples", "60"},
                         {"TERM=dumb"});
    ASSERT_TRUE(pty.wait_for("The gyroscope's bias is not measured: the daemon owns the inertial chip"))
        << test::screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 1 of 6: face +Z up")) << test::screen_text(pty.output());
    pty.send("q");
    EXPECT_EQ(pty.wait_exit(), 2) << test::screen_text(pty.output());
}

}  // namespace
}  // namespace magcald::testing
