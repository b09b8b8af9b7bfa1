#include "magcald/cli/calibrate.hpp"

#include "magcald/cli/calibrate_dbus.hpp"
#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/cli/calibrate_report.hpp"
#include "magcald/cli/calibrate_source.hpp"
#include "magcald/cli/calibrate_terminal.hpp"
#include "magcald/cli/commands.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/sample_csv.hpp"
#include "magcald/core/svg_plot.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/device_opener.hpp"
#include "magcald/io/files.hpp"
#include "magcald/service/config.hpp"
#include "magcald/sim/sim_control.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <fmt/core.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace magcald::cli {
namespace {

using Clock = std::chrono::steady_clock;

// The methods the interactive procedure can collect readings for (the brick's faces).
std::map<std::string, CalibrationMethod> fit_method_map() {
    std::map<std::string, CalibrationMethod> map;
    for (CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace})
        map.emplace(method_name(method), method);
    return map;
}

// What the person at the keyboard sees. Live: the status line is redrawn in place.
class Screen {
public:
    explicit Screen(bool live) : live_(live) {}
    void text(const std::string& s) {
        clear_status();
        std::fputs(s.c_str(), stdout);
        std::fflush(stdout);
    }
    void status(const std::string& line) {
        if (!live_) return;
        const auto now = Clock::now();
        if (now - last_status_ < std::chrono::milliseconds(100)) return;
        last_status_ = now;
        std::fputs(("\r\x1b[K" + line).c_str(), stdout);
        std::fflush(stdout);
        status_shown_ = true;
    }
    void clear_status() {
        if (status_shown_) std::fputs("\r\x1b[K", stdout);
        status_shown_ = false;
    }

private:
    bool live_;
    bool status_shown_ = false;
    Clock::time_point last_status_{};
};

// For --yes on the simulator: the simulated brick does what each prompt asks.
class SimPoseFollower {
public:
    explicit SimPoseFollower(sim::SimTarget& sim) : controller_(sim) {}

    // Poses the brick for the step once, presses Enter when it is still (or at once for a turn)
    // and starts the turn.
    void act(Procedure& procedure) {
        if (procedure.phase() != Phase::Waiting) return;
        const Step& step = procedure.step();
        const auto key = std::make_pair(procedure.step_index(), step.position);
        if (posed_ != key) {
            controller_.apply(fmt::format("face {} {}", face_name(step.face), step.whole_turn ? 0.0 : *step.turn_deg()));
            posed_ = key;
            return;
        }
        if (!procedure.live_still()) return;
        procedure.press(Key::Take);
        if (step.whole_turn) controller_.apply("spin 45");
        else posed_.reset();  // after a rejection the step is posed again
    }

private:
    sim::SimController controller_;
    std::optional<std::pair<std::size_t, int>> posed_;
};

struct Session {
    std::unique_ptr<SampleSource> source;
    std::optional<DaemonClient> daemon;
    std::optional<ChipModel> chip;  // the chip read directly (the daemon records its own)
    std::shared_ptr<sim::SimBoard> sim;  // the simulated board, when the source is a direct "sim"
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
        const double default_gain = *chip == ChipModel::Qmc5883l ? 12000.0 : kDefaultGainLsbPerGauss;
        session.source =
            std::make_unique<DbusSource>(*session.daemon, config.gain_lsb_per_gauss.value_or(default_gain), *chip);
        screen.text(fmt::format("The magcald daemon is running: readings come through its ReadRaw ({}).\n",
                                session.daemon->bus_description()));
        return session;
    }
    const std::string path = options.device.value_or(config.device);
    session.sim = io::demo_board(path);
    DeviceOptions device{.path = path, .address = options.address, .chip = options.chip};
    if (!options.chip_given && config.chip) device.chip = std::string(chip_name(*config.chip));
    if (options.address == 0 && config.address) device.address = *config.address;
    chip::Sensor sensor = open_sensor(device);
    session.chip = sensor.model();
    session.source = std::make_unique<DirectSource>(std::move(sensor));
    screen.text(fmt::format("Reading {} directly.\n", session.source->description()));
    return session;
}

enum class Outcome { Review, Quit, Interrupted };

std::optional<Key> key_for(Input input) {
    switch (input) {
        case Input::Take: return Key::Take;
        case Input::Redo: return Key::Redo;
        case Input::Back: return Key::Back;
        case Input::Quit: return Key::Quit;
        default: return std::nullopt;
    }
}

