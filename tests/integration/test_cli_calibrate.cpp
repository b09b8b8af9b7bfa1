// `magcald calibrate` end to end through a real pseudo-terminal against --device sim: the test
// reads the prompts and moves the simulated brick through the simulator's control file, as a
// person would move the real one.
#include "calibrate_pty.hpp"
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/core/fit.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/text.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/demo_sim.hpp"
#include "magcald/io/files.hpp"
#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/guided_hand.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <set>
#include <sstream>

namespace magcald::test {
namespace {

using namespace std::chrono_literals;

constexpr std::uint64_t kSimSeed = 5;
// The simulated sensor's time runs this many times faster than the wall clock (MAGCALD_SIM_SPEED)
// in all but the real-time runs: the same readings, a tenth of the wait.
constexpr double kTestSimSpeed = 10.0;
// The mistake-filled run presses Enter in the middle of a turn and waits for status lines that
// are redrawn at most every 100 ms of wall time: a milder speed-up keeps those in step.
constexpr double kMistakeRunSimSpeed = 4.0;
constexpr const char* kSeedFaces[] = {"+z", "-z", "+x", "-x", "+y", "-y"};

// The largest angle (degrees) between the calibrated vertical and the true one over 200 random
// poses tilted up to 60 degrees; `truth` is the demo's accelerometer, read without its noise.
double worst_vertical_error_deg(const AccelCalibration& cal, const sim::AccelSensorModel& truth, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> angle(-60.0, 60.0), yaw(0.0, 360.0);
    double worst_deg = 0;
    for (int i = 0; i < 200; ++i) {
        const Eigen::Vector3d f = sim::specific_force_g(sim::euler_orientation(angle(rng), angle(rng), yaw(rng)));
        const Eigen::Vector3d corrected = apply_accel_calibration(cal, truth.ideal_g(f));
        worst_deg = std::max(worst_deg, std::acos(std::clamp(corrected.normalized().dot(f), -1.0, 1.0)) * 180.0 /
                                            std::numbers::pi);
    }
    return worst_deg;
}

std::string upper(std::string s) {
    for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
}

// The heading error of the seed method itself on the demo sensor: fit_seed on exact, noise-free
// 0 / 180 degree positions of every face.
double seed_method_floor(const io::DemoOptions& options) {
    auto sim = io::make_demo_sim(options);
    sim::SensorModel& model = sim->model();
    Samples samples;
    for (Face face : kAllFaces) {
        for (double turn : {0.0, 180.0}) {
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
            samples.push_back({model.ideal_counts(), face, turn});
        }
    }
    return demo_sim_heading_rms_error(fit_seed(samples, {model.gain()}), options);
}

// The ellipsoid's own heading error on the demo sensor: the fit on noise-free readings at 2000
// random orientations. What it cannot remove (no gravity reference) is the sensor's rotation
// in the body: its 1 degree mount error and the rotation part of its non-orthogonality.
double ellipsoid_method_floor(const io::DemoOptions& options) {
    auto sim = io::make_demo_sim(options);
    sim::SensorModel& model = sim->model();
    std::mt19937_64 rng(3);
    std::normal_distribution<double> normal(0.0, 1.0);
    Samples samples;
    for (int i = 0; i < 2000; ++i) {
        model.set_orientation(Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
        samples.push_back({model.ideal_counts(), std::nullopt, std::nullopt});
    }
    return demo_sim_heading_rms_error(fit_ellipsoid(samples, {model.gain()}), options);
}

// MAGCALD_SIM_SENSOR for `spec`: every size spelled out, so the child's sensor is this one.
std::string sensor_variable(const sim::RandomSensorSpec& spec) {
    return fmt::format(
        "MAGCALD_SIM_SENSOR=gain_mismatch={},nonorthogonality_deg={},mount_error_deg={},soft_iron={},"
        "offset_counts={},noise_counts={}",
        spec.gain_mismatch, spec.nonorthogonality_deg, spec.mount_error_deg, spec.soft_iron, spec.offset_counts,
        spec.noise_counts);
}

class CalibratePty : public CalibrateOnSimTest {
protected:
    CalibratePty() : CalibrateOnSimTest(60) {}
    std::vector<std::string> env() const {
        return {"MAGCALD_SIM_CONTROL=" + control_, "MAGCALD_SIM_SEED=" + std::to_string(kSimSeed),
                sensor_variable(sensor_), "TERM=dumb", fmt::format("MAGCALD_SIM_SPEED={}", speed_)};
    }
    // A run whose hands act at wall-clock moments the program's pace must not outrun (Enter in
    // the middle of a turn, a bump while it measures, Ctrl-C during a turn) keeps the simulated
    // chip's real rate; so does one run a path, to keep the real pacing tested.
    void in_real_time() { speed_ = 1; }
    void at_speed(double speed) { speed_ = speed; }
    // The hand's pause: so long in the simulated sensor's time (a person's pause at real speed).
    std::chrono::milliseconds in_wall_time(std::chrono::milliseconds sim_time) const {
        return std::chrono::milliseconds(static_cast<std::int64_t>(static_cast<double>(sim_time.count()) / speed_));
    }
    void hand_pause(std::chrono::milliseconds sim_time) const { std::this_thread::sleep_for(in_wall_time(sim_time)); }
    // The simulator the program runs on (seed and sensor), to judge its calibration against.
    io::DemoOptions sim_options() const {
        io::DemoOptions options;
        options.seed = kSimSeed;
        options.sensor = sensor_;
        return options;
    }
    // q, and q again when the program asks (it does once a step is done: the work would be lost).
    static void quit(PtySession& pty) {
        pty.send("q");
        ASSERT_TRUE(pty.wait_for("q again quits")) << screen_text(pty.output());
        pty.send("q");
    }

    // Places the brick as step `step` of a seed run asks, waits for the still readings, presses Enter.
    void seed_position(PtySession& pty, int face, int position) const {
        hands(std::string("face ") + kSeedFaces[face] + (position == 0 ? " 0" : " 180"));
        hand_pause(500ms);
        pty.send("\r");
    }

    // Puts the brick on `face`, presses Enter and turns it one whole turn (and more) at 90 deg/s.
    void whole_turn(PtySession& pty, int face) const {
        hands(std::string("face ") + kSeedFaces[face] + " 0");
        hand_pause(300ms);
        pty.send("\r");
        hands("spin 90");
    }

    // Waits for the prompt of a six-face run's step for `face` (an index into kSeedFaces).
    static void await_face_step(PtySession& pty, int face) {
        ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 6: face {} up", face + 1, upper(kSeedFaces[face]))))
            << screen_text(pty.since_cursor());
    }

    // A whole turn with `face` up, which must be taken as face `taken` ("Face <taken> done.").
    void turn_until_taken(PtySession& pty, int face, int taken) const {
        whole_turn(pty, face);
        ASSERT_TRUE(pty.wait_for(fmt::format("Face {} done.", kSeedFaces[taken]))) << screen_text(pty.since_cursor());
    }

    void run_seed(PtySession& pty) const {
        for (int face = 0; face < 6; ++face) {
            for (int position = 0; position < 2; ++position) {
                const int step = face * 2 + position + 1;
                ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 12: face {} up", step, upper(kSeedFaces[face]))))
                    << screen_text(pty.since_cursor());
                seed_position(pty, face, position);
                ASSERT_TRUE(pty.wait_for(" taken.")) << screen_text(pty.since_cursor());
            }
        }
    }

    // A complete seed run, answering yes to saving the calibration.
    void save_a_seed_run(const std::vector<std::string>& extra = {}) const {
        PtySession pty(args("seed", extra), env());
        run_seed(pty);
        ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.output());
        pty.send("y");
        ASSERT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    }

    // The free rotation: Enter, then the brick turned to a new orientation every 40 ms until the
    // program says the rotation is done (it must, well before the script runs out).
    void run_free_rotation(PtySession& pty, std::size_t total_steps) const {
        ASSERT_TRUE(pty.wait_for(fmt::format("Step 1 of {}: free rotation", total_steps)))
            << screen_text(pty.since_cursor());
        hands("orient 0 0 0");
        pty.send("\r");
        ASSERT_TRUE(pty.wait_for("sphere covered")) << screen_text(pty.since_cursor());
        int used = 0;
        for (const std::string& line : scripted_orientations(1500, 77)) {
            if (pty.printed("Free rotation done:")) break;
            hands(line);
            pty.read_for(in_wall_time(40ms));
            ++used;
        }
        ASSERT_TRUE(pty.wait_for("Free rotation done: ")) << screen_text(pty.output());
        std::printf("free rotation: ended by itself after %d scripted orientations\n", used);
    }

    void run_six_face(PtySession& pty, int first_step = 1, int total_steps = 6) const {
        for (int face = 0; face < 6; ++face) {
            ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of {}: face {} up", face + first_step, total_steps,
                                                 upper(kSeedFaces[face]))))
                << screen_text(pty.since_cursor());
            whole_turn(pty, face);
            ASSERT_TRUE(pty.wait_for(fmt::format("Face {} done.", kSeedFaces[face]))) << screen_text(pty.since_cursor());
        }
    }

    // The command line as a reader would type it: files in the current directory.
    std::string shown_command(const std::vector<std::string>& command) const {
        std::string line;
        for (std::string word : command) {
            const std::string dir = dir_.string() + "/";
            if (word.find(dir) != std::string::npos) word.replace(word.find(dir), dir.size(), "");
            line += " " + word;
        }
        return line;
    }

    // The screen as a 100-column terminal shows it (the program wraps as wrap_text does; the
    // pty is wider, so that the tests can wait for whole messages).
    std::string docs_screen(PtySession& pty) const { return wrap_text(without_dir(screen_text(pty.output())), 100); }
    std::string without_dir(std::string text) const {
        const std::string dir = dir_.string() + "/";
        for (auto pos = text.find(dir); pos != std::string::npos; pos = text.find(dir)) text.erase(pos, dir.size());
        return text;
    }

    sim::RandomSensorSpec sensor_;  // the simulated sensor's error sizes (default: the demo's)
    double speed_ = kTestSimSpeed;  // MAGCALD_SIM_SPEED
};

