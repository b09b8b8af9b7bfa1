#include "magcald/cli/calibrate.hpp"

#include "magcald/cli/calibrate_dbus.hpp"
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/cli/calibrate_report.hpp"
#include "magcald/cli/calibrate_source.hpp"
#include "magcald/cli/calibrate_terminal.hpp"
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/fit_auto.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/svg_plot.hpp"
#include "magcald/core/text.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/demo_sim.hpp"
#include "magcald/io/device_opener.hpp"
#include "magcald/io/files.hpp"
#include "magcald/service/config.hpp"
#include "magcald/sim/sim_control.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <fmt/format.h>

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>

namespace magcald::cli {
namespace {

using Clock = std::chrono::steady_clock;

std::string method_label(const std::optional<CalibrationMethod>& method) {
    return method ? std::string(method_name(*method)) : kAutoMethod;
}

bool faces_only(const std::optional<CalibrationMethod>& method) {
    return method == CalibrationMethod::Seed || method == CalibrationMethod::SixFace;
}

// A space the status's wrapping may not break at (between a number and its unit); drawn as a
// space. One column, as the space it stands for.
constexpr char kNoBreakSpace = '\x1f';

// Whether `status` has a unit word ("%", "deg", "uT") at `at`, ending there or before a space.
bool unit_at(const std::string& status, std::size_t at) {
    for (const std::string_view unit : {"%", "deg", "uT"}) {
        if (status.compare(at, unit.size(), unit) != 0) continue;
        const std::size_t end = at + unit.size();
        if (end == status.size() || status[end] == ' ' || status[end] == ',' || status[end] == '\n') return true;
    }
    return false;
}

// The first `columns` columns of a line (UTF-8: a character is never cut in two).
std::string first_columns(const std::string& line, std::size_t columns) {
    std::size_t end = 0;
    for (std::size_t seen = 0; end < line.size(); ++end) {
        const bool starts_a_character = (static_cast<unsigned char>(line[end]) & 0xC0) != 0x80;
        if (starts_a_character && seen++ == columns) break;
    }
    return line.substr(0, end);
}

// The status as the rows it takes on a terminal `width` columns wide (0: not a terminal, a row
// a line): wrapped at spaces, a number kept with its unit ("92 %"), and never into the last
// column, where a terminal without xterm's deferred wrap moves the cursor to the next row at
// once and the rows counted for the redraw would be wrong; a word wider than that is cut.
std::vector<std::string> status_rows(std::string status, std::size_t width) {
    for (std::size_t i = 1; i + 1 < status.size(); ++i)
        if (status[i] == ' ' && std::isdigit(static_cast<unsigned char>(status[i - 1])) && unit_at(status, i + 1))
            status[i] = kNoBreakSpace;
    const std::size_t usable = width > 1 ? width - 1 : width;
    const std::string wrapped = wrap_text(status, usable);
    std::vector<std::string> rows;
    for (std::string_view row : split_lines(wrapped)) {
        std::string shown(row);
        std::replace(shown.begin(), shown.end(), kNoBreakSpace, ' ');
        rows.push_back(usable > 0 && text_columns(shown) > usable ? first_columns(shown, usable) : shown);
    }
    if (rows.empty()) rows.emplace_back();
    return rows;
}

// What the person at the keyboard sees. Live: the status (a line, or the sphere map and a
// line) is redrawn in place.
class Screen {
public:
    explicit Screen(bool live) : live_(live) {}
    void text(const std::string& s) {
        clear_status();
        show(wrap_text(s, terminal_width()));
    }
    void status(const std::string& unwrapped) {
        if (!live_) return;
        const auto now = Clock::now();
        if (now - last_status_ < std::chrono::milliseconds(100)) return;
        last_status_ = now;
        clear_status();
        // Wrapped here, not by the terminal, so the rows to clear next time are known.
        const std::vector<std::string> rows = status_rows(unwrapped, terminal_width());
        std::string out;  // each row cleared before it is drawn, the cursor left on the last
        for (std::size_t i = 0; i < rows.size(); ++i) {
            if (i > 0) out += "\n";
            out += "\x1b[K" + rows[i];
        }
        show(out);
        status_lines_ = static_cast<int>(rows.size());
    }
    void clear_status() {
        if (status_lines_ == 0) return;
        std::string out = "\r\x1b[K";
        for (int i = 1; i < status_lines_; ++i) out += "\x1b[A\x1b[K";  // up a line, cleared
        show(out);
        status_lines_ = 0;
    }

private:
    // Asked each time: the window may be resized mid-run. Not a terminal: no wrapping (a file
    // or a pipe is read by something that wraps for itself).
    static std::size_t terminal_width() {
        winsize size{};
        if (::ioctl(STDOUT_FILENO, TIOCGWINSZ, &size) != 0 || size.ws_col == 0) return 0;
        return size.ws_col;
    }
    // A terminal that takes no more output leaves nobody to tell: the results go to the file
    // and the exit code, and a hung-up terminal ends the procedure through its input.
    static void show(const std::string& s) {
        (void)std::fputs(s.c_str(), stdout);
        (void)std::fflush(stdout);
    }

