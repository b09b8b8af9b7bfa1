// The procedure of `magcald calibrate` as a state machine, free of terminal and bus: the
// front end feeds it readings and keys and draws what it reports. Steps are (face, position):
// two positions a face (0 and 180 degrees) for `seed`, one whole turn a face for `six-face`;
// `ellipsoid` is one free-rotation step (the sensor turned in every direction), `hybrid` and
// `auto` that step and then the six whole turns. It takes a position only when the brick is
// still, and catches what it can see: movement while measuring, a position not turned, the
// same face twice, saturated readings, a brick that tipped while turning. The free-rotation
// step fits the ellipsoid as the readings come and ends by itself once they cover the
// direction sphere and the fit is good enough. With a gyroscope read directly, a first step
// measures its bias: the board held still, the gyroscope's frames averaged.
#pragma once

#include "magcald/core/accel_calibration.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_gravity.hpp"
#include "magcald/core/samples.hpp"
#include "magcald/core/sphere_coverage.hpp"
#include "magcald/core/stillness.hpp"
#include "magcald/core/turn_coverage.hpp"

#include <Eigen/Core>

#include <array>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace magcald::cli {

// One frame of the gyroscope's FIFO: its rate (deg/s, right hand, the inertial chip's own raw
// axes: chip::ImuFrame::gyro_dps, NaN on an axis at its rail) and the chip temperature (C).
struct GyroFrame {
    Eigen::Vector3d rate_dps = Eigen::Vector3d::Zero();
    double temperature_c = 0.0;
};

// One reading as a sample source delivers it.
struct RawReading {
    Eigen::Vector3d counts = Eigen::Vector3d::Zero();  // X Y Z
    bool saturated = false;                            // an axis read -4096
    // The accelerometer's reading taken with it (raw g), when there is one. It goes into the
    // reading's sample (a non-finite one is dropped); a face's readings average into the
    // accelerometer's six-position calibration (accel_poses()).
    std::optional<Eigen::Vector3d> accel_g;
    // The gyroscope's frames collected since the reading before (a chip with a gyroscope, read
    // directly), oldest first, gyro_period_s apart: the gyroscope step averages them.
    std::vector<GyroFrame> gyro{};
    double gyro_period_s = 0.0;
};

enum class Key { Take, Redo, Back, Quit, Finish, Skip };  // Enter, r, b, q, f, s

// The gyroscope's bias as the gyroscope step measured it: the mean of its frames while the
// board was held still (deg/s, the chip's raw axes), their spread about it (RMS per axis) and
// the mean chip temperature (C).
struct GyroBiasMeasurement {
    Eigen::Vector3d bias_dps = Eigen::Vector3d::Zero();
    Eigen::Vector3d spread_dps = Eigen::Vector3d::Zero();
    double temperature_c = 0.0;
    std::size_t frames = 0;
    double seconds = 0.0;  // frames times their period
};

// The mean, spread and temperature of `frames` (at least one, all finite).
GyroBiasMeasurement measure_gyro_bias(const std::vector<GyroFrame>& frames, double period_s);

