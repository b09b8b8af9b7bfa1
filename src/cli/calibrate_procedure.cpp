#include "magcald/cli/calibrate_procedure.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit_ellipsoid.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace magcald::cli {

std::optional<double> Step::turn_deg() const {
    if (whole_turn) return std::nullopt;
    return position == 0 ? 0.0 : 180.0;
}

namespace {

// The free rotation's map waits until the readings spread beyond this share of the field and
// this many times the noise (Procedure::free_spread_needed_ut).
constexpr double kWeakestEarthFieldUt = 22.0;
constexpr double kMinFreeSpreadFieldShare = 0.25;
constexpr double kMinFreeSpreadNoises = 20.0;
// Half a second at calibrate's 75 Hz: the start of the free rotation, the sensor still level.
constexpr std::size_t kLevelStartReadings = 37;
// A named turn that has filled no cell in 10 s (at 75 Hz) gives way to the next.
constexpr std::size_t kStaleTurnReadings = 750;

// RMS distance of the points from their mean.
double rms_spread(const std::vector<Eigen::Vector3d>& points) {
    if (points.empty()) return 0.0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    double sum_sq = 0.0;
    for (const auto& p : points) sum_sq += (p - mean).squaredNorm();
    return std::sqrt(sum_sq / static_cast<double>(points.size()));
}

// A level axis is taken for the one up once the other two have circled 60 degrees about it:
// no tip is that large, and two axes that circle rule out any other axis being up.
constexpr double kWrongFaceTurnFraction = 1.0 / 6.0;

// The live indicator and the measurement judge stillness alike: the window's spread, and its
// mean's drift over a measurement's length against the limit the measurement applies (a slow
// turn that keeps each window tight would otherwise show "still" and then be thrown away).
StillnessOptions live_stillness(const ProcedureOptions& options) {
    StillnessOptions live = options.stillness;
    live.drift_span = static_cast<std::size_t>(std::max(options.samples_per_position, 1));
    return live;
}

// The accelerometer's reading for the reading's sample: a non-finite one is no reading (and
// could not be written to the --record file).
std::optional<Eigen::Vector3d> usable_accel(const RawReading& reading) {
    if (reading.accel_g && reading.accel_g->allFinite()) return reading.accel_g;
    return std::nullopt;
}

}  // namespace

GyroBiasMeasurement measure_gyro_bias(const std::vector<GyroFrame>& frames, double period_s) {
    if (frames.empty()) throw Error("measure_gyro_bias: no gyroscope frames");
    const auto n = static_cast<double>(frames.size());
    GyroBiasMeasurement m;
    for (const GyroFrame& f : frames) {
        m.bias_dps += f.rate_dps;
        m.temperature_c += f.temperature_c;
    }
    m.bias_dps /= n;
    m.temperature_c /= n;
    Eigen::Vector3d square_sum = Eigen::Vector3d::Zero();
    for (const GyroFrame& f : frames) square_sum += (f.rate_dps - m.bias_dps).cwiseAbs2();
    m.spread_dps = (square_sum / n).cwiseSqrt();
    m.frames = frames.size();
    m.seconds = n * period_s;
    return m;
}

Procedure::Procedure(const ProcedureOptions& options) : options_(options), live_(live_stillness(options)) {
    // First, before the board is turned about: the gyroscope's bias at rest.
    if (options_.gyro_bias_step) steps_.push_back({Face::PlusZ, 0, false, false, 0, /*gyro_still=*/true});
    const bool faces_only = options_.method == CalibrationMethod::Seed || options_.method == CalibrationMethod::SixFace;
    if (!faces_only) steps_.push_back({Face::PlusZ, 0, false, true, 0});
    if (options_.method == CalibrationMethod::Gravity) {
        // The six sides suggested first (they pin offset and scale), then any direction between.
        for (int pose = 1; pose <= options_.gravity_poses; ++pose)
            steps_.push_back({kProcedureFaces[static_cast<std::size_t>(std::min(pose, 6) - 1)], 0, false, false, pose});
    } else if (options_.method != CalibrationMethod::Ellipsoid) {
        // Whole turns but for the paper's method: they are what six-face and hybrid do best with.
        const bool whole_turn = options_.method != CalibrationMethod::Seed;
        for (Face face : kProcedureFaces) {
            steps_.push_back({face, 0, whole_turn, false, 0});
            if (!whole_turn) steps_.push_back({face, 1, false, false, 0});
        }
    }
    start_step();
}

std::optional<std::size_t> Procedure::free_rotation_step() const {
    for (std::size_t i = 0; i < steps_.size(); ++i)
        if (steps_[i].free_rotation) return i;
    return std::nullopt;
}

const Step& Procedure::step() const { return steps_[std::min(current_, steps_.size() - 1)]; }

void Procedure::notify(Notice::Kind kind, std::string message) {
    notices_.push_back({kind, std::move(message)});
}

std::vector<Notice> Procedure::take_notices() {
    std::vector<Notice> out(notices_.begin(), notices_.end());
    notices_.clear();
    return out;
}