TEST_F(CalibratePty, ASixFaceRunSavesACalibrationGoodToHalfADegree) {
    const auto command = args("six-face", {"--record", path("run.csv"), "--plot", path("run.svg")});
    PtySession pty(command, env());
    run_six_face(pty);
    ASSERT_TRUE(pty.wait_for("Verdict:       GOOD")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Save to"));
    pty.send("y");
    ASSERT_TRUE(pty.wait_for("Saved to"));
    EXPECT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());

    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::SixFace);
    const double rms = demo_sim_heading_rms_error(cal, kSimSeed);
    std::printf("six-face pty run: heading error %.3f deg RMS\n", rms);
    EXPECT_LE(rms, 0.5);
    EXPECT_NE(io::read_file(path("run.svg")).find("</svg>"), std::string::npos);
    // docs/calibration.md's transcript and plot come from this run (MAGCALD_DOCS_DIR keeps them).
    if (const char* docs = std::getenv("MAGCALD_DOCS_DIR")) {
        io::write_file_atomically(std::string(docs) + "/calibrate-transcript.txt",
                                  "$ magcald" + shown_command(command) + "\n" + docs_screen(pty));
        io::write_file_atomically(std::string(docs) + "/calibrate-plot.svg", io::read_file(path("run.svg")));
    }

    // The recording refits offline to the same calibration.
    const auto refit = run_magcald({"fit", "--method", "six-face", "--input", path("run.csv"), "--output",
                                    path("refit.conf")});
    ASSERT_EQ(refit.exit_code, 0) << refit.err;
    const Calibration again = io::load_calibration(path("refit.conf"));
    EXPECT_LT((again.matrix - cal.matrix).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LT((again.offset_ut - cal.offset_ut).cwiseAbs().maxCoeff(), 1e-4);
}

TEST_F(CalibratePty, ASeedRunSavesACalibrationAndItsRecordingRefits) {
    ASSERT_NO_FATAL_FAILURE(save_a_seed_run({"--record", path("run.csv")}));

    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::Seed);
    const double rms = demo_sim_heading_rms_error(cal, kSimSeed);
    // The paper's method drops the per-axis gains (six-face.md), so on this sensor it cannot
    // reach 0.5 degrees however carefully it is run. What the procedure must do is not add to
    // that: the run has to land within 0.2 degrees of the seed fit on perfect, noise-free positions.
    const double floor = seed_method_floor(sim_options());
    std::printf("seed pty run: heading error %.3f deg RMS (the seed method's own floor here: %.3f)\n", rms, floor);
    EXPECT_LE(std::abs(rms - floor), 0.2);

    const auto refit = run_magcald({"fit", "--method", "seed", "--input", path("run.csv"), "--output",
                                    path("refit.conf")});
    ASSERT_EQ(refit.exit_code, 0) << refit.err;
    const Calibration again = io::load_calibration(path("refit.conf"));
    EXPECT_LT((again.matrix - cal.matrix).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LT((again.offset_ut - cal.offset_ut).cwiseAbs().maxCoeff(), 1e-4);
}

// What the seed method can do: on a sensor whose axes have matched gains and no soft iron (the
// errors it cannot remove), with the demo's skew, mount error, offsets and noise, a complete run
// is good to half a degree.
TEST_F(CalibratePty, ASeedRunOnAMatchedGainSensorIsGoodToHalfADegree) {
    sensor_.gain_mismatch = 0;
    sensor_.soft_iron = 0;
    ASSERT_NO_FATAL_FAILURE(save_a_seed_run());

    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::Seed);
    const double rms = demo_sim_heading_rms_error(cal, sim_options());
    std::printf("seed pty run, matched gains, no soft iron: heading error %.3f deg RMS (seed floor here: %.3f)\n",
                rms, seed_method_floor(sim_options()));
    EXPECT_LE(rms, 0.5);
}

// #24: the short half turn is warned at its step; left as it is, the verdict names +y and -y,
// and v redoes just those two faces (four positions, not ten), keeping the rest, then saves.
TEST_F(CalibratePty, AShortHalfTurnIsWarnedAtItsStepAndTheNamedFacesAloneAreRedone) {
    PtySession pty(args("seed"), env());
    const auto position = [&](int face, int pos, double turn) {
        hands(fmt::format("face {} {}", kSeedFaces[face], turn));
        hand_pause(500ms);
        pty.send("\r");
        ASSERT_TRUE(pty.wait_for(" taken.")) << screen_text(pty.since_cursor());
        (void)pos;
    };
    for (int face = 0; face < 6; ++face) {
        for (int pos = 0; pos < 2; ++pos) {
            ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 12: face {} up", face * 2 + pos + 1, upper(kSeedFaces[face]))))
                << screen_text(pty.since_cursor());
            const bool short_turn = face == 4 && pos == 1;
            ASSERT_NO_FATAL_FAILURE(position(face, pos, pos == 0 ? 0.0 : short_turn ? 150.0 : 180.0));
            if (short_turn) {
                ASSERT_TRUE(pty.wait_for("The two positions of face +y look less than half a turn apart"))
                    << screen_text(pty.since_cursor());
                ASSERT_TRUE(pty.wait_for("Press r to take the second position again"));
            }
        }
    }
    ASSERT_TRUE(pty.wait_for("v = redo faces +y and -y (as the verdict says)")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("p = pick a face to redo; the other faces are kept"));
    pty.send("v");
    ASSERT_TRUE(pty.wait_for("Redoing faces +y and -y; the other faces are kept.")) << screen_text(pty.since_cursor());
    for (int face = 4; face < 6; ++face) {
        for (int pos = 0; pos < 2; ++pos) {
            ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 12: face {} up", face * 2 + pos + 1, upper(kSeedFaces[face]))))
                << screen_text(pty.since_cursor());
            ASSERT_NO_FATAL_FAILURE(position(face, pos, pos == 0 ? 0.0 : 180.0));
        }
    }
    ASSERT_TRUE(pty.wait_for("Verdict:       ")) << screen_text(pty.since_cursor());
    EXPECT_FALSE(pty.printed("REDO")) << screen_text(pty.since_cursor());
    ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.since_cursor());
    EXPECT_FALSE(pty.printed("Step 1 of 12")) << "the kept faces were not asked for again";
    EXPECT_FALSE(pty.printed("v = redo")) << "the faces redone are no longer named";
    pty.send("y");
    ASSERT_TRUE(pty.wait_for("Saved to")) << screen_text(pty.since_cursor());
    EXPECT_EQ(pty.wait_exit(), 0);
    const double rms = demo_sim_heading_rms_error(io::load_calibration(path("cal.conf")), sim_options());
    EXPECT_LE(std::abs(rms - seed_method_floor(sim_options())), 0.1) << "as good as a run without the short turn";
}

// p picks any face, by its number; another key goes back to the question.
TEST_F(CalibratePty, AnyFacePickedAtTheEndIsRedoneAlone) {
    PtySession pty(args("seed"), env());
    ASSERT_NO_FATAL_FAILURE(run_seed(pty));
    ASSERT_TRUE(pty.wait_for("p = pick a face to redo")) << screen_text(pty.output());
    EXPECT_FALSE(pty.printed("v = redo")) << "a good run names no face";
    pty.send("p");
    ASSERT_TRUE(pty.wait_for("Redo which face? 1 = +x, 2 = -x, 3 = +y, 4 = -y, 5 = +z, 6 = -z"));
    pty.send("x");  // not a number: back to the question
    ASSERT_TRUE(pty.wait_for("p = pick a face to redo"));
    pty.send("p");
    ASSERT_TRUE(pty.wait_for("Redo which face?"));
    pty.send("2");
    ASSERT_TRUE(pty.wait_for("Redoing face -x; the other faces are kept.")) << screen_text(pty.since_cursor());
    for (int pos = 0; pos < 2; ++pos) {
        ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 12: face -X up", 6 + pos + 1))) << screen_text(pty.since_cursor());
        hands(fmt::format("face -x {}", pos == 0 ? 0 : 180));
        hand_pause(500ms);
        pty.send("\r");
        ASSERT_TRUE(pty.wait_for(" taken.")) << screen_text(pty.since_cursor());
    }
    ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.since_cursor());
    pty.send("q");
    EXPECT_EQ(pty.wait_exit(), 2);
}