struct ProcedureOptions {
    // The method the readings are for; empty: `auto` (the hybrid's steps, and f may end the
    // run after the free rotation, for a user without a brick).
    std::optional<CalibrationMethod> method = CalibrationMethod::SixFace;
    int samples_per_position = 100;          // readings averaged at a seed position; at least
                                             // this many in a whole turn too
    // Readings averaged at a gravity pose: the accelerometer's noise averages down with them
    // (bench/tilt_benchmark.cpp: 300, as many as a hybrid's whole turn, match its accuracy).
    int readings_per_pose = 300;
    int gravity_poses = 12;                  // kRecommendedGravityPoses
    // The window, its spread and the drift its mean may show (stillness.hpp); the drift span
    // is always a measurement's length (samples_per_position).
    StillnessOptions stillness{};
    double gain_lsb_per_gauss = kDefaultGainLsbPerGauss;
    double same_face_distance_ut = 10.0;     // face centres closer than this: the same face
    double min_turn_change_ut = 10.0;        // seed: 180 degrees moves the reading by 2H
    // Seed: the two positions' midpoint this far across the face axis from the centre the
    // other faces' pairs show is a turn short of half (what skew and soft iron leave moves it
    // by a uT or so; 150 degrees at 20 uT of horizontal field, by 5). Twice or three times this
    // while one or both coordinates' skew is not yet known from a pair.
    double max_half_turn_centre_off_ut = 4.0;
    double coverage_target = 0.95;           // whole turn done at this fraction of 360
    double max_turn_tilt_ut = 3.0;           // reading along the face axis may wander this much
    // When it wanders further while another axis has not yet, that axis may be the one up (the
    // wrong face): up to this many readings are watched for the turn about it (60 degrees)
    // before the turn is called tipped. 5 s at 75 Hz: a turn of a minute still shows it.
    int wrong_face_readings = 375;
    // Enter pressed for a whole turn, and nothing turns: said after this many readings (3 s at
    // the 75 Hz calibrate reads a chip at directly).
    int not_turning_readings = 225;
    // The free rotation ends by itself once it has this many readings, the ellipsoid fit does
    // not refuse them, they cover this share of the direction sphere (sphere_coverage.hpp) and
    // the fit's own expected heading error is at most this.
    int free_min_readings = 300;
    double free_coverage_target = 0.85;
    double free_max_heading_error_deg = 0.3;
    // The ellipsoid is refitted after this share of new readings (at least 25): often enough
    // for a live view, seldom enough that the fits cost little.
    double free_refit_fraction = 0.1;
    // For the free rotation's trial fits (gain_lsb_per_gauss above is the one used).
    std::optional<double> expected_field_ut;
    std::optional<double> expected_inclination_deg;
    // With a gyroscope (its frames in RawReading::gyro): a first step, the board held still
    // while the gyroscope's frames are averaged for gyro_still_s (Fusion takes 3 s of rest for
    // its bias, fusion.md section 2), the mean its bias. A spread (RMS per axis about the mean)
    // beyond gyro_max_spread_dps is movement: an MPU6050 at rest spreads 0.04 deg/s at its
    // 42 Hz low-pass (0.005 deg/s/sqrt(Hz), fusion.md section 1), a hand holding it several.
    bool gyro_bias_step = false;
    double gyro_still_s = 3.0;
    double gyro_max_spread_dps = 0.3;
};

// "+y and -y": the faces as a message names them.
std::string faces_in_words(const std::vector<Face>& faces);

// The order the faces are asked for: start the way the brick normally sits.
inline constexpr std::array<Face, 6> kProcedureFaces{Face::PlusZ, Face::MinusZ, Face::PlusX,
                                                     Face::MinusX, Face::PlusY, Face::MinusY};

struct Step {
    Face face;     // for the free rotation: unused (+z)
    int position;  // 0 or 1 (seed: 0 / 180 degrees); always 0 for a whole turn
    bool whole_turn;
    bool free_rotation;  // turned in every direction, no face down
    // The gravity method's still pose (1, 2, ...): the body held still with any side up, its
    // readings averaged like a seed position; 0 for every other step. `face` is then only the
    // side the prompt suggests (the first six poses), the readings name none.
    int pose;
    // The gyroscope's step: the board held still (any side up) while its bias is measured; its
    // magnetometer readings go into no fit.
    bool gyro_still = false;
    std::optional<double> turn_deg() const;  // 0 / 180, empty for a whole turn
    // A step on a face of the brick (a seed position or a whole turn).
    bool on_a_face() const { return !free_rotation && pose == 0 && !gyro_still; }
};

enum class Phase {
    Waiting,    // prompt shown; the user places the brick and presses Enter
    Settling,   // Enter pressed; waiting for the readings to be still
    Measuring,  // averaging a still position
    Turning,    // collecting a whole turn
    Rotating,   // collecting the free rotation
    Review,     // all steps taken
    Quit,       // the user quit
};

struct Notice {
    // ShortTurn: a seed face's second position taken, but it looks less than half a turn from the first.
    enum class Kind { Taken, Moved, NotTurned, ShortTurn, SameFace, Saturated, Tilted, WrongFace, Redo, Back, Nothing, NotYet, Finished, Skipped };
    Kind kind;
    std::string message;
};