void Procedure::start_step() {
    measuring_.clear();
    gyro_frames_.clear();
    told_not_turning_ = false;
    const TurnCoverageOptions turn{36, counts_from_ut(4.0)};
    for (int axis = 0; axis < 3; ++axis) as_if_up_[static_cast<std::size_t>(axis)] = TurnCoverage(axis, turn);
    off_face_since_.reset();
    phase_ = current_ >= steps_.size() ? Phase::Review : Phase::Waiting;
    if (phase_ == Phase::Waiting && step().free_rotation) {
        free_.clear();
        free_saturated_ = 0;
        free_fitted_at_ = 0;
        free_fit_.reset();
        free_refusal_.clear();
        free_shape_.reset();
        free_next_.reset();
        free_named_.reset();
        free_passed_over_.clear();
        free_named_covered_ = 0;
        free_named_at_ = 0;
        free_dip_deg_ = 0.0;
        free_spread_ut_ = 0.0;
        free_cells_.fill(false);
    }
}

void Procedure::press(Key key) {
    if (phase_ == Phase::Quit) return;
    switch (key) {
        case Key::Quit:
            phase_ = Phase::Quit;
            return;
        case Key::Redo:
            redo();
            return;
        case Key::Back:
            back();
            return;
        case Key::Skip:
            if (!step().gyro_still || phase_ == Phase::Review) {
                notify(Notice::Kind::Nothing, "s skips only the gyroscope's step.");
                return;
            }
            skip_gyro_step();
            return;
        case Key::Finish:
            if (!can_finish()) {
                notify(Notice::Kind::Nothing, options_.method ? "f finishes early only with --method auto."
                                                              : "f finishes once the free rotation is done.");
                return;
            }
            phase_ = Phase::Review;
            notify(Notice::Kind::Finished,
                   current_ == *free_rotation_step() + 1 ? "Finished after the free rotation, without the faces: auto fits what that "
                                   "supports (the ellipsoid, which cannot see how the sensor sits in the body)."
                                 : "Finished with the steps taken so far: auto fits what they support.");
            return;
        case Key::Take:
            if (phase_ == Phase::Rotating) return finish_free(true);  // Enter ends the free rotation early
            if (phase_ != Phase::Waiting) return say_what_is_left();  // Enter again changes nothing
            if (step().free_rotation) {
                phase_ = Phase::Rotating;
            } else if (step().whole_turn) {
                phase_ = Phase::Turning;
            } else if (live_.still()) {
                begin_measuring();
            } else {
                phase_ = Phase::Settling;
            }
            return;
    }
}

void Procedure::feed(const RawReading& reading) {
    latest_ = reading;
    // The gyroscope's own clock (its FIFO's frames since the start): the recording's time.
    gyro_clock_s_ += static_cast<double>(reading.gyro.size()) * reading.gyro_period_s;
    if (!reading.saturated) live_.add(reading.counts);
    switch (phase_) {
        case Phase::Settling:
            if (reading.saturated) {
                reject(Notice::Kind::Saturated, "");
            } else if (live_.still()) {
                begin_measuring();
            }
            return;
        case Phase::Measuring:
            feed_measuring(reading);
            return;
        case Phase::Turning:
            feed_turning(reading);
            return;
        case Phase::Rotating:
            feed_rotating(reading);
            return;
        default:
            return;
    }
}

void Procedure::begin_measuring() {
    phase_ = Phase::Measuring;
    measuring_.clear();
    gyro_frames_.clear();
    measuring_start_mean_ = live_.spread().mean;
}

void Procedure::reject(Notice::Kind kind, std::string message) {
    if (kind == Notice::Kind::Saturated) {
        message = fmt::format(
            "A reading saturated (-4096): the field here is too strong for the sensor. Move the {} "
            "away from magnets, motors and steel, then press Enter to measure {} again.",
            held(),
            step().gyro_still ? std::string("the gyroscope's bias")
            : step().pose     ? fmt::format("pose {}", step().pose)
                              : std::string(face_name(step().face)));
    }
    notify(kind, std::move(message));
    start_step();
}

void Procedure::feed_measuring(const RawReading& reading) {
    if (reading.saturated) return reject(Notice::Kind::Saturated, "");
    // The limits the live indicator applied before the measurement began, now to the
    // measurement's own readings (the history before it no longer counts).
    const double drift = (live_.spread().mean - measuring_start_mean_).norm();
    if (live_.ratio() > 1.0 || drift > live_.allowed_drift()) {
        return reject(Notice::Kind::Moved,
                      fmt::format("The {} moved while it was being measured; that position is thrown away. "
                                  "Hold it still and press Enter to measure it again.",
                                  held()));
    }
    if (step().gyro_still) return feed_gyro_still(reading);
    measuring_.push_back(sample_of(reading));
    if (static_cast<int>(measuring_.size()) < readings_to_measure()) return;

    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& s : measuring_) mean += s.raw;
    mean /= static_cast<double>(measuring_.size());
    if (step().pose) return finish_pose(std::move(measuring_), mean);

    std::optional<Eigen::Vector3d> face_centre;
    if (step().position == 1) {
        const Eigen::Vector3d first = taken_[current_ - 1].mean;  // this face's position 0, just taken
        if ((mean - first).norm() < counts_from_ut(options_.min_turn_change_ut)) {
            return reject(Notice::Kind::NotTurned,
                          fmt::format("This reading is almost the same as the first position of face {}: "
                                      "the brick was not turned. Turn it 180 degrees about the vertical "
                                      "(keep {} up) and press Enter.",
                                      face_name(step().face), face_name(step().face)));
        }
        face_centre = (mean + first) / 2.0;
        const std::string warning = half_turn_warning(*face_centre);
        const std::size_t step_taken = current_;
        finish_step(std::move(measuring_), mean, face_centre);
        const bool taken = taken_.size() > step_taken && taken_[step_taken].face_centre == face_centre;
        if (!warning.empty() && taken) notify(Notice::Kind::ShortTurn, warning);
        return;
    }
    finish_step(std::move(measuring_), mean, face_centre);
}