    bool live_;
    int status_lines_ = 0;  // lines of the status on the screen, the cursor on the last
    Clock::time_point last_status_{};
};

// For --yes on the simulator: the simulated brick does what each prompt asks.
class SimPoseFollower {
public:
    explicit SimPoseFollower(sim::SimTarget& sim) : controller_(sim) {}

    // Poses the brick for the step once, presses Enter when it is still (or at once for a turn)
    // and starts the turn; in the free rotation, a new random orientation every few readings;
    // for the gyroscope's step, Enter once the board lies still where it is.
    void act(Procedure& procedure) {
        if (procedure.phase() == Phase::Rotating) return tumble();
        if (procedure.phase() != Phase::Waiting) return;
        if (procedure.step().free_rotation) return procedure.press(Key::Take);
        if (procedure.step().gyro_still) {  // left where it lies, as still as the simulator holds it
            if (procedure.live_still()) procedure.press(Key::Take);
            return;
        }
        const Step& step = procedure.step();
        const auto key = std::make_pair(procedure.step_index(), step.position);
        if (posed_ != key) {
            if (step.pose) controller_.apply(pose_command(step.pose));
            else controller_.apply(fmt::format("face {} {}", face_name(step.face), step.whole_turn ? 0.0 : *step.turn_deg()));
            posed_ = key;
            return;
        }
        if (!procedure.live_still()) return;
        procedure.press(Key::Take);
        if (step.whole_turn) controller_.apply("spin 45");
        else posed_.reset();  // after a rejection the step is posed again
    }

private:
    // A gravity pose: the six sides, then six corners (roll, pitch), each at its own heading.
    static std::string pose_command(int pose) {
        static constexpr std::array<std::array<double, 2>, 12> kRollPitch{{{0, 0},
                                                                           {180, 0},
                                                                           {0, 90},
                                                                           {0, -90},
                                                                           {90, 0},
                                                                           {-90, 0},
                                                                           {45, 35},
                                                                           {-45, 35},
                                                                           {135, 35},
                                                                           {-135, 35},
                                                                           {45, -35},
                                                                           {135, -35}}};
        const auto& rp = kRollPitch[static_cast<std::size_t>(pose - 1) % kRollPitch.size()];
        return fmt::format("orient {} {} {}", rp[0], rp[1], 53.0 * pose - 180.0);
    }

    // Uniform over all orientations: yaw and roll uniform, pitch with the cosine density.
    void tumble() {
        if (readings_++ % 3 != 0) return;
        std::uniform_real_distribution<double> turn(-180.0, 180.0), sine(-1.0, 1.0);
        const double roll = turn(rng_), pitch = std::asin(sine(rng_)) * 180.0 / std::numbers::pi, yaw = turn(rng_);
        controller_.apply(fmt::format("orient {} {} {}", roll, pitch, yaw));
    }