class Procedure {
public:
    explicit Procedure(const ProcedureOptions& options);

    void press(Key key);
    // In Review: measure only the steps of `faces` again (both positions of a seed face), the
    // other steps kept, then back to Review. False (nothing changes) when not in Review or
    // when no step is of those faces. Meanwhile b is off and r restarts only the step at hand.
    bool redo_faces(const std::vector<Face>& faces);
    bool redoing_faces() const { return !redoing_.empty(); }
    void feed(const RawReading& reading);

    const ProcedureOptions& options() const { return options_; }
    const std::vector<Step>& steps() const { return steps_; }
    std::size_t step_index() const { return current_; }
    // The step being worked on (the last one during Review).
    const Step& step() const;
    Phase phase() const { return phase_; }

    // 0..1: readings averaged so far, or coverage of the turn against its target.
    double progress() const;
    double coverage() const { return turn().fraction(); }
    // The free rotation so far: its readings, the share of the direction sphere they cover and
    // which cells (seen through the latest trial ellipsoid whose shape the readings pin; none
    // before there is one), the readings rejected (the fit's outliers and saturated ones), and
    // the latest trial fit or why it refused.
    std::size_t free_readings() const { return free_.size(); }
    double free_coverage() const;
    const std::array<bool, kSphereCellCount>& free_cells() const { return free_cells_; }
    int free_rejected() const;
    const std::optional<Calibration>& free_fit() const { return free_fit_; }
    const std::string& free_refusal() const { return free_refusal_; }
    // Whether the map holds directions yet (an ellipsoid the readings pin), and the readings'
    // spread (uT, RMS about their mean) at the latest trial fit.
    bool free_map_ready() const { return free_shape_.has_value(); }
    double free_spread_ut() const { return free_spread_ut_; }
    double free_spread_needed_ut() const;  // below it, the readings have hardly moved
    // Once the map holds directions: the largest empty part of it (the field's direction in the
    // body that no reading has shown yet), and the field's inclination the turn's words need
    // (degrees, positive down: free_dip_deg is the place's, or seen, or a guess: dip_seen).
    const std::optional<EmptyRegion>& free_next_turn() const { return free_next_; }
    double free_dip_deg() const { return free_dip_deg_; }
    // Whether Finish (f) ends the run here: auto, after the free rotation.
    bool can_finish() const;
    // Live view for the screen.
    const std::optional<RawReading>& latest() const { return latest_; }
    bool live_still() const { return live_.still(); }
    double live_spread_ratio() const { return live_.full() ? live_.ratio() : 0.0; }

    // Notices since the last call, oldest first.
    std::vector<Notice> take_notices();

    // Every accepted sample, step by step (face and turn set, and the accelerometer's reading
    // where the reading had one), ready for the fit.
    Samples samples() const;
    // The accelerometer's mean reading on each face taken, with the body axis that was up:
    // the six-position calibration's data (empty without an accelerometer). accel_poses_of
    // the samples, so `magcald fit` finds the same in a --record file.
    std::vector<AccelPose> accel_poses() const;
    // The gravity directions the poses taken so far have shown (the accelerometer's means).
    GravityCoverage gravity_coverage_so_far() const;
    // The gyroscope's bias the gyroscope step measured; nullopt before it, when it was skipped
    // (s) or when there is no such step.
    std::optional<GyroBiasMeasurement> gyro_bias() const;

private:
    struct TakenStep {
        Samples samples{};
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        std::optional<Eigen::Vector3d> face_centre{};  // set on a face's last step
        std::optional<Eigen::Vector3d> accel_mean{};   // a gravity pose's accelerometer mean (raw g)
        std::optional<GyroBiasMeasurement> gyro{};     // the gyroscope step's
    };