// Where a face's circle centre should sit across its axis, from the opposite pairs taken so
// far: each pair's mean is the sensor's offset (the field along the face axis flips sign
// between the two, so what the sensor's skew and soft iron add to one centre the other takes
// away), and its half difference V A e_j is column j of the sensor's distortion A, whose
// element along this face's axis stands for the one this face sees (A is nearly symmetric:
// soft iron is, skew adds a degree or two); unknown_crosstalk counts the coordinates across
// the axis no pair covers yet. Empty before a whole pair.
std::optional<Procedure::ExpectedCentre> Procedure::expected_centre(Face face) const {
    std::array<std::optional<Eigen::Vector3d>, 6> centres;  // kAllFaces order
    for (std::size_t i = 0; i < taken_.size(); ++i) {
        if (!taken_[i].face_centre || steps_[i].free_rotation) continue;
        const auto f = static_cast<std::size_t>(std::find(kAllFaces.begin(), kAllFaces.end(), steps_[i].face) -
                                                kAllFaces.begin());
        centres[f] = taken_[i].face_centre;
    }
    const int axis = face_axis(face);
    Eigen::Vector3d offset_sum = Eigen::Vector3d::Zero(), crosstalk = Eigen::Vector3d::Zero();
    int pairs = 0, unknown_crosstalk = 2;
    for (int j = 0; j < 3; ++j) {
        const auto& plus = centres[static_cast<std::size_t>(2 * j)];
        const auto& minus = centres[static_cast<std::size_t>(2 * j + 1)];
        if (!plus || !minus) continue;
        offset_sum += (*plus + *minus) / 2.0;
        if (j != axis) {
            crosstalk[j] = face_sign(face) * ((*plus - *minus) / 2.0)[axis];
            --unknown_crosstalk;
        }
        ++pairs;
    }
    if (pairs == 0) return std::nullopt;
    return ExpectedCentre{offset_sum / pairs + crosstalk, unknown_crosstalk};
}

// A seed face's two positions less than half a turn apart put their midpoint off the circle's
// centre, across the face axis: by H sin(d/2) for a turn d short of 180 degrees (5 uT at 150
// degrees and 20 uT of horizontal field).
std::string Procedure::half_turn_warning(const Eigen::Vector3d& centre) const {
    const std::optional<ExpectedCentre> expected = expected_centre(step().face);
    if (!expected) return {};
    Eigen::Vector3d off = centre - expected->centre;
    off[face_axis(step().face)] = 0.0;  // along the axis the centre sits at the vertical field
    const double off_ut = off.norm() * 100.0 / options_.gain_lsb_per_gauss;
    // A coordinate whose skew no pair shows yet may be off by that skew: a wider allowance.
    const double allowed_ut = options_.max_half_turn_centre_off_ut * (1 + expected->unknown_crosstalk);
    if (off_ut <= allowed_ut) return {};
    return fmt::format("The two positions of face {} look less than half a turn apart: their midpoint is {:.1f} uT "
                       "off the centre the other faces show (at most {:.1f} expected). Press r to take the second "
                       "position again (turn exactly 180 degrees), or go on.",
                       face_name(step().face), off_ut, allowed_ut);
}

// The step's sample of a reading: its face and turn, or its pose (the turn's and the free
// rotation's readings are whole turns: with_time_and_gyro alone).
Sample Procedure::sample_of(const RawReading& reading) const {
    Sample sample{reading.counts, std::nullopt, std::nullopt, usable_accel(reading)};
    if (step().pose) {
        sample.pose = step().pose;
    } else {
        sample.face = step().face;
        sample.turn_deg = step().turn_deg();
    }
    return with_time_and_gyro(std::move(sample), reading);
}

// With a gyroscope, a sample carries the recording's time and the mean rate of the frames since
// the reading before (its integral over the interval is the turn: `apply` replays it). A reading
// that found no new frame (read again before the FIFO's next one, as on a loaded machine) keeps
// the time, unchanged on the gyroscope's clock, and has no rate of its own.
Sample Procedure::with_time_and_gyro(Sample sample, const RawReading& reading) const {
    if (!(reading.gyro_period_s > 0.0)) return sample;  // no gyroscope
    sample.time_s = gyro_clock_s_;
    if (reading.gyro.empty()) return sample;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const GyroFrame& frame : reading.gyro) sum += frame.rate_dps;
    const Eigen::Vector3d mean = sum / static_cast<double>(reading.gyro.size());
    if (sample.accel_g && mean.allFinite()) sample.gyro_dps = mean;
    return sample;
}

// What the user holds still: a brick on its faces, the body itself in a gravity pose, the board
// (on or off the brick) for the gyroscope.
const char* Procedure::held() const {
    if (step().gyro_still) return "board";
    return step().pose ? "body" : "brick";
}