// The issue's case: a half-turn made 150 degrees was called GOOD at about 0.66 where the
// heading was off by 7. The verdict now says which faces and what went wrong, and nothing is
// saved unless asked.
TEST_F(CalibratePty, ASeedHalfTurnMadeShortIsNamedInTheVerdict) {
    PtySession pty(args("seed"), env());
    for (int face = 0; face < 6; ++face) {
        for (int position = 0; position < 2; ++position) {
            const int step = face * 2 + position + 1;
            ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 12: face {} up", step, upper(kSeedFaces[face]))))
                << screen_text(pty.since_cursor());
            const bool short_turn = face == 4 && position == 1;  // +y's second position
            hands(std::string("face ") + kSeedFaces[face] + (position == 0 ? " 0" : short_turn ? " 150" : " 180"));
            hand_pause(500ms);
            pty.send("\r");
            ASSERT_TRUE(pty.wait_for(" taken.")) << screen_text(pty.since_cursor());
        }
    }
    ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.output());
    // The reasons are wrapped at the terminal's width: read them as one line.
    std::string screen = screen_text(pty.output());
    std::replace(screen.begin(), screen.end(), '\n', ' ');
    for (auto pos = screen.find("  "); pos != std::string::npos; pos = screen.find("  ")) screen.erase(pos, 1);
    EXPECT_EQ(screen.find("Verdict: GOOD"), std::string::npos) << screen;
    EXPECT_NE(screen.find("Most of it is faces +y and -y"), std::string::npos) << screen;
    EXPECT_NE(screen.find("as when two positions are not 180 degrees apart"), std::string::npos) << screen;
    pty.send("q");  // at the save prompt q quits at once: nothing is saved either way
    EXPECT_TRUE(pty.wait_for("Not saved. Nothing was written; the existing calibration is untouched."))
        << screen_text(pty.since_cursor());
    EXPECT_EQ(pty.wait_exit(), 2);
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(CalibratePty, ASaturatedReadingIsCaughtAndTheStepIsNotTaken) {
    PtySession pty(args("seed"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 12: face +Z up"));
    hands("face +z 0");
    hands("saturate on");  // a magnet next to the brick
    ASSERT_TRUE(pty.wait_for("reading SATURATED (-4096)")) << screen_text(pty.output());
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("A reading saturated (-4096): the field here is too strong for the sensor."))
        << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("measure +z again."));
    // Still saturated: nothing may be taken meanwhile. Not a fixed wait: ten more readings shown
    // by the program itself, all saturated.
    for (int shown = 0; shown < 10; ++shown)
        ASSERT_TRUE(pty.wait_for("reading SATURATED (-4096)")) << "reading " << shown << "\n" << screen_text(pty.output());
    EXPECT_EQ(pty.output().find(" taken."), std::string::npos) << screen_text(pty.output());

    hands("saturate off");  // the magnet taken away: the same step goes on
    seed_position(pty, 0, 0);
    ASSERT_TRUE(pty.wait_for("Face +z, position 0 taken.")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 2 of 12: face +Z up"));
    quit(pty);
    ASSERT_TRUE(pty.wait_for("Nothing was written"));
    EXPECT_EQ(pty.wait_exit(), 2);
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(CalibratePty, QuitLeavesTheExistingCalibrationUntouched) {
    const std::string before = "# the previous calibration\n";
    write("cal.conf", before);
    PtySession pty(args("seed"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 12"));
    seed_position(pty, 0, 0);
    ASSERT_TRUE(pty.wait_for(" taken."));
    // q with work done asks first (it once quit at once after five faces); another key goes on.
    pty.send("q");
    ASSERT_TRUE(pty.wait_for("Quit? The step done would be lost. q again quits; Enter goes on."))
        << screen_text(pty.output());
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("Going on.")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 2 of 12")) << "the prompt of the step it was on, again";
    pty.send("q");
    ASSERT_TRUE(pty.wait_for("q again quits"));
    pty.send("q");
    ASSERT_TRUE(pty.wait_for("Nothing was written"));
    EXPECT_EQ(pty.wait_exit(), 2);
    EXPECT_EQ(io::read_file(path("cal.conf")), before);
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf.bak")));
}

// One I2C error ended the program and lost every face done. A glitch is retried unseen; a
// sensor gone for good pauses the run with plain words, and Enter goes on once it is back.
TEST_F(CalibratePty, ALostSensorPausesTheRunAndTheFacesDoneAreKept) {
    PtySession pty(args("six-face"), env());
    auto step = [&](int face) { await_face_step(pty, face); };
    auto turn = [&](int face) { turn_until_taken(pty, face, face); };
    step(0);
    turn(0);
    step(1);
    hands("fault eio 2");  // two failed transfers in the turn: retried, nobody is bothered
    turn(1);
    EXPECT_EQ(pty.output().find("stopped answering"), std::string::npos) << screen_text(pty.output());
    step(2);
    hands("unplug");
    ASSERT_TRUE(pty.wait_for("The sensor stopped answering (")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Check the wiring and the board's power. Enter tries again; q quits. The 2 steps done "
                             "so far are kept."))
        << screen_text(pty.output());
    EXPECT_EQ(pty.output().find("magcald: "), std::string::npos) << "no low-level error line: the program goes on";
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("Still no answer (")) << screen_text(pty.output());
    hands("replug");  // a power cycle: the chip is back with its reset defaults
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("The sensor answers again: go on with this step.")) << screen_text(pty.output());
    turn(2);
    for (int face = 3; face < 6; ++face) {
        step(face);
        turn(face);
    }
    ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.output());
    pty.send("y");
    EXPECT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::SixFace);
    EXPECT_LE(demo_sim_heading_rms_error(cal, kSimSeed), 0.5) << "the faces before and after the pause fit together";
}

// A bad output path was found after all six faces, and the result lost.
TEST_F(CalibratePty, AnOutputThatCannotBeWrittenIsRefusedBeforeTheFirstStep) {
    auto command = args("six-face");
    const auto output = std::find(command.begin(), command.end(), "--output");
    *(output + 1) = path("no-such-folder/cal.conf");
    PtySession pty(command, env());
    EXPECT_EQ(pty.wait_exit(), 1) << screen_text(pty.output());
    EXPECT_NE(screen_text(pty.output()).find("cannot save to " + path("no-such-folder/cal.conf") + ": the folder " +
                                             path("no-such-folder") + " does not exist; choose another --output"),
              std::string::npos)
        << screen_text(pty.output());
    EXPECT_EQ(pty.output().find("Step 1"), std::string::npos) << "refused before any work";
}

// The prompt named only y while Enter saved; the goodbye said "Nothing was written" after the
// recording was; "the previous file, if any" now says which; the header names the command.
TEST_F(CalibratePty, ThePromptsAndTheGoodbyeSayWhatIsTrue) {
    {
        PtySession pty(args("six-face", {"--record", path("run.csv")}), env());
        ASSERT_TRUE(pty.wait_for("Six-face calibration, method six-face: one whole turn on each face."));
        run_six_face(pty);
        ASSERT_TRUE(pty.wait_for("Save to " + path("cal.conf") + "? y or Enter = save, r = redo the last step"))
            << screen_text(pty.output());
        pty.send("q");
        ASSERT_TRUE(pty.wait_for("The calibration was not saved (the existing one is untouched); written: " +
                                 path("run.csv") + "."))
            << screen_text(pty.output());
        EXPECT_EQ(pty.output().find("Nothing was written"), std::string::npos);
        EXPECT_EQ(pty.wait_exit(), 2);
        EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
    }
    PtySession pty(args("six-face"), env());
    run_six_face(pty);
    ASSERT_TRUE(pty.wait_for("y or Enter = save")) << screen_text(pty.output());
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("Saved to " + path("cal.conf") + " (there was no previous calibration)."))
        << screen_text(pty.output());
    EXPECT_EQ(pty.wait_exit(), 0);
    EXPECT_EQ(io::read_file(path("cal.conf")).rfind("# magcald calibration file, written by `magcald calibrate "
                                                    "--method six-face`.\n", 0),
              0u);
}

TEST_F(CalibratePty, TheSeedRunIsTitledAsThePapersMethod) {
    PtySession pty(args("seed"), env());
    ASSERT_TRUE(pty.wait_for("Face calibration, the paper's method (seed): two positions 180 degrees apart on each "
                             "face."))
        << screen_text(pty.output());
    EXPECT_EQ(pty.output().find("Six-face calibration"), std::string::npos);
}

