#include "magcald/cli/calibrate_terminal.hpp"

#include "magcald/cli/calibrate_report.hpp"
#include "magcald/core/text.hpp"

#include <fmt/core.h>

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

std::optional<Input> poll_input(int fd, int timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0 || !(p.revents & (POLLIN | POLLHUP))) return std::nullopt;
    char byte = 0;
    if (::read(fd, &byte, 1) != 1) return Input::Quit;  // end of input: nobody is there to answer
    return input_from_byte(byte);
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
            "Hold the sensor (or the brick) in your hand, away from steel, magnets and cables, and press Enter. "
            "Then turn it slowly in every direction: round and round, on its sides, nose up and down, upside "
            "down (about a minute). The map shows the directions seen so far (#) and the empty ones (.): turn "
            "towards the empty ones. It ends by itself when the sphere is covered and the fit is good.\n",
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

std::string sphere_map(const std::array<bool, kSphereCellCount>& covered) {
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
    std::string out;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const char* label = i == 0 ? "  up   " : i + 1 == rows.size() ? "  down " : "       ";
        out += label + std::string((width - rows[i].size()) / 2, ' ') + rows[i] + "\n";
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
        case Phase::Rotating: {
            const auto& fit = procedure.free_fit();
            return sphere_map(procedure.free_cells()) + line +
                   fmt::format("\n  sphere covered {} {:3.0f} %  {} readings, {} rejected  {}",
                               progress_bar(procedure.free_coverage(), 20), 100.0 * procedure.free_coverage(),
                               procedure.free_readings(), procedure.free_rejected(),
                               fit ? fmt::format("fit: {} deg", about_heading_error(fit->quality.expected_heading_error_deg))
                                   : "fit: not yet");
        }
        default:
            break;
    }
    return line;
}

}  // namespace magcald::cli