// The gyroscope step: its frames gathered while the magnetometer shows the board still, for
// gyro_still_s; then their spread says whether it really was (the gyroscope sees a slow turn
// or a hand's tremor the magnetometer's window may not).
void Procedure::feed_gyro_still(const RawReading& reading) {
    measuring_.push_back(sample_of(reading));  // counted for the progress only: no fit takes them
    for (const GyroFrame& frame : reading.gyro) {
        if (!frame.rate_dps.allFinite())
            return reject(Notice::Kind::Moved, "The board turned faster than the gyroscope's range while its bias was "
                                               "being measured; hold it still and press Enter to measure it again.");
        gyro_frames_.push_back(frame);
    }
    if (reading.gyro_period_s > 0.0) gyro_period_s_ = reading.gyro_period_s;
    if (gyro_frames_.empty() || static_cast<double>(gyro_frames_.size()) * gyro_period_s_ < options_.gyro_still_s)
        return;
    const GyroBiasMeasurement m = measure_gyro_bias(gyro_frames_, gyro_period_s_);
    if (m.spread_dps.maxCoeff() > options_.gyro_max_spread_dps)
        return reject(Notice::Kind::Moved,
                      fmt::format("The board moved while the gyroscope's bias was being measured: its rate spread "
                                  "{:.2f} {:.2f} {:.2f} deg/s (x y z, RMS about the mean), at most {:.2f} deg/s at rest. "
                                  "Put it down where nothing shakes it, hands off, and press Enter to measure it "
                                  "again (s skips it).",
                                  m.spread_dps.x(), m.spread_dps.y(), m.spread_dps.z(), options_.gyro_max_spread_dps));
    gyro_frames_.clear();
    take_step({.gyro = m}, Notice::Kind::Taken,
              fmt::format("Gyroscope measured at rest: bias {:.3f} {:.3f} {:.3f} deg/s at {:.1f} C.", m.bias_dps.x(),
                          m.bias_dps.y(), m.bias_dps.z(), m.temperature_c));
}

// s on the gyroscope step: on without its bias (the daemon then learns it at rest itself).
void Procedure::skip_gyro_step() {
    take_step({}, Notice::Kind::Skipped,
              "The gyroscope's bias is skipped: the calibration will not hold one, and the daemon learns it while "
              "the body rests.");
}

std::optional<GyroBiasMeasurement> Procedure::gyro_bias() const {
    for (std::size_t i = 0; i < taken_.size(); ++i)
        if (steps_[i].gyro_still) return taken_[i].gyro;
    return std::nullopt;
}

int Procedure::readings_to_measure() const {
    return step().pose ? options_.readings_per_pose : options_.samples_per_position;
}

std::vector<Eigen::Vector3d> Procedure::pose_means() const {
    std::vector<Eigen::Vector3d> means;
    for (const auto& taken : taken_)
        if (taken.accel_mean) means.push_back(*taken.accel_mean);
    return means;
}

GravityCoverage Procedure::gravity_coverage_so_far() const { return gravity_coverage(pose_means()); }

// A pose is kept when the accelerometer read through it and its gravity points somewhere the
// earlier poses' did not (kMinPoseSeparationDeg).
void Procedure::finish_pose(Samples samples, const Eigen::Vector3d& mean) {
    Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero();
    for (const Sample& s : samples) {
        if (!s.accel_g)
            return reject(Notice::Kind::Nothing,
                          "The accelerometer gave no reading during this pose: the gravity method needs it in "
                          "every pose. Press Enter to measure the pose again.");
        accel_sum += *s.accel_g;
    }
    const Eigen::Vector3d accel_mean = accel_sum / static_cast<double>(samples.size());
    for (std::size_t i = 0; i < taken_.size(); ++i) {
        if (!taken_[i].accel_mean) continue;
        const double apart = std::acos(std::clamp(accel_mean.normalized().dot(taken_[i].accel_mean->normalized()), -1.0, 1.0)) *
                             180.0 / std::numbers::pi;
        if (apart < kMinPoseSeparationDeg)
            return reject(Notice::Kind::SameFace,
                          fmt::format("This pose points gravity only {:.0f} degrees from pose {}'s; it adds little. "
                                      "Put the body down on another side, edge or corner and press Enter.",
                                      apart, steps_[i].pose));
    }
    finish_step(std::move(samples), mean, std::nullopt, accel_mean);
}

// Enter while a step is under way: what it is waiting for, and how much is left.
void Procedure::say_what_is_left() {
    const std::string face = std::string(face_name(step().face));
    switch (phase_) {
        case Phase::Settling:
            return notify(Notice::Kind::Nothing,
                          fmt::format("Waiting for the {} to rest: it is measured by itself once it is still, no need "
                                      "to press Enter again.",
                                      held()));
        case Phase::Measuring:
            if (step().gyro_still)
                return notify(Notice::Kind::Nothing,
                              fmt::format("Measuring the gyroscope: {:.1f} of {:.1f} s; hold the board still.",
                                          static_cast<double>(gyro_frames_.size()) * gyro_period_s_,
                                          options_.gyro_still_s));
            if (step().pose)
                return notify(Notice::Kind::Nothing, fmt::format("Measuring: {} of {} readings taken; hold the body "
                                                                 "still in pose {}.",
                                                                 measuring_.size(), readings_to_measure(), step().pose));
            return notify(Notice::Kind::Nothing,
                          fmt::format("Measuring: {} of {} readings taken; hold the brick still on face {}.",
                                      measuring_.size(), options_.samples_per_position, face));
        case Phase::Turning:
            return notify(Notice::Kind::Nothing,
                          fmt::format("The turn is {:.0f} % done: keep turning the brick about the vertical, "
                                      "face {} up, until the bar is full.",
                                      std::floor(100.0 * progress()), face));
        default:
            return;
    }
}