    double counts_from_ut(double ut) const { return ut * options_.gain_lsb_per_gauss / 100.0; }
    // The turn as the step asks for it: seen about the face's own axis.
    const TurnCoverage& turn() const { return as_if_up_[static_cast<std::size_t>(face_axis(step().face))]; }
    // Whether a view's axis has wandered off the level (by more than max_turn_tilt_ut).
    bool wandered(const TurnCoverage& view) const {
        return view.normal_excursion() > counts_from_ut(options_.max_turn_tilt_ut);
    }
    void start_step();
    void begin_measuring();
    void feed_measuring(const RawReading& reading);
    Sample sample_of(const RawReading& reading) const;
    struct ExpectedCentre {
        Eigen::Vector3d centre;
        int unknown_crosstalk = 0;
    };
    std::optional<ExpectedCentre> expected_centre(Face face) const;
    std::string half_turn_warning(const Eigen::Vector3d& centre) const;
    Sample with_time_and_gyro(Sample sample, const RawReading& reading) const;
    int readings_to_measure() const;
    const char* held() const;
    std::vector<Eigen::Vector3d> pose_means() const;  // the accelerometer's mean of each pose taken
    void finish_pose(Samples samples, const Eigen::Vector3d& mean);
    void feed_gyro_still(const RawReading& reading);
    void skip_gyro_step();
    void take_step(TakenStep taken, Notice::Kind kind, std::string message);
    std::optional<std::size_t> free_rotation_step() const;
    void feed_turning(const RawReading& reading);
    void say_what_is_left();
    void feed_rotating(const RawReading& reading);
    void refit_free();
    FitOptions free_fit_options() const;
    double free_field_guess_ut() const;
    double dip_seen(const EllipsoidShape& shape) const;
    void choose_next_turn();
    void map_free_reading(const Sample& sample);
    bool mark_cell(const Eigen::Vector3d& direction);  // true: a cell newly covered
    bool free_good_enough() const;
    void finish_free(bool asked);
    void finish_step(Samples samples, const Eigen::Vector3d& mean,
                     const std::optional<Eigen::Vector3d>& face_centre,
                     const std::optional<Eigen::Vector3d>& accel_mean = std::nullopt);
    void reject(Notice::Kind kind, std::string message);
    void check_face_axis();
    void reject_wrong_face(int up_axis);
    std::optional<std::size_t> earlier_face_near(const Eigen::Vector3d& centre) const;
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
    double gyro_clock_s_ = 0.0;  // the gyroscope's frames fed so far, in seconds: a recording's t
    Samples measuring_;
    std::vector<GyroFrame> gyro_frames_;  // the gyroscope step's frames so far
    double gyro_period_s_ = 0.0;
    Eigen::Vector3d measuring_start_mean_ = Eigen::Vector3d::Zero();
    // The turn seen as if each body axis were the one up: the face's own is the step's turn
    // (turn()); an other axis that stays level while the two others circle is the face really up.
    std::array<TurnCoverage, 3> as_if_up_{TurnCoverage{0}, TurnCoverage{1}, TurnCoverage{2}};
    std::optional<std::size_t> off_face_since_;  // readings when the face axis first wandered
    // After "reads the same as face X": the first step of face X, which b goes back to redo (it,
    // not this face, may be the one measured with the wrong face up).
    std::optional<std::size_t> suspect_face_step_;
    // The free rotation's state (see free_*() above).
    Samples free_;
    int free_saturated_ = 0;
    bool told_not_turning_ = false;  // this turn was already told that nothing turns
    std::size_t free_fitted_at_ = 0;  // readings when the latest trial fit ran
    std::optional<Calibration> free_fit_;
    std::string free_refusal_;
    // The latest trial fit's ellipsoid, once the readings pin its shape: the map's directions.
    std::optional<EllipsoidShape> free_shape_;
    double free_spread_ut_ = 0.0;  // the readings' RMS distance from their mean at the latest trial fit
    double free_dip_deg_ = 0.0;    // dip_seen at the latest trial fit with a pinned shape
    // The turn named (choose_next_turn): now, as named since free_named_at_ readings with
    // free_named_covered_ cells covered, and the directions passed over since a cell was last filled.
    std::optional<EmptyRegion> free_next_;
    std::optional<Eigen::Vector3d> free_named_;
    std::size_t free_named_at_ = 0;
    int free_named_covered_ = 0;
    std::vector<Eigen::Vector3d> free_passed_over_;
    std::array<bool, kSphereCellCount> free_cells_{};
    std::deque<Notice> notices_;
    std::vector<std::size_t> redoing_;  // redo_faces: the chosen steps still to take, in order
};

}  // namespace magcald::cli