// Prints the notices; true when the step's prompt should be shown again (the step restarted).
bool show_notices(Procedure& procedure, Screen& screen) {
    bool prompt_again = false;
    for (const auto& notice : procedure.take_notices()) {
        const bool problem = notice.kind != Notice::Kind::Taken;
        screen.text(fmt::format("{}{}\n", problem ? "  ! " : "  ok ", notice.message));
        using Kind = Notice::Kind;
        if (notice.kind == Kind::SameFace || notice.kind == Kind::Redo || notice.kind == Kind::Back) prompt_again = true;
    }
    return prompt_again;
}

Outcome run_steps(Procedure& procedure, SampleSource& source, Screen& screen, SimPoseFollower* follower) {
    constexpr std::size_t kNotPrompted = static_cast<std::size_t>(-1);
    std::size_t prompted = kNotPrompted;
    while (true) {
        if (InterruptGuard::interrupted()) return Outcome::Interrupted;
        if (procedure.phase() == Phase::Review) return Outcome::Review;
        if (procedure.phase() == Phase::Quit) return Outcome::Quit;
        if (prompted != procedure.step_index()) {
            screen.text(step_prompt(procedure.step(), procedure.step_index(), procedure.steps().size()));
            prompted = procedure.step_index();
        }
        if (follower) {
            follower->act(procedure);
        } else if (const auto input = poll_input(STDIN_FILENO, 0)) {
            if (*input == Input::Interrupt) return Outcome::Interrupted;
            if (const auto key = key_for(*input)) procedure.press(*key);
        }
        procedure.feed(source.next());
        if (show_notices(procedure, screen)) prompted = kNotPrompted;
        screen.status(status_line(procedure));
    }
}

void write_side_files(const CalibrateOptions& options, const Samples& samples, const Calibration* cal,
                      Screen& screen) {
    if (options.record_path) {
        write_output(*options.record_path,
                                  "# magcald calibrate --method " + std::string(method_name(options.method)) +
                                      "; refit with: magcald fit --method " + std::string(method_name(options.method)) +
                                      "\n" + format_sample_csv(samples));
        screen.text(fmt::format("Recorded {} readings to {}.\n", samples.size(), *options.record_path));
    }
    if (options.plot_path && cal) {
        write_output(*options.plot_path, render_calibration_svg(samples, *cal));
        screen.text(fmt::format("Plot written to {}.\n", *options.plot_path));
    }
}

std::optional<Input> wait_for_answer() {
    while (!InterruptGuard::interrupted()) {
        if (const auto input = poll_input(STDIN_FILENO, 100)) return input;
    }
    return Input::Interrupt;
}

int leave_untouched(Screen& screen, int code, std::string_view why) {
    screen.text(fmt::format("\n{} Nothing was written; the existing calibration is untouched.\n", why));
    return code;
}