void Procedure::feed_turning(const RawReading& reading) {
    if (reading.saturated) return reject(Notice::Kind::Saturated, "");
    for (auto& view : as_if_up_) view.add(reading.counts);
    measuring_.push_back(with_time_and_gyro({reading.counts, step().face, std::nullopt, usable_accel(reading)}, reading));
    // Less than a tenth of the way after a few seconds, and no reading has moved: the brick is
    // not being turned (readings that move while the turn does not fill: the wrong face is up,
    // said once that is sure).
    const auto moved = [this](const TurnCoverage& view) { return wandered(view); };
    if (!told_not_turning_ && static_cast<int>(measuring_.size()) >= options_.not_turning_readings &&
        progress() < 0.1 && std::none_of(as_if_up_.begin(), as_if_up_.end(), moved)) {
        told_not_turning_ = true;
        notify(Notice::Kind::Nothing,
               fmt::format("Nothing is turning: turn the brick slowly about the vertical, face {} up, one whole "
                           "turn (the bar fills as it goes).",
                           face_name(step().face)));
    }
    if (!off_face_since_ && wandered(turn())) off_face_since_ = measuring_.size();
    if (off_face_since_) return check_face_axis();
    if (static_cast<int>(measuring_.size()) < options_.samples_per_position) return;
    if (turn().fraction() < options_.coverage_target) return;
    const auto centre = turn().centre();
    if (!centre) return;
    finish_step(std::move(measuring_), *centre, centre);
}

// The face axis wandered off the level during a turn: the brick tipped, or the wrong face is
// up. With the wrong face up, the axis really up stays level while the other two circle, so
// that is looked for: at once if no other axis is level any more (a tip), else for up to
// wrong_face_readings while the turn goes on (early in a turn a level axis proves nothing).
void Procedure::check_face_axis() {
    const int axis = face_axis(step().face);
    std::vector<int> level;  // the other axes that have stayed level so far
    for (int other = 0; other < 3; ++other) {
        if (other != axis && !wandered(as_if_up_[static_cast<std::size_t>(other)])) level.push_back(other);
    }
    // One level axis, the two others moving, and the turn seen about it: that axis is up (a
    // noisy line, where only one axis moves, can fit a circle too).
    if (level.size() == 1 &&
        as_if_up_[static_cast<std::size_t>(level.front())].fraction() >= kWrongFaceTurnFraction) {
        return reject_wrong_face(level.front());
    }
    const bool waited = measuring_.size() - *off_face_since_ >= static_cast<std::size_t>(options_.wrong_face_readings);
    if (!level.empty() && !waited) return;
    const std::string face = std::string(face_name(step().face));
    reject(Notice::Kind::Tilted, fmt::format("The brick tipped or left face {} while turning; the turn is thrown "
                                             "away. Keep it flat on {} and press Enter to turn again.",
                                             face, face));
}

// Names the face really up: the face done earlier whose reading along that axis this one
// repeats, or both signs when no such face was done (the sign needs the field's direction).
void Procedure::reject_wrong_face(int up_axis) {
    const TurnCoverage& view = as_if_up_[static_cast<std::size_t>(up_axis)];
    std::string up = fmt::format("±{}", "xyz"[up_axis]);
    for (std::size_t i = 0; i < taken_.size(); ++i) {
        const Face done = steps_[i].face;  // taken_[i] is step i's (the free rotation has no centre)
        const auto& centre = taken_[i].face_centre;
        if (!centre || face_axis(done) != up_axis) continue;
        if (std::abs((*centre)[up_axis] - view.mean_normal()) < counts_from_ut(options_.same_face_distance_ut)) {
            up = fmt::format("{} (it reads as face {} did)", face_name(done), face_name(done));
        }
    }
    const Face asked = step().face;
    reject(Notice::Kind::WrongFace,
           fmt::format("The {} reading held steady while the brick turned, and {} did not: {} is up, not {}. "
                       "Put the brick down with {} up and press Enter to turn again.",
                       "xyz"[up_axis], "xyz"[face_axis(asked)], up, face_name(asked), face_name(asked)));
}

void Procedure::feed_rotating(const RawReading& reading) {
    // One saturated reading among hundreds is dropped and counted, not a reason to start over.
    if (reading.saturated) {
        ++free_saturated_;
        return;
    }
    free_.push_back(with_time_and_gyro({reading.counts, std::nullopt, std::nullopt, usable_accel(reading)}, reading));
    map_free_reading(free_.back());
    const std::size_t n = free_.size();
    const auto every = std::max<std::size_t>(25, static_cast<std::size_t>(options_.free_refit_fraction *
                                                                           static_cast<double>(free_fitted_at_)));
    if (n - free_fitted_at_ < every) return;
    refit_free();
    if (free_good_enough()) finish_free(false);
}