TEST_F(CalibratePty, CtrlCRestoresTheTerminalAndWritesNothing) {
    in_real_time();  // Ctrl-C must come in the middle of the turn
    const std::string before = "# the previous calibration\n";
    write("cal.conf", before);
    PtySession pty(args("six-face", {"--record", path("run.csv")}), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 6"));
    whole_turn(pty, 0);
    hand_pause(1s);
    const termios during = pty.terminal_settings();
    EXPECT_EQ(during.c_lflag & (ICANON | ECHO), 0u) << "keys are read one by one while it runs";
    pty.send("\x03");
    ASSERT_TRUE(pty.wait_for("Interrupted.")) << screen_text(pty.output());
    EXPECT_EQ(pty.wait_exit(), 130);
    const termios after = pty.terminal_settings();
    EXPECT_NE(after.c_lflag & ICANON, 0u);
    EXPECT_NE(after.c_lflag & ECHO, 0u);
    EXPECT_EQ(io::read_file(path("cal.conf")), before);
    EXPECT_FALSE(std::filesystem::exists(path("run.csv")));
}

TEST_F(CalibratePty, SigintFromOutsideAlsoLeavesFilesAlone) {
    PtySession pty(args("seed"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 12"));
    ::kill(pty.pid(), SIGINT);
    EXPECT_EQ(pty.wait_exit(), 130);
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(CalibratePty, RedoAndBackGoToTheRightStep) {
    PtySession pty(args("seed"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 12: face +Z up"));
    seed_position(pty, 0, 0);
    ASSERT_TRUE(pty.wait_for("Face +z, position 0 taken."));
    ASSERT_TRUE(pty.wait_for("Step 2 of 12"));
    pty.send("r");  // redo the position just taken
    ASSERT_TRUE(pty.wait_for("The last step is dropped"));
    ASSERT_TRUE(pty.wait_for("Step 1 of 12: face +Z up"));
    seed_position(pty, 0, 0);
    ASSERT_TRUE(pty.wait_for("Step 2 of 12"));
    seed_position(pty, 0, 1);
    ASSERT_TRUE(pty.wait_for("Step 3 of 12: face -Z up"));
    seed_position(pty, 1, 0);
    ASSERT_TRUE(pty.wait_for("Face -z, position 0 taken."));
    pty.send("b");  // back a face: to +z, dropping it and the -z position
    ASSERT_TRUE(pty.wait_for("Back to face +z."));
    ASSERT_TRUE(pty.wait_for("Step 1 of 12: face +Z up"));
    pty.send("q");
    EXPECT_EQ(pty.wait_exit(), 2);
}

TEST_F(CalibratePty, AMovedPositionIsCaughtAndMeasuredAgain) {
    in_real_time();  // the bump must land while the status says it measures
    PtySession pty(args("seed", {}, 150), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 12"));
    seed_position(pty, 0, 0);
    ASSERT_TRUE(pty.wait_for("  measuring ")) << screen_text(pty.output());
    hands("spin 20");  // bumped while it measures
    ASSERT_TRUE(pty.wait_for("moved while it was being measured")) << screen_text(pty.output());
    seed_position(pty, 0, 0);
    ASSERT_TRUE(pty.wait_for("Face +z, position 0 taken."));
    quit(pty);
    EXPECT_EQ(pty.wait_exit(), 2);
}

TEST_F(CalibratePty, APositionNotTurnedIsCaught) {
    PtySession pty(args("seed"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 12"));
    seed_position(pty, 0, 0);
    ASSERT_TRUE(pty.wait_for("Step 2 of 12"));
    hands("face +z 4");  // nudged, not turned
    hand_pause(500ms);
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("the brick was not turned")) << screen_text(pty.output());
    seed_position(pty, 0, 1);
    ASSERT_TRUE(pty.wait_for("Face +z, position 180 taken."));
    quit(pty);
    EXPECT_EQ(pty.wait_exit(), 2);
}

TEST_F(CalibratePty, TheSameFaceTwiceIsCaught) {
    PtySession pty(args("six-face"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 6"));
    whole_turn(pty, 0);
    ASSERT_TRUE(pty.wait_for("Step 2 of 6: face -Z up"));
    whole_turn(pty, 0);  // +z up again
    ASSERT_TRUE(pty.wait_for("reads the same as face +z")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 2 of 6: face -Z up"));
    quit(pty);
    EXPECT_EQ(pty.wait_exit(), 2);
}

// A run with the mistakes people make, each told in words that lead out of it, ending in a
// good calibration: Enter with nothing turning, the same face twice, the wrong face up, a face
// put up a step early (taken, then found and redone with b), Enter mid-turn, a tip, a lost
// sensor, q with work done. docs/calibrate-mistakes-transcript.txt is this run's screen
// (MAGCALD_DOCS_DIR keeps it).
TEST_F(CalibratePty, AMistakeFilledRunIsLedOutOfEveryMistakeAndEndsGood) {
    at_speed(kMistakeRunSimSpeed);  // Enter must come in the middle of a turn, the status in time
    const auto command = args("six-face");
    PtySession pty(command, env());
    auto wait = [&](const std::string& text) {
        ASSERT_TRUE(pty.wait_for(text)) << "waiting for: " << text << "\n" << screen_text(pty.since_cursor());
    };
    auto step = [&](int face) { await_face_step(pty, face); };
    auto turn_to_done = [&](int face, int taken) { turn_until_taken(pty, face, taken); };
    step(0);
    hands("face +z 0");
    hand_pause(300ms);
    pty.send("\r");
    wait("Nothing is turning: turn the brick slowly about the vertical, face +z up");
    hands("spin 90");
    wait("Face +z done.");
    step(1);
    whole_turn(pty, 0);  // +z up again
    wait("This face reads the same as face +z, which is done already.");
    step(1);
    turn_to_done(1, 1);
    step(2);
    whole_turn(pty, 1);  // left on -z
    wait("The z reading held steady while the brick turned, and x did not: -z (it reads as face -z did) is up, "
         "not +x.");
    step(2);
    turn_to_done(3, 2);  // -x up, a step early: nothing can tell yet
    step(3);
    whole_turn(pty, 3);
    wait("If -x is up now, face +x was measured with the wrong face up: press b to redo face +x.");
    pty.send("b");
    wait("Back to face +x, to measure it again with +x up.");
    step(2);
    turn_to_done(2, 2);
    step(3);
    turn_to_done(3, 3);
    step(4);
    hands("face +y 0");
    hand_pause(300ms);
    pty.send("\r");
    hands("spin 45");
    hand_pause(1500ms);
    pty.send("\r");
    wait("% done: keep turning the brick about the vertical, face +y up, until the bar is full.");
    hands("tilt 0 15");  // tipped 15 degrees (about the other world axis a tip hardly moves the reading)
    wait("The brick tipped or left face +y while turning; the turn is thrown away.");
    hands("tilt 0 0");
    turn_to_done(4, 4);
    step(5);
    pty.send("q");
    wait("Quit? The 5 steps done would be lost. q again quits; Enter goes on.");
    pty.send("\r");
    wait("Going on.");
    step(5);
    hands("unplug");
    wait("The sensor stopped answering (");
    hands("replug");
    pty.send("\r");
    wait("The sensor answers again: go on with this step.");
    turn_to_done(5, 5);
    wait("Verdict:       GOOD");
    wait("Save to");
    pty.send("y");
    wait("Saved to");
    EXPECT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    const double rms = demo_sim_heading_rms_error(io::load_calibration(path("cal.conf")), kSimSeed);
    std::printf("mistake-filled pty run: heading error %.3f deg RMS\n", rms);
    EXPECT_LE(rms, 0.5) << "the mistakes left nothing in the calibration";
    if (const char* docs = std::getenv("MAGCALD_DOCS_DIR")) {
        io::write_file_atomically(std::string(docs) + "/calibrate-mistakes-transcript.txt",
                                  "$ magcald" + shown_command(command) + "\n" + docs_screen(pty));
    }
}

// Text is wrapped to the terminal's width, at spaces: a sentence survives whole, no line is wider.
TEST_F(CalibratePty, TextWrapsToTheTerminalsWidthBetweenWords) {
    constexpr std::size_t kColumns = 50;
    PtySession pty(args("six-face"), env(), kColumns);
    ASSERT_TRUE(pty.wait_for("Step 1 of 6"));
    whole_turn(pty, 2);  // the wrong face: a long message, then the step's prompt again
    ASSERT_TRUE(pty.wait_for("is up, not +z.")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 1 of 6")) << screen_text(pty.output());
    pty.send("q");
    EXPECT_EQ(pty.wait_exit(), 2);
    const std::string screen = screen_text(pty.output());
    std::string joined;  // the lines joined again with spaces, without their indents
    std::size_t start = 0;
    while (start <= screen.size()) {
        const std::size_t end = std::min(screen.find('\n', start), screen.size());
        const std::string line = screen.substr(start, end - start);
        EXPECT_LE(text_columns(line), kColumns) << "too wide: '" << line << "'";
        joined += line.substr(std::min(line.find_first_not_of(' '), line.size())) + " ";
        start = end + 1;
    }
    EXPECT_NE(joined.find("Put the brick flat with +Z up and press Enter. Then turn it slowly by hand, one whole "
                          "turn, keeping it flat on the table with +Z up (about 20 seconds); it ends by itself when "
                          "the turn is covered."),
              std::string::npos)
        << screen;
    EXPECT_NE(joined.find("±x is up, not +z. Put the brick down with +z up and press Enter to turn again."),
              std::string::npos)
        << screen;
}

// The wrong face up is named from the reading that held steady, not called a tip.
TEST_F(CalibratePty, TheWrongFaceUpIsNamed) {
    PtySession pty(args("six-face"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 6"));
    whole_turn(pty, 0);
    ASSERT_TRUE(pty.wait_for("Step 2 of 6: face -Z up"));
    whole_turn(pty, 2);  // +x up
    ASSERT_TRUE(pty.wait_for("The x reading held steady while the brick turned, and z did not: ±x is up, not -z."))
        << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 2 of 6: face -Z up")) << "the same step again, the face done kept";
    quit(pty);
    EXPECT_EQ(pty.wait_exit(), 2);
}

// The loop the issue found: -x put up for +x is taken, and the right -x step then "reads the
// same as face +x" every time. The message names b, and b leads to +x.
TEST_F(CalibratePty, AFaceMeasuredOnTheWrongStepIsRedoneWithB) {
    PtySession pty(args("six-face"), env());
    for (int face = 0; face < 2; ++face) {
        ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 6", face + 1)));
        whole_turn(pty, face);
    }
    ASSERT_TRUE(pty.wait_for("Step 3 of 6: face +X up"));
    whole_turn(pty, 3);  // -x put up early
    ASSERT_TRUE(pty.wait_for("Step 4 of 6: face -X up"));
    whole_turn(pty, 3);
    ASSERT_TRUE(pty.wait_for("press b to redo face +x.")) << screen_text(pty.output());
    pty.send("b");
    ASSERT_TRUE(pty.wait_for("Back to face +x, to measure it again with +x up.")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Step 3 of 6: face +X up"));
    whole_turn(pty, 2);
    ASSERT_TRUE(pty.wait_for("Step 4 of 6: face -X up"));
    whole_turn(pty, 3);
    ASSERT_TRUE(pty.wait_for("Step 5 of 6: face +Y up")) << screen_text(pty.output());
    quit(pty);
    EXPECT_EQ(pty.wait_exit(), 2);
}

TEST_F(CalibratePty, AnEllipsoidRunTurnedThroughScriptedOrientationsEndsByItselfAndSaves) {
    const auto command = args("ellipsoid", {"--record", path("run.csv"), "--plot", path("run.svg")});
    PtySession pty(command, env());
    ASSERT_NO_FATAL_FAILURE(run_free_rotation(pty, 1));
    ASSERT_TRUE(pty.wait_for("All steps done.")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Method ellipsoid, "));
    ASSERT_TRUE(pty.wait_for("Coverage:      "));
    ASSERT_TRUE(pty.wait_for("Verdict:       ")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Without a gravity reference")) << "the verdict names the ellipsoid's limit";
    ASSERT_TRUE(pty.wait_for("Save to"));
    pty.send("y");
    ASSERT_TRUE(pty.wait_for("Saved to"));
    EXPECT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    // The live map was shown, with empty cells marked while the sphere filled, its rows named by
    // the pose that shows them and the turn to make next under it.
    EXPECT_NE(pty.output().find("  level  "), std::string::npos);
    EXPECT_NE(pty.output().find("  next: turn it "), std::string::npos);
    EXPECT_NE(pty.output().find(" . "), std::string::npos);

    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::Ellipsoid);
    EXPECT_GE(cal.quality.coverage_percent, 85.0);
    const double rms = demo_sim_heading_rms_error(cal, sim_options());
    const double floor = ellipsoid_method_floor(sim_options());
    std::printf("ellipsoid pty run: heading error %.3f deg RMS (the ellipsoid's own floor on this sensor: %.3f)\n",
                rms, floor);
    EXPECT_LE(std::abs(rms - floor), 0.3) << "the procedure must add little to what the method leaves";
    EXPECT_LT(rms, demo_sim_heading_rms_error(Calibration{}, sim_options()) / 5.0) << "and it calibrates";

    const std::string svg = io::read_file(path("run.svg"));
    EXPECT_NE(svg.find("free rotation: directions of the corrected readings"), std::string::npos);
    const auto refit = run_magcald({"fit", "--method", "ellipsoid", "--input", path("run.csv"), "--output",
                                    path("refit.conf")});
    ASSERT_EQ(refit.exit_code, 0) << refit.err;
    const Calibration again = io::load_calibration(path("refit.conf"));
    EXPECT_LT((again.matrix - cal.matrix).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LT((again.offset_ut - cal.offset_ut).cwiseAbs().maxCoeff(), 1e-4);
}

// The status block the screen shows last: what follows the last redraw's clearing codes.
std::string last_status_block(const std::string& raw) {
    const std::size_t clear = std::max(raw.rfind("\r\x1b[K"), raw.rfind("\x1b[A\x1b[K"));
    if (clear == std::string::npos) return {};
    std::string block = raw.substr(clear);
    for (const char* code : {"\r", "\x1b[A", "\x1b[K"})
        for (auto at = block.find(code); at != std::string::npos; at = block.find(code)) block.erase(at, std::strlen(code));
    return block;
}

// #24 item 1: the sensor held completely still through the free rotation once filled the map
// to 100 % through the noise, and Enter then said 3 %. Now the map waits, and the screen, the
// figure and Enter's answer agree.
TEST_F(CalibratePty, AFreeRotationHeldStillShowsNoMapAndEnterSaysTheReadingsHardlyMoved) {
    PtySession pty(args("ellipsoid"), env());
    ASSERT_TRUE(pty.wait_for("Step 1 of 1: free rotation")) << screen_text(pty.output());
    hands("orient 0 0 0");
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("sphere covered")) << screen_text(pty.since_cursor());
    // 17 s of the sensor's time, as the issue held it: 1200 readings or more on the status line.
    std::string block;
    const std::regex readings("([0-9]+) readings");
    for (int waited = 0; waited < 600; ++waited) {
        pty.read_for(100ms);
        block = last_status_block(pty.output());
        std::smatch count;
        if (std::regex_search(block, count, readings) && std::stoi(count[1]) >= 1200) break;
    }
    EXPECT_NE(block.find("map: not yet (turn it: the readings have hardly moved)"), std::string::npos) << block;
    EXPECT_NE(block.find("sphere covered [....................]   0 %"), std::string::npos) << block;
    EXPECT_EQ(block.find('#'), std::string::npos) << block;
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("Not yet: the readings have hardly moved")) << screen_text(pty.since_cursor());
    pty.send("q");  // no step done yet: q quits at once
    EXPECT_EQ(pty.wait_exit(), 2);
}

// What a person takes from the screen's "next: turn it ..." line: the sides in its brackets
// ("(+X down)", "(+X -Y)", "(-Y) points to magnetic north") pointed down, or north.
std::optional<sim::HandAim> aim_from_screen(const std::string& block) {
    static const std::regex kNext(R"(next: turn it [^(\n]*\(([^)]*)\)([^\n]*))");
    std::smatch match;
    if (!std::regex_search(block, match, kNext)) return std::nullopt;
    Eigen::Vector3d side = Eigen::Vector3d::Zero();
    std::istringstream words(match[1].str());
    for (std::string word; words >> word;) {
        if (word.size() != 2 || (word[0] != '+' && word[0] != '-')) continue;
        const int axis = word[1] - 'X';
        if (axis >= 0 && axis < 3) side[axis] = word[0] == '+' ? 1.0 : -1.0;
    }
    if (side.isZero()) return std::nullopt;
    const bool north = match[2].str().find("magnetic north") != std::string::npos;
    return sim::HandAim{side.normalized(), north ? Eigen::Vector3d(1, 0, 0) : Eigen::Vector3d(0, 0, -1)};
}

// A person who reads only the screen: after Enter they turn the sensor about (no map yet),
// then, every 1.5 s, do what the line under the map says, smoothly, at a hand's 60 deg/s, until
// the free rotation ends by itself. docs/calibrate-guided-transcript.txt is this run: the screen
// each time the named turn changed (MAGCALD_DOCS_DIR keeps it).
TEST_F(CalibratePty, AFreeRotationGuidedByTheNamedTurnsAloneReachesTheEnd) {
    const auto command = args("ellipsoid");
    PtySession pty(command, env(), 100);
    ASSERT_TRUE(pty.wait_for("Step 1 of 1: free rotation")) << screen_text(pty.output());
    hands("orient 0 0 0");  // held level, the right way up, as the prompt asks
    pty.send("\r");
    ASSERT_TRUE(pty.wait_for("sphere covered")) << screen_text(pty.since_cursor());
    constexpr double kHandHz = 25.0;  // the hand's poses a second of the sensor's time
    sim::GuidedHandOptions hand_options;
    hand_options.sample_rate_hz = kHandHz;
    sim::GuidedHand hand(hand_options, 31);
    std::string transcript = "$ magcald" + shown_command(command) + "\n" + without_dir(screen_text(pty.output()));
    std::string named;  // the turn last read
    std::set<std::string> distinct;
    const int limit = static_cast<int>(120 * kHandHz);  // two minutes of the sensor's time
    int tick = 0;
    for (; tick < limit && !pty.printed("Free rotation done:"); ++tick) {
        if (tick % static_cast<int>(1.5 * kHandHz) == 0) {
            const std::string block = last_status_block(pty.output());
            const std::optional<sim::HandAim> aim = aim_from_screen(block);
            hand.aim(aim);
            const std::size_t at = block.find("next: turn it ");
            const std::string line = at == std::string::npos ? std::string() : block.substr(at, block.find('\n', at) - at);
            if (line != named && block.find("sphere covered") != std::string::npos) {
                named = line;
                if (aim) distinct.insert(line);
                transcript += fmt::format("\n[the screen {:.1f} s into the turn; the hand {}]\n{}\n", tick / kHandHz,
                                          aim ? "does what \"next:\" says" : "turns the sensor about", block);
            }
        }
        const Eigen::Vector3d angles = sim::euler_angles_of(hand.next());
        hands(fmt::format("orient {:.2f} {:.2f} {:.2f}", angles.x(), angles.y(), angles.z()));
        pty.read_for(in_wall_time(std::chrono::milliseconds(static_cast<int>(1000 / kHandHz))));
    }
    ASSERT_TRUE(pty.wait_for("Free rotation done: ")) << screen_text(pty.output());
    const std::string done = pty.since_cursor().substr(0, pty.since_cursor().find('\n'));
    std::printf("guided free rotation: done after %.1f s of the sensor's time, %zu named turns followed\n",
                tick / kHandHz, distinct.size());
    EXPECT_GE(distinct.size(), 3u) << "the hand followed the named turns, not luck";
    std::smatch covered;
    ASSERT_TRUE(std::regex_search(done, covered, std::regex("([0-9]+) % of the direction sphere"))) << done;
    EXPECT_GE(std::stoi(covered[1]), 85);
    ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.output());
    pty.send("n");
    EXPECT_EQ(pty.wait_exit(), 2) << "n: not saved";
    if (const char* docs = std::getenv("MAGCALD_DOCS_DIR")) {
        transcript += fmt::format("\n[{:.1f} s into the turn]\n  ok {}\n", tick / kHandHz, done);
        io::write_file_atomically(std::string(docs) + "/calibrate-guided-transcript.txt", transcript);
    }
}

// With no rotation of the sensor in the body (no mount error, square axes), nothing is left that
// the ellipsoid cannot see: the same run is then good to a fraction of a degree.
TEST_F(CalibratePty, AnEllipsoidRunOnASensorMountedSquareIsGoodToHalfADegree) {
    sensor_.mount_error_deg = 0;
    sensor_.nonorthogonality_deg = 0;
    PtySession pty(args("ellipsoid"), env());
    ASSERT_NO_FATAL_FAILURE(run_free_rotation(pty, 1));
    ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.output());
    pty.send("y");
    ASSERT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    const double rms = demo_sim_heading_rms_error(io::load_calibration(path("cal.conf")), sim_options());
    std::printf("ellipsoid pty run, sensor mounted square: heading error %.3f deg RMS\n", rms);
    EXPECT_LE(rms, 0.5);
}

TEST_F(CalibratePty, AHybridRunDoesTheFreeRotationThenTheSixFacesAndFindsTheMount) {
    PtySession pty(args("hybrid", {"--record", path("run.csv")}), env());
    ASSERT_NO_FATAL_FAILURE(run_free_rotation(pty, 7));
    ASSERT_NO_FATAL_FAILURE(run_six_face(pty, 2, 7));
    ASSERT_TRUE(pty.wait_for("Method hybrid, ")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Mounting:      the sensor is turned "));
    ASSERT_TRUE(pty.wait_for("Save to")) << screen_text(pty.output());
    pty.send("y");
    ASSERT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());

    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::Hybrid);
    const double rms = demo_sim_heading_rms_error(cal, sim_options());
    std::printf("hybrid pty run: heading error %.3f deg RMS\n", rms);
    EXPECT_LE(rms, 0.5) << "the faces give what the free rotation cannot: the rotation to the body";
    const SampleCsv recorded = parse_sample_csv(io::read_file(path("run.csv")), "run.csv");
    const auto free_rows = std::count_if(recorded.samples.begin(), recorded.samples.end(),
                                         [](const Sample& s) { return !s.face; });
    EXPECT_GE(free_rows, 300);
    EXPECT_GT(static_cast<long>(recorded.samples.size()), free_rows + 6 * 60);
}

TEST_F(CalibratePty, AutoWithoutABrickFinishesAfterTheFreeRotationAndSaysWhatItChose) {
    PtySession pty(args("auto"), env());
    ASSERT_NO_FATAL_FAILURE(run_free_rotation(pty, 7));
    ASSERT_TRUE(pty.wait_for("Step 2 of 7: face +Z up"));
    ASSERT_TRUE(pty.wait_for("No square brick? Press f to finish with the free rotation alone."));
    pty.send("f");
    ASSERT_TRUE(pty.wait_for("Finished after the free rotation, without the faces")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("auto chose ellipsoid: ")) << screen_text(pty.output());
    ASSERT_TRUE(pty.wait_for("Save to"));
    pty.send("y");
    ASSERT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
    EXPECT_EQ(io::load_calibration(path("cal.conf")).method, CalibrationMethod::Ellipsoid);
}

// Issue 26 as a person meets it: auto, the free rotation, the faces +z -z +x, then f. Those are
// faces on two body axes only; the hybrid fit came out upside down (every heading mirrored)
// under a GOOD verdict. Without the place it is refused, naming why, and auto takes the
// ellipsoid; with the place the field's dip decides and the hybrid calibration is right.
class CalibrateAutoStoppedEarly : public CalibratePty {
protected:
    void free_rotation_then_three_faces_then_f(PtySession& pty) const {
        ASSERT_NO_FATAL_FAILURE(run_free_rotation(pty, 7));
        for (int face = 0; face < 3; ++face) {
            ASSERT_TRUE(pty.wait_for(fmt::format("Step {} of 7: face {} up", face + 2, upper(kSeedFaces[face]))))
                << screen_text(pty.since_cursor());
            ASSERT_NO_FATAL_FAILURE(turn_until_taken(pty, face, face));
        }
        ASSERT_TRUE(pty.wait_for("Step 5 of 7: face -X up")) << screen_text(pty.since_cursor());
        pty.send("f");
        ASSERT_TRUE(pty.wait_for("Finished with the steps taken so far")) << screen_text(pty.output());
    }
    Calibration save(PtySession& pty) const {
        EXPECT_TRUE(pty.wait_for("Save to")) << screen_text(pty.output());
        pty.send("y");
        EXPECT_EQ(pty.wait_exit(), 0) << screen_text(pty.output());
        return io::load_calibration(path("cal.conf"));
    }
};

TEST_F(CalibrateAutoStoppedEarly, WithoutThePlaceHybridIsRefusedAndNamedNotMirrored) {
    PtySession pty(args("auto"), env());
    ASSERT_NO_FATAL_FAILURE(free_rotation_then_three_faces_then_f(pty));
    ASSERT_TRUE(pty.wait_for("auto chose ellipsoid: ")) << screen_text(pty.output());
    const Calibration cal = save(pty);
    // The reason is wrapped to the terminal's width at spaces: read it as one line.
    std::string said = screen_text(pty.output());
    std::replace(said.begin(), said.end(), '\n', ' ');
    EXPECT_NE(said.find("hybrid refused: hybrid: the faces lie on the x and z axes only"), std::string::npos) << said;
    EXPECT_NE(said.find("record a face on the y axis (+y or -y), or give the place"), std::string::npos) << said;
    EXPECT_EQ(cal.method, CalibrationMethod::Ellipsoid);
    // The ellipsoid's own limit (the sensor's rotation in the body it cannot see), not a mirror.
    EXPECT_LE(demo_sim_heading_rms_error(cal, sim_options()), ellipsoid_method_floor(sim_options()) + 0.5);
}

TEST_F(CalibrateAutoStoppedEarly, WithThePlaceTheDipDecidesAndTheHybridHeadingIsRight) {
    // Central Europe: about 48 uT dipping 64 degrees, as the simulated 50 uT at 65.
    PtySession pty(args("auto", {"--latitude", "48", "--longitude", "10"}), env());
    ASSERT_NO_FATAL_FAILURE(free_rotation_then_three_faces_then_f(pty));
    ASSERT_TRUE(pty.wait_for("auto chose hybrid: ")) << screen_text(pty.output());
    const Calibration cal = save(pty);
    EXPECT_EQ(cal.method, CalibrationMethod::Hybrid);
    const double rms = demo_sim_heading_rms_error(cal, sim_options());
    std::printf("auto stopped after +z -z +x, the place given: heading error %.3f deg RMS\n", rms);
    EXPECT_LE(rms, 0.5) << "it was 104 degrees: every heading mirrored";
}

TEST_F(CliTest, CalibrateYesTurnsTheSimulatedSensorInEveryDirectionForTheEllipsoid) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim", "--method", "ellipsoid", "--output",
                                     path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=9", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(90));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("Free rotation done: "), std::string::npos) << result.out;
    EXPECT_EQ(io::load_calibration(path("cal.conf")).method, CalibrationMethod::Ellipsoid);
}

// The default (docs/calibration.md, "Calibration accuracy": the most accurate for a user with a
// brick) is hybrid: the free rotation, then the six whole turns.
TEST_F(CliTest, CalibrateWithoutAMethodDoesTheHybridSteps) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim", "--samples", "30", "--output",
                                     path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=4", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("Step 1 of 7: free rotation"), std::string::npos) << result.out;
    EXPECT_NE(result.out.find("Step 7 of 7: face -Y up"), std::string::npos) << result.out;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::Hybrid);
    EXPECT_LE(demo_sim_heading_rms_error(cal, 4), 0.5);
}

// Without --config, calibrate reads the daemon's config (Device=, Chip=, [Location]) from the
// default path: the machine's own /etc/magcald/magcald.conf, which CI installs, until the
// fixtures named their own through MAGCALD_CONFIG (hermetic_config.hpp). The fixture's file is
// the one read: a broken one stops the run naming it, and its Device= is the device read.
TEST_F(CliTest, CalibrateReadsTheFixturesDefaultConfigNotTheMachines) {
    write("magcald.conf", "[Sensor]\nColour=red\n");
    const auto broken = run_magcald({"calibrate", "--yes", "--device", "sim", "--samples", "10", "--output",
                                     path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {}, std::chrono::seconds(20));
    EXPECT_EQ(broken.exit_code, 1) << broken.out << broken.err;
    EXPECT_NE(broken.err.find(path("magcald.conf") + ":2: [Sensor] Colour=red"), std::string::npos) << broken.err;
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(CalibratePty, TheDeviceComesFromTheFixturesDefaultConfig) {
    write("magcald.conf", "[Sensor]\nDevice=sim:gy87\n");
    PtySession pty({"calibrate", "--method", "six-face", "--output", path("cal.conf"), "--bus",
                    "unix:path=" + path("no-bus")},
                   env());
    EXPECT_TRUE(pty.wait_for("Accelerometer: MPU6050", 20s)) << pty.output();
}

TEST_F(CliTest, CalibrateRefusesToRunWithoutATerminal) {
    const auto result = run_magcald({"calibrate", "--device", "sim", "--output", path("cal.conf")});
    EXPECT_EQ(result.exit_code, 1);
    EXPECT_NE(result.err.find("standard input is not a terminal"), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(CliTest, CalibrateYesNeedsTheSimulatedBrick) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "/dev/i2c-1", "--output", path("cal.conf")});
    EXPECT_EQ(result.exit_code, 1);
    EXPECT_NE(result.err.find("--device sim"), std::string::npos) << result.err;
}

TEST_F(CliTest, CalibrateYesOnTheSimulatorRunsTheWholeProcedureUnattended) {
    write("cal.conf", "# old\n");
    // At the simulated chip's real rate (no MAGCALD_SIM_SPEED): the one calibrate case of this
    // file whose pacing is the chip's own; 20 readings a position keep it some 10 s.
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim", "--method", "seed", "--samples", "20",
                                     "--output", path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=9"}, std::chrono::seconds(90));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("Step 12 of 12"), std::string::npos);
    EXPECT_EQ(io::read_file(path("cal.conf.bak")), "# old\n") << "the previous file is kept as a backup";
    EXPECT_EQ(io::load_calibration(path("cal.conf")).method, CalibrationMethod::Seed);
}

// On a board carrying a QMC5883L the same procedure works at its 12000 LSB/G (the stillness
// noise scaled to it, -4096 an ordinary count), and the file records the chip and its gain.
TEST_F(CliTest, CalibrateOnTheSimulatedQmc5883lRecordsTheChip) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim:qmc5883l", "--samples", "40", "--output",
                                     path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=5", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("Verdict:       GOOD"), std::string::npos) << result.out;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.chip, ChipModel::Qmc5883l);
    EXPECT_EQ(cal.gain_lsb_per_gauss, 12000);
    EXPECT_EQ(cal.method, CalibrationMethod::Hybrid) << "calibrate's default";
}

// On a GY-87 (the HMC5883L behind the MPU6050's bypass) the same run calibrates the
// accelerometer on the same faces: the file holds it, and it turns the demo accelerometer's
// readings into the body's true specific force, whatever its offsets, scale and mounting.
TEST_F(CliTest, CalibrateOnAGy87CalibratesTheAccelerometerOnTheSameFaces) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim:gy87", "--method", "six-face", "--samples",
                                     "40", "--output", path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=1", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("Accelerometer: MPU6050, calibrated on the same faces"), std::string::npos) << result.out;
    EXPECT_NE(result.out.find("Accelerometer: MPU6050 calibrated on the six faces: residual"), std::string::npos)
        << result.out;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    ASSERT_TRUE(cal.accel.has_value()) << io::read_file(path("cal.conf"));
    EXPECT_EQ(cal.accel->model, AccelModel::Mpu6050);
    // The truth: the demo board's accelerometer (seed 1), without its noise.
    const sim::AccelSensorModel truth = io::demo_accel_sensor(1);
    const double worst_deg = worst_vertical_error_deg(*cal.accel, truth, 7);
    // Uncalibrated the same readings are off by degrees (50-80 mg of offset alone is 3 to 5 degrees).
    EXPECT_LT(worst_deg, 0.1) << "the calibrated vertical against the true one";
    EXPECT_LT(cal.accel->expected_tilt_error_deg, 0.1);
    EXPECT_GT(cal.accel->expected_tilt_error_deg, 0.0) << "estimated, not left at zero";
}

// --record keeps each reading's accelerometer reading (ax, ay, az), and `magcald fit
// --accel-chip` on that file makes the accelerometer's calibration the run made, to the bit.
TEST_F(CliTest, CalibrateRecordsTheAccelerometerAndFitRemakesItsCalibrationFromTheRecord) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim:gy87", "--method", "six-face", "--samples",
                                     "40", "--output", path("cal.conf"), "--record", path("run.csv"), "--bus",
                                     "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=2", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    ASSERT_TRUE(cal.accel.has_value()) << result.out;

    const SampleCsv recorded = parse_sample_csv(io::read_file(path("run.csv")), "run.csv");
    EXPECT_TRUE(recorded.has_accel_columns);
    ASSERT_FALSE(recorded.samples.empty());
    for (const Sample& s : recorded.samples) {
        ASSERT_TRUE(s.accel_g.has_value());
        EXPECT_NEAR(s.accel_g->norm(), 1.0, 0.2) << "raw g, about 1 g at rest";
    }
    // The GY-87's gyroscope is recorded too, on the FIFO's clock: the turns on each face show.
    EXPECT_TRUE(recorded.has_gyro_columns);
    double fastest_dps = 0.0;
    for (const Sample& s : recorded.samples) {
        ASSERT_TRUE(s.time_s.has_value());
        if (s.gyro_dps) fastest_dps = std::max(fastest_dps, s.gyro_dps->norm());
    }
    EXPECT_GT(recorded.samples.back().time_s.value_or(0), 10.0) << "seconds of the gyroscope's clock";
    EXPECT_GT(fastest_dps, 20.0) << "the brick turned on its faces";
    const ProcessResult replay =
        run_magcald({"apply", "--calibration", path("cal.conf"), "--input", path("run.csv"), "--output", path("out.csv")});
    ASSERT_EQ(replay.exit_code, 0) << replay.err;
    EXPECT_NE(io::read_file(path("out.csv")).find("fused_heading,fused_pitch,fused_roll,rate_of_turn,filter_state"),
              std::string::npos);

    const ProcessResult fit = run_magcald({"fit", "--method", "six-face", "--accel-chip", "MPU6050", "--input",
                                           path("run.csv"), "--output", path("refit.conf")});
    ASSERT_EQ(fit.exit_code, 0) << fit.err;
    const Calibration refit = io::load_calibration(path("refit.conf"));
    ASSERT_TRUE(refit.accel.has_value()) << fit.out;
    EXPECT_EQ(refit.accel->model, AccelModel::Mpu6050);
    EXPECT_EQ(refit.accel->matrix, cal.accel->matrix);
    EXPECT_EQ(refit.accel->offset_g, cal.accel->offset_g);
    EXPECT_EQ(refit.accel->expected_tilt_error_deg, cal.accel->expected_tilt_error_deg);
}

// The accelerometer turned a quarter on the board (its x along the body's y): the faces measure
// it, the report names it, and the calibrated vertical is the true one all the same.
TEST_F(CliTest, CalibrateOnAGy87NamesAnAccelerometerTurnedAQuarterAndCorrectsIt) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim:gy87", "--method", "six-face", "--samples",
                                     "40", "--output", path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=1", "MAGCALD_SIM_SPEED=10",
                                     "MAGCALD_SIM_CONTROL=" + write("control", "accel-mount 0 0 90\n")},
                                    std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    std::string said = result.out;
    std::replace(said.begin(), said.end(), '\n', ' ');
    EXPECT_NE(said.find("Accelerometer mount: rotated 90 degrees about z"), std::string::npos) << said;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    ASSERT_TRUE(cal.accel.has_value());
    sim::AccelSensorModel truth = io::demo_accel_sensor(1);
    sim::AccelErrors turned = truth.errors();
    // accel-mount's angles are right-handed: 90 about z, the accelerometer's x along the body's y.
    turned.misalignment =
        turned.misalignment * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose();
    truth.set_errors(turned);
    const double worst_deg = worst_vertical_error_deg(*cal.accel, truth, 8);
    EXPECT_LT(worst_deg, 0.1);
}

// Without a brick (--method gravity) on a GY-87: the free rotation, then twelve still poses the
// simulated hands hold. The calibration's frame is the accelerometer's own (x along its x
// axis' sensitivity, y in the plane of its x and y axes); in that frame the tilted heading,
// from the demo's true field and gravity, is what the calibrated chips give.
TEST_F(CliTest, CalibrateWithoutABrickOnAGy87GivesTheTiltedHeadingInTheAccelerometersFrame) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim:gy87", "--method", "gravity", "--samples",
                                     "20", "--output", path("cal.conf"), "--record", path("run.csv"), "--bus",
                                     "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=1", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    std::string said = result.out;
    std::replace(said.begin(), said.end(), '\n', ' ');
    EXPECT_NE(said.find("Accelerometer: MPU6050, calibrated from the still poses."), std::string::npos) << said;
    EXPECT_NE(said.find("Step 14 of 14: still pose 12"), std::string::npos) << said << " (step 1: the gyroscope's)";
    EXPECT_NE(said.find("Every side and enough corners are seen."), std::string::npos) << said;
    EXPECT_NE(said.find("Method gravity"), std::string::npos) << said;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_EQ(cal.method, CalibrationMethod::Gravity);
    ASSERT_TRUE(cal.accel.has_value());
    EXPECT_EQ(cal.accel->model, AccelModel::Mpu6050);

    // The truth: the demo's magnetometer and accelerometer (seed 1), noise-free.
    io::DemoOptions options;
    options.seed = 1;
    auto mag = io::make_demo_sim(options);
    const sim::AccelSensorModel accel = io::demo_accel_sensor(1);
    const Eigen::Matrix3d body_to_frame = sim::sensing_frame(accel.errors().scale * accel.errors().misalignment);
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> angle(-45.0, 45.0), yaw(0.0, 360.0);
    double sum_sq = 0.0, raw_sum_sq = 0.0;
    for (int i = 0; i < 200; ++i) {
        const Eigen::Quaterniond q = sim::euler_orientation(angle(rng), angle(rng), yaw(rng));
        mag->model().set_orientation(q);
        const Eigen::Matrix3d world_to_frame = body_to_frame * q.conjugate().toRotationMatrix();
        const double truth = *tilt_compensated_heading(world_to_frame * mag->model().field().vector_ut(),
                                                       world_to_frame * Eigen::Vector3d::UnitZ())
                                  .heading_deg;
        const Eigen::Vector3d field =
            apply_calibration(cal, counts_to_microtesla(mag->model().ideal_counts(), mag->model().gain()));
        const Eigen::Vector3d raw_g = accel.ideal_g(sim::specific_force_g(q));
        const double error = std::remainder(
            tilt_compensated_heading(field, apply_accel_calibration(*cal.accel, raw_g)).heading_deg.value_or(1e9) - truth,
            360.0);
        const double raw_error =
            std::remainder(tilt_compensated_heading(field, raw_g).heading_deg.value_or(1e9) - truth, 360.0);
        sum_sq += error * error;
        raw_sum_sq += raw_error * raw_error;
    }
    const double rms = std::sqrt(sum_sq / 200), raw_rms = std::sqrt(raw_sum_sq / 200);
    std::printf("gravity --yes run: tilted heading error %.3f deg RMS (uncalibrated accelerometer: %.3f)\n", rms, raw_rms);
    EXPECT_LT(rms, 0.3);
    EXPECT_GT(raw_rms, 5.0 * rms) << "the poses calibrated the accelerometer";

    // The record refits to the same calibration, and only with the accelerometer named.
    const ProcessResult unnamed =
        run_magcald({"fit", "--method", "gravity", "--input", path("run.csv"), "--output", path("refit.conf")});
    EXPECT_EQ(unnamed.exit_code, 1);
    EXPECT_NE(unnamed.err.find("the gravity method calibrates the accelerometer too"), std::string::npos) << unnamed.err;
    EXPECT_FALSE(std::filesystem::exists(path("refit.conf")));
    const ProcessResult refit = run_magcald({"fit", "--method", "auto", "--accel-chip", "MPU6050", "--input",
                                             path("run.csv"), "--output", path("refit.conf")});
    ASSERT_EQ(refit.exit_code, 0) << refit.err;
    EXPECT_NE(refit.out.find("auto chose gravity"), std::string::npos) << refit.out;
    const Calibration again = io::load_calibration(path("refit.conf"));
    EXPECT_EQ(again.method, CalibrationMethod::Gravity);
    EXPECT_TRUE(again.matrix.isApprox(cal.matrix, 1e-9));
    ASSERT_TRUE(again.accel.has_value());
    EXPECT_TRUE(again.accel->matrix.isApprox(cal.accel->matrix, 1e-9));
}

// The GY-87's MPU6050 has a gyroscope: the first step holds the board still and averages its
// FIFO's frames; the file records their mean, which is the simulated chip's true bias at the
// temperature recorded (its zero-rate output at 25 C plus its drift), in the chip's own axes.
TEST_F(CliTest, CalibrateOnAGy87RecordsTheGyroscopesBiasAndItsTemperature) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim:gy87", "--method", "six-face", "--samples",
                                     "40", "--output", path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=3", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    std::string said = result.out;
    std::replace(said.begin(), said.end(), '\n', ' ');
    EXPECT_NE(said.find("Gyroscope: MPU6050, its bias measured at rest in the first step."), std::string::npos) << said;
    EXPECT_NE(said.find("Step 1 of 7: hold still (the gyroscope)"), std::string::npos) << said;
    EXPECT_NE(said.find("Step 7 of 7: face -Y up"), std::string::npos) << said;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    ASSERT_TRUE(cal.gyro_bias.has_value()) << io::read_file(path("cal.conf"));
    EXPECT_EQ(cal.gyro_bias->model, AccelModel::Mpu6050);
    ASSERT_TRUE(cal.accel.has_value()) << "the accelerometer's faces as before";
    // The chip warms from 25 C (SimMpu6050's default): a few seconds in, barely.
    EXPECT_GT(cal.gyro_bias->temperature_c, 24.9);
    EXPECT_LT(cal.gyro_bias->temperature_c, 26.0);
    const sim::GyroErrors truth = io::demo_accel_sensor(3).gyro_errors();
    const Eigen::Vector3d expected =
        truth.bias_dps + truth.bias_tempco_dps_per_c * (cal.gyro_bias->temperature_c - sim::kGyroBiasReferenceC);
    EXPECT_GT(expected.cwiseAbs().maxCoeff(), 0.3) << "a bias worth measuring";
    // 300 frames of 0.04 deg/s noise (0.005 deg/s/sqrt(Hz) at the 42 Hz low-pass) and the
    // register's 1/65.5 deg/s steps: the mean is good to a few thousandths.
    EXPECT_LT((cal.gyro_bias->bias_dps - expected).cwiseAbs().maxCoeff(), 0.02)
        << cal.gyro_bias->bias_dps.transpose() << " against " << expected.transpose();
    const std::string words = fmt::format("Gyroscope bias {:.3f} {:.3f} {:.3f} deg/s at {:.1f} C",
                                          cal.gyro_bias->bias_dps.x(), cal.gyro_bias->bias_dps.y(),
                                          cal.gyro_bias->bias_dps.z(), cal.gyro_bias->temperature_c);
    EXPECT_NE(said.find(words), std::string::npos) << words << " in " << said;
}

// The GY-85's ADXL345 has no gyroscope: no step for it, and no bias in the file.
TEST_F(CliTest, CalibrateOnAGy85WritesNoGyroscopeBias) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim:gy85", "--method", "six-face", "--samples",
                                     "40", "--output", path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=3", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(120));
    ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
    EXPECT_NE(result.out.find("Accelerometer: ADXL345"), std::string::npos) << result.out;
    EXPECT_EQ(result.out.find("Gyroscope"), std::string::npos) << result.out;
    EXPECT_NE(result.out.find("Step 1 of 6: face +Z up"), std::string::npos) << result.out;
    const Calibration cal = io::load_calibration(path("cal.conf"));
    EXPECT_FALSE(cal.gyro_bias.has_value());
    EXPECT_TRUE(cal.accel.has_value());
    EXPECT_EQ(io::read_file(path("cal.conf")).find("GyroBias="), std::string::npos);
}

// No accelerometer on the board: --method gravity says what it needs before asking anything.
TEST_F(CliTest, CalibrateWithoutABrickRefusesABoardWithoutAnAccelerometer) {
    const auto result = run_magcald({"calibrate", "--yes", "--device", "sim", "--method", "gravity", "--output",
                                     path("cal.conf"), "--bus", "unix:path=" + path("no-bus")},
                                    {"MAGCALD_SIM_SEED=1", "MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(30));
    EXPECT_EQ(result.exit_code, 1);
    EXPECT_NE(result.err.find("--method gravity needs an accelerometer"), std::string::npos) << result.err;
    EXPECT_EQ(result.out.find("Step 1"), std::string::npos) << "nothing asked";
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

}  // namespace
}  // namespace magcald::test