void save(const CalibrateOptions& options, const Calibration& cal, Session& session, Screen& screen) {
    if (session.daemon) {
        // The running daemon is the one writer of its file: it keeps the previous one as .bak.
        // This process needs no write access to the file (a member of group magcald may calibrate).
        session.daemon->set_calibration(cal);
        screen.text("The running daemon took the new calibration (SetCalibration): it saved it, keeping the "
                    "previous one as .bak, and applies it now.\n");
        return;
    }
    Calibration recorded = cal;
    if (session.chip) recorded.chip = *session.chip;  // the calibration belongs to this chip
    warn_if_not_durable(io::save_calibration(options.output_path, recorded, true));
    screen.text(fmt::format("Saved to {} (the previous file, if any, is kept as {}.bak).\n", options.output_path,
                            options.output_path));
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
    std::optional<SimPoseFollower> follower;
    if (options.yes) {
        if (!session.sim) throw Error("--yes: the device is not a simulated board (sim, sim:hmc5883l, sim:qmc5883l)");
        follower.emplace(*session.sim);
    }

    ProcedureOptions procedure_options;
    procedure_options.method = options.method;
    procedure_options.samples_per_position = options.samples;
    procedure_options.gain_lsb_per_gauss = session.source->gain_lsb_per_gauss();
    // --noise is in counts at the HMC5883L's 1090 LSB/G; the same field noise is more counts
    // at a finer gain (the QMC5883L's 12000).
    procedure_options.stillness.noise_counts =
        options.noise_counts * procedure_options.gain_lsb_per_gauss / kDefaultGainLsbPerGauss;
    Procedure procedure(procedure_options);
    screen.text(fmt::format(
        "Six-face calibration, method {}. Keys: Enter = take, r = redo the last step, b = back a face, "
        "q = quit.\nMark the faces of the brick +X -X +Y -Y +Z -Z (x forward, y left, z up) before you start.\n",
        method_name(options.method)));

    while (true) {
        const Outcome outcome = run_steps(procedure, *session.source, screen, follower ? &*follower : nullptr);
        if (outcome == Outcome::Interrupted) return leave_untouched(screen, kExitInterrupted, "Interrupted.");
        if (outcome == Outcome::Quit) return leave_untouched(screen, kExitQuit, "Quit.");

        const Samples samples = procedure.samples();
        std::optional<Calibration> cal;
        std::optional<Verdict> verdict;
        try {
            FitOptions fit_options;
            fit_options.gain_lsb_per_gauss = procedure_options.gain_lsb_per_gauss;
            if (expected) fit_options.expected_field_ut = expected->total_ut;
            cal = fit(options.method, samples, fit_options);
            cal->date = utc_timestamp_now();
            if (expected) cal->location = expected->position;
            verdict = judge_calibration(*cal);
            screen.text("\nAll faces done.\n" + format_report(*cal, *verdict));
            if (expected) screen.text(fmt::format("Expected:      {}; the field is scaled to it.\n", describe(*expected)));
        } catch (const FitError& e) {
            const std::string why = expected ? fmt::format("{} (expected: {})", e.what(), describe(*expected)) : e.what();
            if (options.yes) throw FitError(why);
            screen.text(fmt::format("\nThe fit refused these readings: {}\nVerdict:       REDO\n", why));
        }
        write_side_files(options, samples, cal ? &*cal : nullptr, screen);

        if (options.yes) {
            if (verdict->level == Verdict::Level::Redo) {
                return leave_untouched(screen, kExitNotGoodEnough, "The verdict is redo.");
            }
            save(options, *cal, session, screen);
            return 0;
        }
        screen.text(cal ? fmt::format("Save to {}? y = save, r = redo the last step, b = back a face, "
                                      "q = quit without saving\n",
                                      options.output_path)
                        : "r = redo the last step, b = back a face, q = quit\n");
        while (true) {
            const auto answer = wait_for_answer();
            if (*answer == Input::Interrupt) return leave_untouched(screen, kExitInterrupted, "Interrupted.");
            if (*answer == Input::Quit || *answer == Input::No) return leave_untouched(screen, kExitQuit, "Not saved.");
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
    auto* command = app.add_subcommand(
        "calibrate", "Interactive six-face calibration: guides you through the faces, fits, saves atomically");
    command->add_option("--method", options->method, "seed (the paper: two positions a face) or six-face (a whole "
                                                     "turn a face; default)")
        ->transform(CLI::CheckedTransformer(fit_method_map()));
    command->add_option("--device", options->device,
                        "I2C bus device (e.g. /dev/i2c-1) or 'sim'; default: Device= of the daemon's config. "
                        "Ignored when the daemon is running (readings then come through it)");
    add_address_option(*command, options->address);
    command->add_option("--chip", options->chip, "auto, hmc5883l or qmc5883l (default: Chip= of the daemon's config, "
                                                 "else auto)")
        ->each([options](const std::string&) { options->chip_given = true; });
    command->add_option("--samples", options->samples,
                        "readings averaged at each position (seed), at least this many a turn (six-face); default 100");
    command->add_option("--record", options->record_path, "write every reading used to FILE.csv (magcald fit's format)");
    command->add_option("--plot", options->plot_path, "write an SVG of the readings before and after correction");
    command->add_option("--output", options->output_path, "calibration file to write (default: the daemon's, " +
                                                              options->output_path + ")");
    command->add_option("--bus", options->bus, "D-Bus to look for the daemon on: system (default), session, or an "
                                               "address");
    command->add_option("--noise", options->noise_counts, "sensor noise in counts the stillness test allows for "
                                                          "(default 2)")
        ->check(CLI::Range(0.5, 50.0));
    add_location_options(*command, options->location);
    command->add_option("--config", options->config_path,
                        "the daemon's config, for Device= and [Location] (default " + service::default_config_path() +
                            ", if it exists)");
    command->add_flag("--yes", options->yes,
                      "answer every prompt (for scripted runs: needs --device sim, whose brick follows the prompts)");
    command->callback([options] {
        const int code = run_calibrate(*options);
        if (code != 0) throw CLI::RuntimeError(code);
    });
}

}  // namespace magcald::cli