// The trial fit, and the map seen through it. The map counts a reading's direction only
// through an ellipsoid whose shape the readings pin: before that (too few readings, readings
// that have not spread beyond the noise, a shape not yet pinned) it is empty, so it never
// shows cells the readings do not reach (a sensor held still once filled it through the
// noise). Its coverage at each trial fit is the figure the fit's own limit would name.
void Procedure::refit_free() {
    free_fitted_at_ = free_.size();
    free_fit_.reset();
    free_shape_.reset();
    free_next_.reset();
    free_cells_.fill(false);
    std::vector<Eigen::Vector3d> points_ut;
    points_ut.reserve(free_.size());
    for (const Sample& s : free_) points_ut.push_back(counts_to_microtesla(s.raw, options_.gain_lsb_per_gauss));
    free_spread_ut_ = rms_spread(points_ut);
    if (static_cast<int>(free_.size()) < kMinEllipsoidReadings) {
        free_refusal_ = fmt::format("{} readings so far, the fit needs {}", free_.size(), kMinEllipsoidReadings);
        return;
    }
    if (free_spread_ut_ < free_spread_needed_ut()) {
        free_refusal_ = fmt::format("the readings have hardly moved (they spread {:.1f} uT; turned in every direction "
                                    "they spread about {:.0f} uT): turn the sensor",
                                    free_spread_ut_, free_field_guess_ut());
        return;
    }
    const FitOptions fit_options = free_fit_options();
    try {
        check_fit_samples(free_, fit_options.gain_lsb_per_gauss);
        EllipsoidShape shape = estimate_ellipsoid_shape(points_ut, ellipsoid_noise_floor_ut(fit_options), fit_options);
        check_ellipsoid_shape_pinned(shape);
        for (std::size_t i = 0; i < points_ut.size(); ++i)
            if (shape.inlier[i]) mark_cell(shape.matrix * (points_ut[i] - shape.offset_ut));
        free_shape_ = shape;
        free_dip_deg_ = dip_seen(shape);
        choose_next_turn();
        check_ellipsoid_coverage(shape);
        free_fit_ = ellipsoid_calibration(shape, FreeRows{free_, std::move(points_ut)}, fit_options);
        free_refusal_.clear();
    } catch (const FitError& e) {
        free_refusal_ = e.what();
    }
}

FitOptions Procedure::free_fit_options() const {
    FitOptions fit_options;
    fit_options.gain_lsb_per_gauss = options_.gain_lsb_per_gauss;
    fit_options.expected_field_ut = options_.expected_field_ut;
    fit_options.expected_inclination_deg = options_.expected_inclination_deg;
    return fit_options;
}

// The field's strength the readings would outline: the place's, or the weakest on Earth's
// surface (22 uT) when it is not known, so a weak field is never taken for a still sensor.
double Procedure::free_field_guess_ut() const { return options_.expected_field_ut.value_or(kWeakestEarthFieldUt); }

// Readings turned through a quarter of the sphere already spread a third of the field; a
// sensor held still spreads only its noise (0.2 uT for the HMC5883L's 2 counts).
double Procedure::free_spread_needed_ut() const {
    const double noise_ut = options_.stillness.noise_counts * 100.0 / options_.gain_lsb_per_gauss;
    return std::max(kMinFreeSpreadFieldShare * free_field_guess_ut(), kMinFreeSpreadNoises * noise_ut);
}