    sim::SimController controller_;
    std::optional<std::pair<std::size_t, int>> posed_;
    std::mt19937_64 rng_{20261218};
    long readings_ = 0;
};

struct Session {
    std::unique_ptr<SampleSource> source;
    std::optional<DaemonClient> daemon;
    std::optional<ChipModel> chip;  // the chip read directly (the daemon records its own)
    std::shared_ptr<sim::SimBoard> sim;  // the simulated board, when the source is a direct "sim"
    std::optional<AccelModel> accel;     // the accelerometer read with it, when one answered
    std::optional<AccelModel> gyro;      // the inertial chip whose gyroscope's bias is measured
};

service::DaemonConfig load_daemon_config(const CalibrateOptions& options) {
    if (!options.config_path.empty()) return service::load_config(options.config_path, false);
    return service::load_config(service::default_config_path(), true);
}

// The field the place has: from --latitude/--longitude (a failure stops the run: it was asked
// for), else from the daemon config's [Location] (a failure is a warning: the fit goes on
// without it), else none.
std::optional<ExpectedField> place_field(const CalibrateOptions& options, const service::DaemonConfig& config,
                                         Screen& screen) {
    if (const auto position = options.location.position()) return expected_field_today(*position, options.location.model);
    if (!config.location) return std::nullopt;
    try {
        return expected_field_today(*config.location, config.wmm_model_path, "[Location] Model=");
    } catch (const Error& e) {
        screen.text(fmt::format("Warning: the daemon config's location gives no expected field ({}); the fit uses the "
                                "readings' own scale.\n",
                                e.what()));
        return std::nullopt;
    }
}

Session open_session(const CalibrateOptions& options, const service::DaemonConfig& config, Screen& screen) {
    Session session;
    session.daemon = DaemonClient::connect_if_running(options.bus);
    if (session.daemon) {
        if (options.yes) throw Error("--yes drives the simulator directly, but the magcald daemon is running on the " +
                                     session.daemon->bus_description() + " and owns the sensor");
        const std::optional<ChipModel> chip = session.daemon->chip();
        if (!chip) throw Error("the magcald daemon has not found its chip yet (its State says why): try again when it runs");
        if (options.method == CalibrationMethod::Gravity)
            throw Error("--method gravity reads the accelerometer directly, and the running magcald daemon's ReadRaw "
                        "carries no accelerometer readings: stop the daemon (systemctl stop magcald) and run again");
        const double default_gain = *chip == ChipModel::Qmc5883l ? 12000.0 : kDefaultGainLsbPerGauss;
        session.source =
            std::make_unique<DbusSource>(*session.daemon, config.gain_lsb_per_gauss.value_or(default_gain), *chip);
        screen.text(fmt::format("The magcald daemon is running: readings come through its ReadRaw ({}).\n",
                                session.daemon->bus_description()));
        if (session.daemon->accel_chip())
            screen.text("The gyroscope's bias is not measured: the daemon owns the inertial chip, and its filter learns "
                        "the bias while the body rests (stop the daemon to record it in the calibration).\n");
        return session;
    }
    const std::string path = options.device.value_or(config.device);
    // The simulator holds still: the demo's slow turn would smear the faces and can never cover
    // the sphere; the hands (the control file, or --yes) move it.
    session.sim = io::demo_board(path, /*spin_deg_per_s=*/0.0);
    DeviceOptions device{.path = path, .address = options.address, .chip = options.chip};
    if (!options.chip_given && config.chip) device.chip = std::string(chip_name(*config.chip));
    if (options.address == 0 && config.address) device.address = *config.address;
    // The daemon config's accelerometer (open_sensor opens an MPU's bypass first: GY-86/GY-87).
    if (config.accel_choice.mode == chip::AccelChoice::Mode::None) device.accel = "none";
    if (config.accel_choice.model) device.accel = std::string(accel_name(*config.accel_choice.model));
    chip::Sensor sensor = open_sensor(device);
    session.chip = sensor.model();
    std::optional<chip::AccelSensor> accel = open_accelerometer(device, 75);
    if (accel) session.accel = accel->model();
    auto direct = std::make_unique<DirectSource>(std::move(sensor), io::demo_sleeper(path), std::move(accel));
    session.gyro = direct->gyroscope_model();
    screen.text(fmt::format("Reading {} directly.\n", direct->description()));
    if (session.gyro)
        screen.text(fmt::format("Gyroscope: {}, its bias measured at rest in the first step.\n", accel_name(*session.gyro)));
    else if (!direct->gyroscope_problem().empty())
        screen.text(fmt::format("Gyroscope: not measured ({}); the daemon learns its bias at rest.\n",
                                direct->gyroscope_problem()));
    if (session.accel)
        screen.text(fmt::format("Accelerometer: {}, calibrated {}.\n", accel_name(*session.accel),
                                options.method == CalibrationMethod::Gravity ? "from the still poses"
                                                                             : "on the same faces (six positions)"));
    else if (options.method == CalibrationMethod::Gravity)
        throw Error(fmt::format("--method gravity needs an accelerometer (its readings are each pose's vertical), "
                                "and none answered on {} (see [Accelerometer] Chip= in the daemon config); with a square brick "
                                "use --method hybrid",
                                path));
    session.source = std::move(direct);
    return session;
}

std::string introduction(const std::optional<CalibrationMethod>& method) {
    const std::string keys = "Keys: Enter = take, r = redo the last step, b = back a face, q = quit";
    const std::string faces =
        "Mark the faces of the brick +X -X +Y -Y +Z -Z (x forward, y left, z up) before you start.\n";
    if (method == CalibrationMethod::Seed)
        return fmt::format("Face calibration, the paper's method (seed): two positions 180 degrees apart on each "
                           "face. {}.\n{}", keys, faces);
    if (faces_only(method))
        return fmt::format("Six-face calibration, method {}: one whole turn on each face. {}.\n{}",
                           method_label(method), keys, faces);
    if (method == CalibrationMethod::Gravity)
        return fmt::format("Calibration without a brick, method gravity: a free rotation, then still poses in "
                           "different directions; the accelerometer gives each pose's vertical. {}.\n"
                           "Headings are the accelerometer's x axis' (x forward, y left, z up as printed on its "
                           "board).\n",
                           keys);
    if (method == CalibrationMethod::Ellipsoid)
        return fmt::format("Free-rotation calibration, method ellipsoid: turn the sensor in every direction. {}.\n"
                           "It finds offset and soft iron but not how the sensor sits in the body: mount it level.\n",
                           keys);
    return fmt::format("Calibration, method {}: a free rotation, then the six faces of the brick. {}{}.\n{}",
                       method_label(method), keys, method ? "" : ", f = finish after the free rotation (no brick)",
                       faces);
}

enum class Outcome { Review, Quit, Interrupted };

std::optional<Input> wait_for_answer() {
    while (!InterruptGuard::interrupted()) {
        if (const auto input = poll_input(STDIN_FILENO, 100)) return input;
    }
    return Input::Interrupt;
}

// The steps done, as a sentence's subject: "The step done" / "The 5 steps done" (at least one).
std::string steps_done(const Procedure& procedure) {
    const std::size_t done = procedure.step_index();
    return done == 1 ? std::string("The step done") : fmt::format("The {} steps done", done);
}

// What a pause keeps: "No step is done yet." / "The step done so far is kept." / "The 3 steps
// done so far are kept."
std::string steps_kept(const Procedure& procedure) {
    if (procedure.step_index() == 0) return "No step is done yet.";
    return fmt::format("{} so far {} kept.", steps_done(procedure), procedure.step_index() == 1 ? "is" : "are");
}

// Failed reads in a row that count as a passing glitch (a bit error on the wire), retried at
// once; more than that and the person is asked to look at the wiring.
constexpr int kTransientReadFailures = 3;

// The sensor stopped answering: plain words, the steps done kept, Enter retries (the chip is
// configured again: one that lost power comes back with its defaults), q quits. nullopt: go on.
std::optional<Outcome> pause_for_the_sensor(const Error& e, const Procedure& procedure, SampleSource& source,
                                            Screen& screen) {
    screen.text(fmt::format("  ! The sensor stopped answering ({}).\n    Check the wiring and the board's power. "
                            "Enter tries again; q quits. {}\n",
                            e.what(), steps_kept(procedure)));
    while (true) {
        const auto input = wait_for_answer();
        if (*input == Input::Interrupt) return Outcome::Interrupted;
        if (*input == Input::Quit) return Outcome::Quit;
        if (*input != Input::Take) continue;
        std::string why;
        for (int attempt = 0; attempt < kTransientReadFailures && why.empty(); ++attempt) {
            try {
                source.recover();
                source.next();
                screen.text("  ok The sensor answers again: go on with this step.\n");
                return std::nullopt;
            } catch (const FitError&) {
                throw;
            } catch (const Error& again) {
                if (attempt + 1 == kTransientReadFailures) why = again.what();
            }
        }
        screen.text(fmt::format("  ! Still no answer ({}). Enter tries again; q quits.\n", why));
    }
}

// q with steps done asks first: the work would be lost. True when the person confirmed.
bool confirm_quit(const Procedure& procedure, Screen& screen) {
    if (procedure.step_index() == 0) return true;
    screen.text(fmt::format("  Quit? {} would be lost. q again quits; Enter goes on.\n", steps_done(procedure)));
    const auto input = wait_for_answer();
    if (*input == Input::Quit || *input == Input::Interrupt) return true;
    screen.text("  Going on.\n");
    return false;
}

std::optional<Key> key_for(Input input) {
    switch (input) {
        case Input::Take: return Key::Take;
        case Input::Redo: return Key::Redo;
        case Input::Back: return Key::Back;
        case Input::Quit: return Key::Quit;
        case Input::Finish: return Key::Finish;
        case Input::Skip: return Key::Skip;
        default: return std::nullopt;
    }
}

// Prints the notices; true when the step's prompt should be shown again (the step restarted).
bool show_notices(Procedure& procedure, Screen& screen) {
    bool prompt_again = false;
    for (const auto& notice : procedure.take_notices()) {
        const bool problem = notice.kind != Notice::Kind::Taken && notice.kind != Notice::Kind::Skipped;
        screen.text(fmt::format("{}{}\n", problem ? "  ! " : "  ok ", notice.message));
        using Kind = Notice::Kind;
        // The wrong face up too: the picture shows the face that belongs up.
        if (notice.kind == Kind::SameFace || notice.kind == Kind::WrongFace || notice.kind == Kind::Redo ||
            notice.kind == Kind::Back) {
            prompt_again = true;
        }
    }
    return prompt_again;
}

Outcome run_steps(Procedure& procedure, SampleSource& source, Screen& screen, SimPoseFollower* follower) {
    constexpr std::size_t kNotPrompted = static_cast<std::size_t>(-1);
    std::size_t prompted = kNotPrompted;
    int failures = 0;  // reads failed in a row
    while (true) {
        if (InterruptGuard::interrupted()) return Outcome::Interrupted;
        if (procedure.phase() == Phase::Review) return Outcome::Review;
        if (procedure.phase() == Phase::Quit) return Outcome::Quit;
        if (prompted != procedure.step_index()) {
            screen.text(step_prompt(procedure.step(), procedure.step_index(), procedure.steps().size(),
                                    procedure.can_finish()));
            prompted = procedure.step_index();
        }
        if (follower) {
            follower->act(procedure);
        } else if (const auto input = poll_input(STDIN_FILENO, 0)) {
            if (*input == Input::Interrupt) return Outcome::Interrupted;
            if (*input == Input::Quit && !confirm_quit(procedure, screen)) {
                prompted = kNotPrompted;
                continue;
            }
            if (const auto key = key_for(*input)) procedure.press(*key);
        }
        RawReading reading;
        try {
            reading = source.next();
            failures = 0;
        } catch (const FitError&) {
            throw;
        } catch (const Error& e) {
            if (++failures < kTransientReadFailures) continue;
            failures = 0;
            if (const auto outcome = pause_for_the_sensor(e, procedure, source, screen)) return *outcome;
            prompted = kNotPrompted;
            continue;
        }
        procedure.feed(reading);
        if (show_notices(procedure, screen)) prompted = kNotPrompted;
        screen.status(status_line(procedure));
    }
}

bool has_faces(const Procedure& procedure) {
    return std::any_of(procedure.steps().begin(), procedure.steps().end(),
                       [](const Step& s) { return s.on_a_face(); });
}

// The keys that redo chosen faces at the end, the rest kept: the verdict's (v), any (p).
std::string face_redo_keys(const Procedure& procedure, const std::vector<Face>& named) {
    if (!has_faces(procedure)) return {};
    const std::string verdicts =
        named.empty() ? std::string()
                      : fmt::format("v = redo face{} {} (as the verdict says), ", named.size() == 1 ? "" : "s",
                                    faces_in_words(named));
    return fmt::format("{}p = pick a face to redo; the other faces are kept\n", verdicts);
}

// p at the end: which face, by its number; nullopt when another key is pressed.
std::optional<std::vector<Face>> pick_face(Screen& screen) {
    screen.text("Redo which face? 1 = +x, 2 = -x, 3 = +y, 4 = -y, 5 = +z, 6 = -z (another key: back to the "
                "question)\n");
    while (!InterruptGuard::interrupted()) {
        const std::optional<char> key = poll_byte(STDIN_FILENO, 100);
        if (!key) continue;
        if (*key >= '1' && *key <= '6') return std::vector<Face>{kAllFaces[static_cast<std::size_t>(*key - '1')]};
        return std::nullopt;
    }
    return std::nullopt;
}

// Returns the paths written.
std::vector<std::string> write_side_files(const CalibrateOptions& options, const Samples& samples,
                                          const Calibration* cal, Screen& screen) {
    std::vector<std::string> written;
    if (options.record_path) {
        const std::string method = method_label(options.method);
        write_output(*options.record_path, "# magcald calibrate --method " + method +
                                               "; refit with: magcald fit --method " + method + "\n" +
                                               format_sample_csv(samples));
        screen.text(fmt::format("Recorded {} readings to {}.\n", samples.size(), *options.record_path));
        written.push_back(*options.record_path);
    }
    if (options.plot_path && cal) {
        write_output(*options.plot_path, render_calibration_svg(samples, *cal));
        screen.text(fmt::format("Plot written to {}.\n", *options.plot_path));
        written.push_back(*options.plot_path);
    }
    return written;
}

// `written`: what the run wrote besides the calibration (--record, --plot), so that the goodbye
// tells the truth.
int leave_untouched(Screen& screen, int code, std::string_view why, const std::vector<std::string>& written = {}) {
    if (written.empty()) {
        screen.text(fmt::format("\n{} Nothing was written; the existing calibration is untouched.\n", why));
    } else {
        screen.text(fmt::format("\n{} The calibration was not saved (the existing one is untouched); written: {}.\n",
                                why, fmt::join(written, ", ")));
    }
    return code;
}

// The header's first line names the command: "`magcald calibrate --method hybrid`".
std::string writer_of(const Calibration& cal) {
    return fmt::format("`magcald calibrate --method {}`", method_name(cal.method));
}

// A calibration that could not be saved where asked, written to the current directory (or
// /tmp) under a new name; returns its path, absolute and clean ("/home/me/magcald-...", not
// "/home/me/./magcald-...").
std::string keep_unsaved_result(const Calibration& cal) {
    const std::string name = fmt::format("magcald-calibration-{}.conf", ::getpid());
    for (const char* dir : {".", "/tmp"}) {
        const std::filesystem::path kept = std::filesystem::path(dir) / name;
        try {
            io::save_calibration(kept.string(), cal, false, writer_of(cal));
            return std::filesystem::weakly_canonical(std::filesystem::absolute(kept)).string();
        } catch (const Error&) {
        }
    }
    throw Error("could not save the calibration anywhere (the current directory and /tmp refused it)");
}

std::filesystem::path folder_of(const std::string& path) {
    const std::filesystem::path file(path);
    return file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
}

// A refusal root would not meet: this user lacks the permission, in an ordinary folder (in
// /proc or /sys root is refused too).
bool refused_for_permission(int error_number, const std::filesystem::path& folder) {
    std::error_code ec;
    return (error_number == EACCES || error_number == EPERM) && ::geteuid() != 0 &&
           std::filesystem::is_directory(folder, ec) && io::holds_ordinary_files(folder.string());
}

// Found at the start, not after six faces: a file the run writes (the calibration, --record,
// --plot) could not be written where asked. `option` names it in the advice.
void check_can_write(const std::string& path, std::string_view option) {
    const std::string_view verb = option == "--output" ? "save to" : "write to";
    const std::filesystem::path folder = folder_of(path);
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
        throw Error(fmt::format("cannot {} {}: the folder {} does not exist; choose another {}", verb, path,
                                folder.string(), option));
    const std::filesystem::file_status status = std::filesystem::symlink_status(path, ec);
    if (std::filesystem::is_symlink(status))
        throw Error(fmt::format("cannot {} {}: it is a symbolic link; name the file it points to, or choose another {}",
                                verb, path, option));
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
        throw Error(fmt::format("cannot {} {}: it is not a regular file; choose another {}", verb, path, option));
    try {
        io::check_can_create_file_in(folder.string());
    } catch (const Error& e) {
        if (refused_for_permission(e.error_number(), folder))
            throw Error(fmt::format("cannot {} {}: no permission to create a file in {} (run as root, or choose "
                                    "another {})",
                                    verb, path, folder.string(), option));
        throw Error(fmt::format("cannot {} {}: the folder {} cannot hold a new file ({}); choose another {}", verb, path,
                                folder.string(), std::strerror(e.error_number()), option));
    }
}

// What to do with the kept calibration: copy it as root where only a permission stood in the
// way; anything else (a folder gone, a file system that holds no files) no copy would mend.
std::string how_to_install(const std::string& kept, const std::string& output_path, int error_number) {
    if (refused_for_permission(error_number, folder_of(output_path)))
        return fmt::format("install it with: sudo cp {} {}", kept,
                           std::filesystem::weakly_canonical(std::filesystem::absolute(output_path)).string());
    return fmt::format("{} cannot hold the file: choose another --output (the daemon reads the file its "
                       "[Service] CalibrationPath= names)",
                       output_path);
}

// What the daemon did with its file, said after SetCalibration: where it saved the calibration,
// and whether it kept a previous file as PATH.bak (it does when a file was there). Read before
// the call; what cannot be read is left unsaid rather than keep the calibration from the daemon.
class DaemonSaveReport {
public:
    explicit DaemonSaveReport(DaemonClient& daemon) {
        try {
            path_ = daemon.calibration_path();
            calibrated_ = daemon.calibrated();
        } catch (const Error&) {
        }
        if (!path_) return;
        std::error_code ec;
        const bool there = std::filesystem::exists(*path_, ec);
        if (!ec) file_there_ = there;  // else this user may not look in its folder: not known
    }
    std::string words() const {
        const std::string where = path_ ? " to " + *path_ : std::string();
        const std::string backup = path_ ? *path_ + ".bak" : std::string("its .bak");
        std::string what = "it saved it" + where;
        if (file_there_) {
            what += *file_there_ ? ", keeping the previous file as " + backup : " (there was no calibration file before)";
        } else if (calibrated_) {
            what += *calibrated_ ? ", keeping the calibration it had as " + backup
                                 : " (it had no calibration applied before)";
        }
        return "The running daemon took the new calibration (SetCalibration) and applies it now; " + what + ".\n";
    }

private:
    std::optional<std::string> path_;  // nullopt: not known (a daemon from before its CalibrationPath)
    std::optional<bool> calibrated_;
    std::optional<bool> file_there_;   // nullopt: not known
};

void save(const CalibrateOptions& options, const Calibration& cal, Session& session, Screen& screen) {
    if (session.daemon) {
        // The running daemon is the one writer of its file. This process needs no write access to
        // it (a member of group magcald may calibrate).
        const DaemonSaveReport report(*session.daemon);
        session.daemon->set_calibration(cal);
        screen.text(report.words());
        return;
    }
    Calibration recorded = cal;
    if (session.chip) recorded.chip = *session.chip;  // the calibration belongs to this chip
    const bool had_previous = std::filesystem::exists(options.output_path);
    try {
        warn_if_not_durable(io::save_calibration(options.output_path, recorded, true, writer_of(recorded)));
    } catch (const Error& e) {
        // The run is not lost: the result goes where this user can write, with the way home.
        const std::string kept = keep_unsaved_result(recorded);
        throw Error(fmt::format("could not save to {}: {}. The new calibration is kept in {}; {}", options.output_path,
                                e.what(), kept, how_to_install(kept, options.output_path, e.error_number())));
    }
    screen.text(had_previous ? fmt::format("Saved to {}; the previous calibration is kept as {}.bak.\n",
                                           options.output_path, options.output_path)
                             : fmt::format("Saved to {} (there was no previous calibration).\n", options.output_path));
}

}  // namespace

int run_calibrate(const CalibrateOptions& options) {
    const bool terminal = ::isatty(STDIN_FILENO) == 1;
    if (!terminal && !options.yes) {
        throw Error(
            "standard input is not a terminal: 'magcald calibrate' is interactive (it asks you to turn the "
            "brick and waits for keys). Run it in a terminal, or, for a scripted run on the simulator, add "
            "--yes --device sim.");
    }
    if (options.yes && !(options.device && options.device->starts_with("sim"))) {
        throw Error("--yes answers every prompt itself, which only the simulated brick can follow: add --device sim");
    }
    if (options.samples < 10) throw ParseError(fmt::format("--samples {} is too few: use 10 or more", options.samples));

    InterruptGuard interrupts;
    TerminalMode mode(STDIN_FILENO);
    Screen screen(terminal && !options.yes);
    const service::DaemonConfig config = load_daemon_config(options);
    const std::optional<ExpectedField> expected = place_field(options, config, screen);
    Session session = open_session(options, config, screen);
    // A running daemon saves it itself (this user may not write its folder); --record and --plot
    // this process writes ("-": standard output).
    if (!session.daemon) check_can_write(options.output_path, "--output");
    if (options.record_path && *options.record_path != "-") check_can_write(*options.record_path, "--record");
    if (options.plot_path && *options.plot_path != "-") check_can_write(*options.plot_path, "--plot");
    std::optional<SimPoseFollower> follower;
    if (options.yes) {
        if (!session.sim) throw Error("--yes: the device is not a simulated board (sim, sim:hmc5883l, sim:qmc5883l)");
        follower.emplace(*session.sim);
    }

    ProcedureOptions procedure_options;
    procedure_options.method = options.method;
    procedure_options.samples_per_position = options.samples;
    procedure_options.readings_per_pose = 3 * options.samples;
    procedure_options.gyro_bias_step = session.gyro.has_value();
    procedure_options.gain_lsb_per_gauss = session.source->gain_lsb_per_gauss();
    // --noise is in counts at the HMC5883L's 1090 LSB/G; the same field noise is more counts
    // at a finer gain (the QMC5883L's 12000).
    procedure_options.stillness.noise_counts =
        options.noise_counts * procedure_options.gain_lsb_per_gauss / kDefaultGainLsbPerGauss;
    FitOptions fit_options;
    fit_options.gain_lsb_per_gauss = procedure_options.gain_lsb_per_gauss;
    if (expected) {
        fit_options.expected_field_ut = procedure_options.expected_field_ut = expected->total_ut;
        fit_options.expected_inclination_deg = procedure_options.expected_inclination_deg = expected->inclination_deg;
    }
    Procedure procedure(procedure_options);
    screen.text(introduction(options.method));

    while (true) {
        const Outcome outcome = run_steps(procedure, *session.source, screen, follower ? &*follower : nullptr);
        if (outcome == Outcome::Interrupted) return leave_untouched(screen, kExitInterrupted, "Interrupted.");
        if (outcome == Outcome::Quit) return leave_untouched(screen, kExitQuit, "Quit.");

        const Samples samples = procedure.samples();
        std::optional<Calibration> cal;
        std::optional<Verdict> verdict;
        try {
            std::string chosen;
            if (options.method) {
                cal = fit(*options.method, samples, fit_options);
            } else {
                AutoFit best = fit_auto(samples, fit_options);
                cal = std::move(best.calibration);
                chosen = "auto chose " + best.reason + "\n";
            }
            cal->date = utc_timestamp_now();
            if (expected) cal->location = expected->position;
            const std::string accel_words =
                session.accel ? calibrate_accelerometer(procedure.accel_poses(), *session.accel, *cal) : std::string();
            std::string gyro_words;
            if (const std::optional<GyroBiasMeasurement> measured = procedure.gyro_bias(); measured && session.gyro) {
                cal->gyro_bias = GyroBias{.model = *session.gyro, .bias_dps = measured->bias_dps,
                                          .temperature_c = measured->temperature_c};
                gyro_words = describe_gyro_bias(*cal->gyro_bias, *measured);
            }
            verdict = judge_calibration(*cal);
            std::string report = faces_only(options.method) ? "\nAll faces done.\n" : "\nAll steps done.\n";
            report += chosen;
            report += format_report(*cal, *verdict);
            report += accel_words;
            report += gyro_words;
            screen.text(report);
            if (expected) screen.text(fmt::format("Expected:      {}; the field is scaled to it.\n", describe(*expected)));
        } catch (const FitError& e) {
            const std::string why = expected ? fmt::format("{} (expected: {})", e.what(), describe(*expected)) : e.what();
            if (options.yes) throw FitError(why);
            screen.text(fmt::format("\nThe fit refused these readings: {}\nVerdict:       REDO\n", why));
        }
        const std::vector<std::string> written = write_side_files(options, samples, cal ? &*cal : nullptr, screen);

        if (options.yes) {
            if (verdict->level == Verdict::Level::Redo) {
                return leave_untouched(screen, kExitNotGoodEnough, "The verdict is redo.", written);
            }
            save(options, *cal, session, screen);
            return 0;
        }
        // The keys the prompt names are the keys that work: Enter saves only a result worth saving.
        const bool enter_saves = cal && verdict->level != Verdict::Level::Redo;
        const std::string where = session.daemon ? "the running daemon" : options.output_path;
        const std::vector<Face> named = verdict ? verdict->faces_to_redo : std::vector<Face>{};
        const std::string question =
            (!cal ? "r = redo the last step, b = back a face, q = quit\n"
             : enter_saves
                 ? fmt::format("Save to {}? y or Enter = save, r = redo the last step, b = back a face, "
                               "q = quit without saving\n", where)
                 : fmt::format("Save to {} anyway? y = save, r = redo the last step, b = back a face, "
                               "q = quit without saving\n", where)) +
            face_redo_keys(procedure, named);
        screen.text(question);
        while (true) {
            const auto answer = wait_for_answer();
            if (*answer == Input::RedoNamed || *answer == Input::PickFace) {
                const std::optional<std::vector<Face>> faces =
                    *answer == Input::RedoNamed ? std::optional(named) : pick_face(screen);
                if (faces && !faces->empty() && procedure.redo_faces(*faces)) {
                    show_notices(procedure, screen);
                    break;
                }
                screen.text(question);
                continue;
            }
            if (*answer == Input::Interrupt) return leave_untouched(screen, kExitInterrupted, "Interrupted.", written);
            if (*answer == Input::Quit || *answer == Input::No)
                return leave_untouched(screen, kExitQuit, "Not saved.", written);
            if (cal && (*answer == Input::Yes || (*answer == Input::Take && verdict->level != Verdict::Level::Redo))) {
                save(options, *cal, session, screen);
                return 0;
            }
            if (*answer == Input::Redo || *answer == Input::Back) {
                procedure.press(*key_for(*answer));
                show_notices(procedure, screen);
                break;
            }
        }
    }
}

void add_calibrate_command(CLI::App& app) {
    auto options = std::make_shared<CalibrateOptions>();
    options->output_path = service::default_calibration_path();
    auto method = std::make_shared<std::string>(method_label(options->method));
    auto* command = app.add_subcommand(
        "calibrate", "Interactive calibration: guides you through the free rotation and the faces, fits, saves atomically");
    command->add_option("--method", *method,
                        "seed (the paper: two positions a face), six-face (a whole turn a face), ellipsoid (the "
                        "sensor turned in every direction, no brick), hybrid (that, then the six whole turns), "
                        "gravity (that, then still poses in different directions: no brick, needs an "
                        "accelerometer) or auto (hybrid's steps, the faces may be skipped; the best fit the readings support); "
                        "default " + *method)
        ->check(CLI::IsMember(method_names_and_auto()));
    command->add_option("--device", options->device,
                        "I2C bus device (e.g. /dev/i2c-1) or 'sim'; default: Device= of the daemon's config. "
                        "Ignored when the daemon is running (readings then come through it)");
    add_address_option(*command, options->address);
    command->add_option("--chip", options->chip, "auto, hmc5883l or qmc5883l (default: Chip= of the daemon's config, "
                                                 "else auto)")
        ->each([options](const std::string&) { options->chip_given = true; });
    command->add_option("--samples", options->samples,
                        "readings averaged at each position (seed), at least this many a turn (six-face), three "
                        "times this many at each still pose (gravity); default 100")
        ->check(whole_number_in_range(10, 100000));  // a usage error (exit 2), before anything is asked
    command->add_option("--record", options->record_path, "write every reading used to FILE.csv (magcald fit's format)");
    command->add_option("--plot", options->plot_path, "write an SVG of the readings before and after correction");
    command->add_option("--output", options->output_path, "calibration file to write (default: the daemon's, " +
                                                              options->output_path + ")");
    command->add_option("--bus", options->bus, "D-Bus to look for the daemon on: system (default), session, or an "
                                               "address");
    command->add_option("--noise", options->noise_counts, "sensor noise in counts the stillness test allows for "
                                                          "(default 2)")
        ->check(number_in_range(0.5, 50.0, "counts"));
    add_location_options(*command, options->location);
    command->add_option("--config", options->config_path,
                        "the daemon's config, for Device= and [Location] (default " + service::default_config_path() +
                            ", if it exists)");
    command->add_flag("--yes", options->yes,
                      "answer every prompt (for scripted runs: needs --device sim, whose brick follows the prompts)");
    command->callback([options, method] {
        options->method = parse_method(*method);  // empty for auto (IsMember checked the rest)
        const int code = run_calibrate(*options);
        if (code != 0) throw CLI::RuntimeError(code);
    });
}

}  // namespace magcald::cli
