#include "magcald/cli/calibrate_terminal.hpp"

#include "magcald/cli/calibrate_report.hpp"
#include "magcald/core/text.hpp"

#include <fmt/format.h>

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

namespace magcald::cli {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;

extern "C" void on_interrupt_signal(int) { g_interrupted = 1; }

}  // namespace

std::optional<Input> input_from_byte(char byte) {
    switch (byte) {
        case '\r':
        case '\n':
        case ' ':
            return Input::Take;
        case 'r':
        case 'R':
            return Input::Redo;
        case 'b':
        case 'B':
            return Input::Back;
        case 'q':
        case 'Q':
            return Input::Quit;
        case 'f':
        case 'F':
            return Input::Finish;
        case 's':
        case 'S':
            return Input::Skip;
        case 'y':
        case 'Y':
            return Input::Yes;
        case 'n':
        case 'N':
            return Input::No;
        case 'v':
        case 'V':
            return Input::RedoNamed;
        case 'p':
        case 'P':
            return Input::PickFace;
        case 0x03:
            return Input::Interrupt;
        default:
            return std::nullopt;
    }
}

TerminalMode::TerminalMode(int fd) : fd_(fd) {
    if (::tcgetattr(fd_, &saved_) != 0) return;  // not a terminal: nothing to change
    termios raw = saved_;
    raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
    raw.c_cc[VMIN] = 1;
    raw.c_cc[VTIME] = 0;
    changed_ = ::tcsetattr(fd_, TCSANOW, &raw) == 0;
}

TerminalMode::~TerminalMode() {
    if (changed_) ::tcsetattr(fd_, TCSANOW, &saved_);
}

InterruptGuard::InterruptGuard() {
    g_interrupted = 0;
    struct sigaction action {};
    action.sa_handler = on_interrupt_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;  // no SA_RESTART: poll() returns at once
    ::sigaction(SIGINT, &action, &saved_int_);
    ::sigaction(SIGTERM, &action, &saved_term_);
    ::sigaction(SIGHUP, &action, &saved_hup_);
}

InterruptGuard::~InterruptGuard() {
    ::sigaction(SIGINT, &saved_int_, nullptr);
    ::sigaction(SIGTERM, &saved_term_, nullptr);
    ::sigaction(SIGHUP, &saved_hup_, nullptr);
}

bool InterruptGuard::interrupted() { return g_interrupted != 0; }

std::optional<char> poll_byte(int fd, int timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0 || !(p.revents & (POLLIN | POLLHUP))) return std::nullopt;
    char byte = 0;
    if (::read(fd, &byte, 1) != 1) return 'q';  // end of input: nobody is there to answer
    return byte;
}

std::optional<Input> poll_input(int fd, int timeout_ms) {
    const std::optional<char> byte = poll_byte(fd, timeout_ms);
    if (!byte) return std::nullopt;
    return input_from_byte(*byte);
}

std::string brick_picture(Face up) {
    const std::string label = to_upper(face_name(up));
    return fmt::format(
        "        +------------+\n"
        "       /    {:<3}     /|\n"
        "      /    up      / |\n"
        "     +------------+  |\n"
        "     |            |  +\n"
        "     |            | /\n"
        "     +------------+/\n"
        "     =====table=====\n",
        label);
}

// A gravity pose: the first six suggest a side each, the rest any direction between sides.
std::string pose_prompt(const Step& step, std::size_t index, std::size_t total) {
    const std::string where =
        step.pose <= 6 ? fmt::format("with its {} side up", to_upper(face_name(step.face)))
                       : std::string("tipped onto an edge or a corner (two or three sides up at once), a direction "
                                     "no pose has had");
    return fmt::format("\nStep {} of {}: still pose {}\n"
                       "Put the body down {}, propped so it cannot move (any heading), let go of it, and press "
                       "Enter; leave it untouched for the few seconds it is measured. No square brick is needed: the "
                       "accelerometer measures which way is up.\n",
                       index + 1, total, step.pose, where);
}