// The field's inclination, for the words of the turn to make: the place's; else what the
// accelerometer shows against the readings through `shape` (the field's angle below the
// horizontal); else the same against the body's own horizontal in the first readings, the
// sensor held level as the prompt asks.
double Procedure::dip_seen(const EllipsoidShape& shape) const {
    if (options_.expected_inclination_deg) return *options_.expected_inclination_deg;
    const auto corrected = [&](const Sample& s) -> Eigen::Vector3d {
        return shape.matrix * (counts_to_microtesla(s.raw, options_.gain_lsb_per_gauss) - shape.offset_ut);
    };
    double sine_sum = 0.0;
    int with_accel = 0;
    for (const Sample& s : free_) {
        if (!s.accel_g || !(s.accel_g->norm() > 0.5)) continue;
        sine_sum -= corrected(s).normalized().dot(s.accel_g->normalized());  // the accelerometer reads up
        ++with_accel;
    }
    if (with_accel == 0) {
        // The first half second, the sensor held level as the prompt asks: the field's angle
        // below the body's horizontal there is the inclination.
        Eigen::Vector3d start = Eigen::Vector3d::Zero();
        for (std::size_t i = 0; i < std::min<std::size_t>(free_.size(), kLevelStartReadings); ++i)
            start += corrected(free_[i]).normalized();
        sine_sum = -start.normalized().z();
        with_accel = 1;
    }
    return std::asin(std::clamp(sine_sum / with_accel, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

// The turn the screen names next: the largest empty region, but not one named for
// kStaleTurnReadings without a new cell filled (its cells out of the reach the words give, say
// the middle of a ring the field sweeps round the side pointed down): then the next largest.
void Procedure::choose_next_turn() {
    free_next_.reset();
    if (!free_shape_) return;
    const auto covered = static_cast<int>(std::count(free_cells_.begin(), free_cells_.end(), true));
    if (covered > free_named_covered_) {
        free_passed_over_.clear();
        free_named_covered_ = covered;
        free_named_at_ = free_.size();
    } else if (free_named_ && free_.size() - free_named_at_ >= kStaleTurnReadings) {
        free_passed_over_.push_back(*free_named_);
        free_named_at_ = free_.size();
    }
    free_next_ = largest_empty_region(free_cells_, free_passed_over_);
    if (!free_next_ && !free_passed_over_.empty()) {  // every region passed over: start the round again
        free_passed_over_.clear();
        free_next_ = largest_empty_region(free_cells_);
    }
    if (free_next_) {
        if (!free_named_ || free_named_->dot(free_next_->direction) < 0.999) free_named_at_ = free_.size();
        free_named_ = free_next_->direction;
    }
}

// Between trial fits, through the latest pinned shape; a new cell names the next turn anew.
void Procedure::map_free_reading(const Sample& sample) {
    if (!free_shape_) return;
    if (mark_cell(free_shape_->matrix * (counts_to_microtesla(sample.raw, options_.gain_lsb_per_gauss) -
                                         free_shape_->offset_ut)))
        choose_next_turn();
}

bool Procedure::mark_cell(const Eigen::Vector3d& direction) {
    const int cell = sphere_cell_of(direction);
    if (cell < 0 || free_cells_[static_cast<std::size_t>(cell)]) return false;
    free_cells_[static_cast<std::size_t>(cell)] = true;
    return true;
}

double Procedure::free_coverage() const {
    return static_cast<double>(std::count(free_cells_.begin(), free_cells_.end(), true)) / kSphereCellCount;
}

int Procedure::free_rejected() const { return (free_fit_ ? free_fit_->quality.rejected_count : 0) + free_saturated_; }

bool Procedure::free_good_enough() const {
    return free_fit_ && static_cast<int>(free_.size()) >= options_.free_min_readings &&
           free_coverage() >= options_.free_coverage_target &&
           free_fit_->quality.expected_heading_error_deg <= options_.free_max_heading_error_deg;
}

// Ends the free rotation: by itself once it is good enough, or asked (Enter) once the fit no
// longer refuses the readings.
void Procedure::finish_free(bool asked) {
    if (asked) {
        refit_free();
        if (!free_fit_) {
            notify(Notice::Kind::NotYet,
                   fmt::format("Not yet: {}. Keep turning the sensor through the empty parts of the map.", free_refusal_));
            return;
        }
    }
    finish_step(free_, Eigen::Vector3d::Zero(), std::nullopt);
}

bool Procedure::can_finish() const {
    const bool collecting = phase_ == Phase::Waiting || phase_ == Phase::Settling || phase_ == Phase::Measuring ||
                            phase_ == Phase::Turning;
    const std::optional<std::size_t> free = free_rotation_step();
    return !options_.method && free && current_ > *free && current_ < steps_.size() && collecting;
}

// The step (index into taken_) of an earlier face whose centre this one repeats.
std::optional<std::size_t> Procedure::earlier_face_near(const Eigen::Vector3d& centre) const {
    for (std::size_t i = 0; i < taken_.size(); ++i) {
        const auto& face_centre = taken_[i].face_centre;
        if (face_centre && (*face_centre - centre).norm() < counts_from_ut(options_.same_face_distance_ut)) return i;
    }
    return std::nullopt;
}

void Procedure::finish_step(Samples samples, const Eigen::Vector3d& mean,
                            const std::optional<Eigen::Vector3d>& face_centre,
                            const std::optional<Eigen::Vector3d>& accel_mean) {
    const Face face = step().face;
    if (face_centre) {
        if (const auto twin_step = earlier_face_near(*face_centre)) {
            // Throw the whole face away: its first position had the wrong face up as well. Which
            // of the two faces had the wrong one up the readings cannot tell, so both ways out
            // are offered (else a face measured early, on the wrong step, blocks its own step).
            const std::string twin = std::string(face_name(steps_[*twin_step].face));
            go_to(first_step_of_face(current_));
            suspect_face_step_ = first_step_of_face(*twin_step);
            notify(Notice::Kind::SameFace,
                   fmt::format("This face reads the same as face {}, which is done already. If the brick had {} "
                               "up again, put it down with {} up and start this face again. If {} is up now, "
                               "face {} was measured with the wrong face up: press b to redo face {}.",
                               twin, twin, face_name(face), face_name(face), twin, twin));
            return;
        }
    }
    const Step done = step();
    std::string message;
    if (done.free_rotation) {
        message = fmt::format("Free rotation done: {} readings, {:.0f} % of the direction sphere covered, {} rejected.",
                              samples.size(), 100.0 * free_coverage(), free_rejected());
    } else if (done.pose) {
        std::vector<Eigen::Vector3d> means = pose_means();
        means.push_back(*accel_mean);
        const std::string missing = gravity_coverage(means).missing_words();
        message = fmt::format("Pose {} taken. {}", done.pose,
                              missing.empty() ? std::string("Every side and enough corners are seen.")
                                              : fmt::format("Gravity still to see: {}.", missing));
    } else if (done.whole_turn) {
        message = fmt::format("Face {} done.", face_name(done.face));
    } else {
        message = fmt::format("Face {}, position {} taken.", face_name(done.face), done.position == 0 ? "0" : "180");
    }
    take_step({.samples = std::move(samples), .mean = mean, .face_centre = face_centre, .accel_mean = accel_mean},
              Notice::Kind::Taken, std::move(message));
}

// The current step done with what it took: on to the next, saying so.
void Procedure::take_step(TakenStep taken, Notice::Kind kind, std::string message) {
    suspect_face_step_.reset();
    if (redoing_.empty()) {
        taken_.push_back(std::move(taken));
        ++current_;
    } else {  // redoing chosen faces: this step's place, then the next chosen step or the end
        taken_[current_] = std::move(taken);
        redoing_.erase(redoing_.begin());
        current_ = redoing_.empty() ? steps_.size() : redoing_.front();
    }
    notify(kind, std::move(message));
    start_step();
}

std::string faces_in_words(const std::vector<Face>& faces) {
    std::vector<std::string> names;
    names.reserve(faces.size());
    for (Face face : faces) names.emplace_back(face_name(face));
    return fmt::format("{}", fmt::join(names, " and "));
}

bool Procedure::redo_faces(const std::vector<Face>& faces) {
    if (phase_ != Phase::Review || faces.empty()) return false;
    std::vector<std::size_t> chosen;
    for (std::size_t i = 0; i < steps_.size(); ++i) {
        const Step& s = steps_[i];
        if (s.on_a_face() && std::find(faces.begin(), faces.end(), s.face) != faces.end()) chosen.push_back(i);
    }
    if (chosen.empty() || taken_.size() != steps_.size()) return false;
    for (std::size_t i : chosen) taken_[i] = TakenStep{};  // its readings and centre gone: no "same face"
    redoing_ = chosen;
    current_ = chosen.front();
    start_step();
    notify(Notice::Kind::Redo, fmt::format("Redoing face{} {}; the other faces are kept.", faces.size() == 1 ? "" : "s",
                                           faces_in_words(faces)));
    return true;
}

void Procedure::go_to(std::size_t step_index) {
    suspect_face_step_.reset();
    if (!redoing_.empty()) {  // back only over chosen steps this redo took: the rest stay taken
        for (std::size_t i = current_; i-- > step_index;) {
            taken_[i] = TakenStep{};
            redoing_.insert(redoing_.begin(), i);
        }
        current_ = step_index;
        start_step();
        return;
    }
    taken_.resize(std::min(step_index, taken_.size()));
    current_ = taken_.size();
    start_step();
}

void Procedure::redo() {
    if (!redoing_.empty() && phase_ == Phase::Waiting) {
        notify(Notice::Kind::Nothing, "Redoing the chosen faces: the steps before are kept. Press Enter to take this one.");
        return;
    }
    if (phase_ == Phase::Settling || phase_ == Phase::Measuring || phase_ == Phase::Turning ||
        phase_ == Phase::Rotating) {
        start_step();
        notify(Notice::Kind::Redo, "Measurement dropped; press Enter to start this step again.");
        return;
    }
    if (current_ == 0) {
        notify(Notice::Kind::Nothing, "Nothing to redo yet.");
        return;
    }
    go_to(current_ - 1);
    notify(Notice::Kind::Redo, "The last step is dropped; do it again.");
}

std::size_t Procedure::first_step_of_face(std::size_t step_index) const {
    // The free rotation is a group of its own, though its unused face is +z like the first face's.
    const auto same_group = [this](std::size_t a, std::size_t b) {
        return steps_[a].face == steps_[b].face && steps_[a].free_rotation == steps_[b].free_rotation &&
               steps_[a].pose == steps_[b].pose && steps_[a].gyro_still == steps_[b].gyro_still;
    };
    while (step_index > 0 && same_group(step_index - 1, step_index)) --step_index;
    return step_index;
}

void Procedure::back() {
    if (!redoing_.empty()) {
        notify(Notice::Kind::Nothing, "Redoing the chosen faces: b is off (the other faces are kept); r starts this "
                                      "step again.");
        return;
    }
    // From Review: back to the last face. Otherwise to the start of the previous face (on the
    // first face: to its start).
    if (suspect_face_step_ && phase_ != Phase::Review) {
        const std::size_t suspect = *suspect_face_step_;
        go_to(suspect);
        notify(Notice::Kind::Back, fmt::format("Back to face {}, to measure it again with {} up.",
                                               face_name(step().face), face_name(step().face)));
        return;
    }
    const std::size_t face_start = first_step_of_face(std::min(current_, steps_.size() - 1));
    std::size_t target = face_start;
    if (phase_ != Phase::Review && face_start > 0) target = first_step_of_face(face_start - 1);
    if (target == current_ && phase_ == Phase::Waiting) {
        notify(Notice::Kind::Nothing, "Already at the first face.");
        return;
    }
    go_to(target);
    notify(Notice::Kind::Back, step().free_rotation ? std::string("Back to the free rotation.")
                               : step().gyro_still  ? std::string("Back to the gyroscope's step.")
                               : step().pose        ? fmt::format("Back to pose {}.", step().pose)
                                                    : fmt::format("Back to face {}.", face_name(step().face)));
}

double Procedure::progress() const {
    if (phase_ == Phase::Measuring && step().gyro_still)
        return std::min(1.0, static_cast<double>(gyro_frames_.size()) * gyro_period_s_ / options_.gyro_still_s);
    if (phase_ == Phase::Measuring) return static_cast<double>(measuring_.size()) / readings_to_measure();
    if (phase_ == Phase::Turning) return std::min(1.0, turn().fraction() / options_.coverage_target);
    if (phase_ == Phase::Rotating) return std::min(1.0, free_coverage() / options_.free_coverage_target);
    return 0.0;
}

std::vector<AccelPose> Procedure::accel_poses() const { return accel_poses_of(samples()); }

Samples Procedure::samples() const {
    Samples out;
    for (const auto& taken : taken_) out.insert(out.end(), taken.samples.begin(), taken.samples.end());
    return out;
}

}  // namespace magcald::cli
