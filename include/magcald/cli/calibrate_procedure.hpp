// The six-face procedure of `magcald calibrate` as a state machine, free of terminal and
// bus: the front end feeds it readings and keys and draws what it reports. Steps are
// (face, position): two positions a face (0 and 180 degrees) for `seed`, one whole turn a
// face for `six-face`. It takes a position only when the brick is still, and catches what
// it can see: movement while measuring, a position not turned, the same face twice,
// saturated readings, a brick that tipped while turning.
#pragma once

#include "magcald/core/fit.hpp"
#include "magcald/core/samples.hpp"
#include "magcald/core/stillness.hpp"
#include "magcald/core/turn_coverage.hpp"

#include <Eigen/Core>

#include <array>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace magcald::cli {

// One reading as a sample source delivers it.
struct RawReading {
    Eigen::Vector3d counts = Eigen::Vector3d::Zero();  // X Y Z
    bool saturated = false;                            // an axis read -4096
};

enum class Key { Take, Redo, Back, Quit };  // Enter, r, b, q

struct ProcedureOptions {
    CalibrationMethod method = CalibrationMethod::SixFace;
    int samples_per_position = 100;          // readings averaged at a seed position; at least
                                             // this many in a whole turn too
    StillnessOptions stillness{};
    double gain_lsb_per_gauss = kDefaultGainLsbPerGauss;
    double same_face_distance_ut = 10.0;     // face centres closer than this: the same face
    double min_turn_change_ut = 10.0;        // seed: 180 degrees moves the reading by 2H
    double coverage_target = 0.95;           // whole turn done at this fraction of 360
    double max_turn_tilt_ut = 3.0;           // reading along the face axis may wander this much
    double drift_factor = 3.0;               // window mean may move this many noise sigmas
};

// The order the faces are asked for: start the way the brick normally sits.
inline constexpr std::array<Face, 6> kProcedureFaces{Face::PlusZ, Face::MinusZ, Face::PlusX,
                                                     Face::MinusX, Face::PlusY, Face::MinusY};

struct Step {
    Face face;
    int position;  // 0 or 1 (seed: 0 / 180 degrees); always 0 for a whole turn
    bool whole_turn;
    std::optional<double> turn_deg() const;  // 0 / 180, empty for a whole turn
};

enum class Phase {
    Waiting,    // prompt shown; the user places the brick and presses Enter
    Settling,   // Enter pressed; waiting for the readings to be still
    Measuring,  // averaging a still position
    Turning,    // collecting a whole turn
    Review,     // all steps taken
    Quit,       // the user quit
};

struct Notice {
    enum class Kind { Taken, Moved, NotTurned, SameFace, Saturated, Tilted, Redo, Back, Nothing };
    Kind kind;
    std::string message;
};

class Procedure {
public:
    explicit Procedure(ProcedureOptions options);

    void press(Key key);
    void feed(const RawReading& reading);

    const ProcedureOptions& options() const { return options_; }
    const std::vector<Step>& steps() const { return steps_; }
    std::size_t step_index() const { return current_; }
    // The step being worked on (the last one during Review).
    const Step& step() const;
    Phase phase() const { return phase_; }

    // 0..1: readings averaged so far, or coverage of the turn against its target.
    double progress() const;
    double coverage() const { return coverage_.fraction(); }
    // Live view for the screen.
    const std::optional<RawReading>& latest() const { return latest_; }
    bool live_still() const { return live_.still(); }
    double live_spread_ratio() const { return live_.full() ? live_.ratio() : 0.0; }

    // Notices since the last call, oldest first.
    std::vector<Notice> take_notices();

    // Every accepted sample, step by step (face and turn set), ready for the fit.
    Samples samples() const;

private:
    struct TakenStep {
        Samples samples;
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        std::optional<Eigen::Vector3d> face_centre;  // set on a face's last step
    };

    double counts_from_ut(double ut) const { return ut * options_.gain_lsb_per_gauss / 100.0; }
    void start_step();
    void begin_measuring();
    void feed_measuring(const RawReading& reading);
    void feed_turning(const RawReading& reading);
    void finish_step(Samples samples, const Eigen::Vector3d& mean,
                     const std::optional<Eigen::Vector3d>& face_centre);
    void reject(Notice::Kind kind, std::string message);
    std::optional<Face> earlier_face_near(const Eigen::Vector3d& centre) const;
    void redo();
    void back();
    void go_to(std::size_t step);
    std::size_t first_step_of_face(std::size_t step_index) const;
    void notify(Notice::Kind kind, std::string message);

    ProcedureOptions options_;
    std::vector<Step> steps_;
    std::vector<TakenStep> taken_;  // one per step before current_
    std::size_t current_ = 0;
    Phase phase_ = Phase::Waiting;

    StillnessMonitor live_;
    std::optional<RawReading> latest_;
    Samples measuring_;
    Eigen::Vector3d measuring_start_mean_ = Eigen::Vector3d::Zero();
    TurnCoverage coverage_{2};
    std::deque<Notice> notices_;
};

}  // namespace magcald::cli