std::string step_prompt(const Step& step, std::size_t index, std::size_t total, bool can_finish) {
    if (step.free_rotation) {
        return fmt::format(
            "\nStep {} of {}: free rotation\n"
            "Hold the sensor (or the brick) level in your hand, the right way up, away from steel, magnets and "
            "cables, and press Enter. Then turn it slowly in every direction: on its sides, nose up and down, "
            "upside down. Once the readings spread, a map shows the field's directions seen so far (#) and the "
            "empty ones (.), and the line under it names the pose to turn to next (\"next: turn it nose down "
            "(+X down), and round about the vertical\"). It ends by itself when the sphere is covered and the fit "
            "is good: about a minute.\n",
            index + 1, total);
    }
    if (step.gyro_still) {
        return fmt::format(
            "\nStep {} of {}: hold still (the gyroscope)\n"
            "Put the board (or the brick) down where nothing shakes it, any side up, hands off, and press Enter. "
            "It is measured for a few seconds: the gyroscope's reading at rest is its bias, which the daemon's "
            "attitude filter starts from. s skips this step (the daemon then learns the bias at rest, later).\n",
            index + 1, total);
    }
    if (step.pose) return pose_prompt(step, index, total);
    const std::string face = to_upper(face_name(step.face));
    std::string text = fmt::format("\nStep {} of {}: face {} up", index + 1, total, face);
    if (step.whole_turn) {
        text += fmt::format(
            "\n{}Put the brick flat with {} up and press Enter. Then turn it slowly by hand, one whole turn, "
            "keeping it flat on the table with {} up (about 20 seconds); it ends by itself when the turn is "
            "covered.\n",
            brick_picture(step.face), face, face);
    } else if (step.position == 0) {
        text += fmt::format("\n{}Put the brick flat with {} up, let go, and press Enter.\n", brick_picture(step.face),
                            face);
    } else {
        text += fmt::format(", turned half a turn.\nTurn the brick 180 degrees about the vertical, keep {} up, let "
                            "go, and press Enter.\n",
                            face);
    }
    if (can_finish) text += "No square brick? Press f to finish with the free rotation alone.\n";
    return text;
}

namespace {

// The body's sides, by axis and sign: what a person holding it calls them (x forward, y left,
// z up, as the brick is marked).
const char* side_name(int axis, bool positive) {
    static constexpr const char* kNames[3][2] = {{"tail", "nose"}, {"right side", "left side"}, {"bottom", "top"}};
    return kNames[axis][positive ? 1 : 0];
}

std::string axis_label(int axis, bool positive) { return fmt::format("{}{}", positive ? '+' : '-', "XYZ"[axis]); }

// A side alone put down, in a person's words.
std::string one_side_down(int axis, bool positive) {
    static constexpr const char* kPoses[3][2] = {{"nose up", "nose down"},
                                                 {"on its right side", "on its left side"},
                                                 {"level, the right way up", "upside down"}};
    return fmt::format("{} ({} down)", kPoses[axis][positive ? 1 : 0], axis_label(axis, positive));
}

// How steep the field is where a side pointed down (or up) puts the field along it; below it,
// the field is nearer the horizontal and the side is pointed north instead.
constexpr double kSteepFieldDeg = 45.0;

}  // namespace

sim::HandAim turn_aim(const Eigen::Vector3d& field_direction, double dip_deg) {
    // The body shows the field along `d` when d points along the field: down where the field
    // dips (north of the magnetic equator), up where it rises (the opposite side down), north
    // near the equator.
    const Eigen::Vector3d d = field_direction.normalized();
    if (std::abs(dip_deg) < kSteepFieldDeg) return {d, Eigen::Vector3d::UnitX()};
    return {dip_deg < 0.0 ? Eigen::Vector3d(-d) : d, -Eigen::Vector3d::UnitZ()};
}

std::string turn_words(const Eigen::Vector3d& field_direction, double dip_deg) {
    const bool steep = std::abs(dip_deg) >= kSteepFieldDeg;
    const Eigen::Vector3d d = turn_aim(field_direction, dip_deg).body_axis;
    std::vector<int> axes;  // the axes d leans along, largest first
    for (int axis = 0; axis < 3; ++axis)
        if (std::abs(d[axis]) > 0.35 * d.norm()) axes.push_back(axis);
    std::stable_sort(axes.begin(), axes.end(), [&d](int a, int b) { return std::abs(d[a]) > std::abs(d[b]); });
    std::vector<std::string> sides, labels;
    for (int axis : axes) {
        sides.emplace_back(side_name(axis, d[axis] > 0.0));
        labels.push_back(axis_label(axis, d[axis] > 0.0));
    }
    if (axes.size() == 1 && steep) return one_side_down(axes.front(), d[axes.front()] > 0.0) + ", and round about the vertical";
    const std::string named = sides.size() == 1   ? sides[0]
                              : sides.size() == 2 ? sides[0] + " and " + sides[1]
                                                  : sides[0] + ", " + sides[1] + " and " + sides[2];
    if (!steep)
        return fmt::format("so that its {} ({}) point{} to magnetic north, and round about that line", named,
                           fmt::join(labels, " "), sides.size() == 1 ? "s" : "");
    return fmt::format("on {}: its {} {} down ({}), and round about the vertical", sides.size() == 2 ? "an edge" : "a corner",
                       named, sides.size() == 2 ? "both" : "all", fmt::join(labels, " "));
}

