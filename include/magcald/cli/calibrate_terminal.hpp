// The terminal side of `magcald calibrate`: key input without line buffering (restored on
// every exit path, Ctrl-C included), and what the screen shows. The text builders are pure so
// they can be tested without a terminal.
#pragma once

#include "magcald/cli/calibrate_procedure.hpp"
#include "magcald/sim/guided_hand.hpp"

#include <termios.h>

#include <csignal>
#include <optional>
#include <string>

namespace magcald::cli {

enum class Input { Take, Redo, Back, Quit, Finish, Skip, Yes, No, RedoNamed, PickFace, Interrupt };

// Enter -> Take, r -> Redo, b -> Back, q -> Quit, f -> Finish, s -> Skip, y -> Yes, n -> No,
// v -> RedoNamed (the faces the verdict names), p -> PickFace, Ctrl-C -> Interrupt.
std::optional<Input> input_from_byte(char byte);

// No line buffering and no echo on `fd` while alive; the previous settings come back in the
// destructor. Signals stay on, so Ctrl-C still raises SIGINT (see InterruptGuard).
class TerminalMode {
public:
    explicit TerminalMode(int fd);
    ~TerminalMode();
    TerminalMode(const TerminalMode&) = delete;
    TerminalMode& operator=(const TerminalMode&) = delete;

private:
    int fd_;
    bool changed_ = false;
    termios saved_{};
};

// SIGINT, SIGTERM and SIGHUP set a flag instead of killing the process, so the terminal is
// restored and nothing is written; the previous handlers come back in the destructor.
class InterruptGuard {
public:
    InterruptGuard();
    ~InterruptGuard();
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;
    static bool interrupted();

private:
    struct sigaction saved_int_{}, saved_term_{}, saved_hup_{};
};

// Waits up to timeout_ms for one key on fd; nullopt when none came (or on a signal). The end
// of input reads as q: nobody is there to answer.
std::optional<Input> poll_input(int fd, int timeout_ms);
std::optional<char> poll_byte(int fd, int timeout_ms);  // the same, the byte itself

// The brick with the face that must point up marked on its top.
std::string brick_picture(Face up);
// What to do for a step, with the picture at the first position of a face; `can_finish` adds
// that f ends the run here (auto, after the free rotation).
std::string step_prompt(const Step& step, std::size_t index, std::size_t total, bool can_finish = false);
// The direction sphere's cells (sphere_coverage.hpp) as rows of text from the north pole
// (+z up) to the south: '#' a cell holding a reading, '.' an empty one, each row centred. The
// cells are the field's directions in the body; the rows are labelled with the pose that
// shows them at the field's inclination `dip_deg` (positive down): "upside down" at the top
// and "level" at the bottom north of the magnetic equator.
std::string sphere_map(const std::array<bool, kSphereCellCount>& covered, double dip_deg = 60.0);
// The pose that shows the field along `field_direction` (body axes), as a person is told it:
// the side (or edge, or corner) to point down ("nose down (+X down), and round about the
// vertical"), up south of the magnetic equator, or to magnetic north where the field is
// within 45 degrees of the horizontal.
std::string turn_words(const Eigen::Vector3d& field_direction, double dip_deg);
// The same as a hand takes it (sim::GuidedHand): the body direction the words name (a side,
// an edge, a corner: `field_direction` turned over where the field rises) and where it points
// (down, or north).
sim::HandAim turn_aim(const Eigen::Vector3d& field_direction, double dip_deg);
// "[#########...........]"
std::string progress_bar(double fraction, int width);
// The live state: the reading, still or moving, and the progress of the step; during the free
// rotation the sphere map above it, and the share covered, the readings rejected and the fit.
std::string status_line(const Procedure& procedure);
// The gravity method's poses so far, above the status line of a pose step: each side up seen
// (#) or not (.), and the corners seen.
std::string gravity_map(const GravityCoverage& coverage);

}  // namespace magcald::cli