std::string sphere_map(const std::array<bool, kSphereCellCount>& covered, double dip_deg) {
    // Consecutive cells with the same centre height form one collar (a row of the map).
    std::vector<std::string> rows;
    double row_z = 2.0;
    for (int cell = 0; cell < kSphereCellCount; ++cell) {
        const double z = sphere_cell_centre(cell).z();
        if (std::abs(z - row_z) > 1e-9 || rows.empty()) {
            rows.emplace_back();
            row_z = z;
        }
        if (!rows.back().empty()) rows.back() += ' ';
        rows.back() += covered[static_cast<std::size_t>(cell)] ? '#' : '.';
    }
    // Cells are numbered north half first, each half from its pole; show north to south.
    const std::size_t half = rows.size() / 2;
    std::reverse(rows.begin() + static_cast<std::ptrdiff_t>(half), rows.end());
    std::size_t width = 0;
    for (const auto& row : rows) width = std::max(width, row.size());
    // The rows run from the field along +Z to the field along -Z: labelled with the pose that
    // shows each (the top row upside down where the field dips, the bottom row level).
    const bool dips = dip_deg >= 0.0;
    const bool steep = std::abs(dip_deg) >= kSteepFieldDeg;
    const std::string top = steep ? (dips ? "upside down" : "level") : "+Z to north";
    const std::string bottom = steep ? (dips ? "level" : "upside down") : "-Z to north";
    const std::string middle = steep ? "on a side" : "level";
    std::string out;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const std::string& label = i == 0 ? top : i + 1 == rows.size() ? bottom : i == rows.size() / 2 ? middle : "";
        out += fmt::format("  {:<12} {}{}\n", label, std::string((width - rows[i].size()) / 2, ' '), rows[i]);
    }
    return out;
}

std::string progress_bar(double fraction, int width) {
    const int filled = std::clamp(static_cast<int>(std::lround(fraction * width)), 0, width);
    // Not "[" + std::string&&: g++ 12 at -O3 warns -Wrestrict there (a false positive, GCC PR 105329).
    return fmt::format("[{}{}]", std::string(static_cast<std::size_t>(filled), '#'),
                       std::string(static_cast<std::size_t>(width - filled), '.'));
}

// The gravity poses' map: each side up seen (#) or not (.), and the corners.
std::string gravity_map(const GravityCoverage& coverage) {
    std::string text = "  gravity seen:";
    for (std::size_t f = 0; f < kAllFaces.size(); ++f)
        text += fmt::format(" {} {}", face_name(kAllFaces[f]), coverage.sides[f] ? '#' : '.');
    return text + fmt::format("  corners {}\n", coverage.corners);
}

namespace {

// The free rotation: the map once it holds directions (or why it does not yet), the reading,
// the share covered with what to turn to next, and the trial fit.
std::string free_rotation_status(const Procedure& procedure, const std::string& reading) {
    const auto& fit = procedure.free_fit();
    const std::string fit_words =
        fit ? fmt::format("fit: {} deg", about_heading_error(fit->quality.expected_heading_error_deg)) : "fit: not yet";
    const std::string counts = fmt::format("{} readings, {} rejected", procedure.free_readings(), procedure.free_rejected());
    if (!procedure.free_map_ready()) {
        // Plain words here; Enter gives the fit's own reason.
        const bool still = procedure.free_readings() >= static_cast<std::size_t>(kMinEllipsoidReadings) &&
                           procedure.free_spread_ut() < procedure.free_spread_needed_ut();
        const std::string why = !still ? "keep turning it, on its sides and upside down too: the readings do not yet show "
                                      "the field's shape"
                                    : "turn it: the readings have hardly moved";
        return fmt::format("  map: not yet ({})\n{}\n  sphere covered {} {:3.0f} %  {}  {}", why, reading,
                           progress_bar(0.0, 20), 0.0, counts, fit_words);
    }
    std::string next;
    if (const auto& region = procedure.free_next_turn())
        next = fmt::format("\n  next: turn it {}", turn_words(region->direction, procedure.free_dip_deg()));
    return sphere_map(procedure.free_cells(), procedure.free_dip_deg()) + reading +
           fmt::format("\n  sphere covered {} {:3.0f} %  {}  {}{}", progress_bar(procedure.free_coverage(), 20),
                       100.0 * procedure.free_coverage(), counts, fit_words, next);
}

}  // namespace

std::string status_line(const Procedure& procedure) {
    std::string line;
    if (procedure.step().pose && procedure.phase() != Phase::Review)
        line = gravity_map(procedure.gravity_coverage_so_far());
    if (const auto& r = procedure.latest()) {
        if (r->saturated) {
            line += "  reading SATURATED (-4096)";
        } else {
            line += fmt::format("  X {:6.0f}  Y {:6.0f}  Z {:6.0f}", r->counts.x(), r->counts.y(), r->counts.z());
        }
    } else {
        line += "  no reading yet";
    }
    switch (procedure.phase()) {
        case Phase::Waiting:
            line += procedure.live_still() ? "  still   - press Enter" : "  moving";
            break;
        case Phase::Settling:
            line += "  waiting for the brick to be still";
            break;
        case Phase::Measuring:
            line += fmt::format("  measuring {} {:3.0f} %", progress_bar(procedure.progress(), 20),
                                100.0 * procedure.progress());
            break;
        case Phase::Turning:
            line += fmt::format("  turn covered {} {:3.0f} %", progress_bar(procedure.coverage(), 20),
                                100.0 * procedure.coverage());
            break;
        case Phase::Rotating:
            return free_rotation_status(procedure, line);
        default:
            break;
    }
    return line;
}

}  // namespace magcald::cli
