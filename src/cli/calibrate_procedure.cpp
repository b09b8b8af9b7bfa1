#include "magcald/cli/calibrate_procedure.hpp"

#include <fmt/core.h>

#include <algorithm>

namespace magcald::cli {

std::optional<double> Step::turn_deg() const {
    if (whole_turn) return std::nullopt;
    return position == 0 ? 0.0 : 180.0;
}

Procedure::Procedure(ProcedureOptions options) : options_(options), live_(options.stillness) {
    const bool whole_turn = options_.method == CalibrationMethod::SixFace;
    for (Face face : kProcedureFaces) {
        steps_.push_back({face, 0, whole_turn});
        if (!whole_turn) steps_.push_back({face, 1, false});
    }
    start_step();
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
    coverage_ = TurnCoverage(face_axis(step().face), {36, counts_from_ut(4.0)});
    phase_ = current_ >= steps_.size() ? Phase::Review : Phase::Waiting;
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
        case Key::Take:
            if (phase_ != Phase::Waiting) return;  // Enter while measuring changes nothing
            if (step().whole_turn) {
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
        default:
            return;
    }
}

void Procedure::begin_measuring() {
    phase_ = Phase::Measuring;
    measuring_.clear();
    measuring_start_mean_ = live_.spread().mean;
}

void Procedure::reject(Notice::Kind kind, std::string message) {
    if (kind == Notice::Kind::Saturated) {
        message = fmt::format(
            "A reading saturated (-4096): the field here is too strong for the sensor. Move the brick "
            "away from magnets, motors and steel, then press Enter to measure {} again.",
            face_name(step().face));
    }
    notify(kind, std::move(message));
    start_step();
}

void Procedure::feed_measuring(const RawReading& reading) {
    if (reading.saturated) return reject(Notice::Kind::Saturated, "");
    const double drift = (live_.spread().mean - measuring_start_mean_).norm();
    const double allowed_drift = options_.drift_factor * std::max(options_.stillness.noise_counts, 1.0);
    if (!live_.still() || drift > allowed_drift) {
        return reject(Notice::Kind::Moved,
                      "The brick moved while it was being measured; that position is thrown away. "
                      "Hold it still and press Enter to measure it again.");
    }
    measuring_.push_back({reading.counts, step().face, step().turn_deg()});
    if (static_cast<int>(measuring_.size()) < options_.samples_per_position) return;

    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& s : measuring_) mean += s.raw;
    mean /= static_cast<double>(measuring_.size());

    std::optional<Eigen::Vector3d> face_centre;
    if (step().position == 1) {
        const Eigen::Vector3d first = taken_.back().mean;
        if ((mean - first).norm() < counts_from_ut(options_.min_turn_change_ut)) {
            return reject(Notice::Kind::NotTurned,
                          fmt::format("This reading is almost the same as the first position of face {}: "
                                      "the brick was not turned. Turn it 180 degrees about the vertical "
                                      "(keep {} up) and press Enter.",
                                      face_name(step().face), face_name(step().face)));
        }
        face_centre = (mean + first) / 2.0;
    }
    finish_step(std::move(measuring_), mean, face_centre);
}

void Procedure::feed_turning(const RawReading& reading) {
    if (reading.saturated) return reject(Notice::Kind::Saturated, "");
    coverage_.add(reading.counts);
    measuring_.push_back({reading.counts, step().face, std::nullopt});
    if (coverage_.normal_excursion() > counts_from_ut(options_.max_turn_tilt_ut)) {
        return reject(Notice::Kind::Tilted,
                      fmt::format("The brick tipped or left face {} while turning; the turn is thrown "
                                  "away. Keep it flat on {} and press Enter to turn again.",
                                  face_name(step().face), face_name(step().face)));
    }
    if (static_cast<int>(measuring_.size()) < options_.samples_per_position) return;
    if (coverage_.fraction() < options_.coverage_target) return;
    const auto centre = coverage_.centre();
    if (!centre) return;
    finish_step(std::move(measuring_), *centre, centre);
}

std::optional<Face> Procedure::earlier_face_near(const Eigen::Vector3d& centre) const {
    for (const auto& taken : taken_) {
        if (!taken.face_centre) continue;
        if ((*taken.face_centre - centre).norm() < counts_from_ut(options_.same_face_distance_ut)) {
            return taken.samples.front().face;
        }
    }
    return std::nullopt;
}

void Procedure::finish_step(Samples samples, const Eigen::Vector3d& mean,
                            const std::optional<Eigen::Vector3d>& face_centre) {
    const Face face = step().face;
    if (face_centre) {
        if (const auto twin = earlier_face_near(*face_centre)) {
            // Throw the whole face away: its first position had the wrong face up as well.
            go_to(first_step_of_face(current_));
            notify(Notice::Kind::SameFace,
                   fmt::format("This face reads the same as face {}, which is done already: the brick "
                               "had {} up again. Put it down with {} up and start this face again.",
                               face_name(*twin), face_name(*twin), face_name(face)));
            return;
        }
    }
    const Step done = step();
    taken_.push_back({std::move(samples), mean, face_centre});
    ++current_;
    notify(Notice::Kind::Taken,
           done.whole_turn ? fmt::format("Face {} done.", face_name(done.face))
                           : fmt::format("Face {}, position {} taken.", face_name(done.face),
                                         done.position == 0 ? "0" : "180"));
    start_step();
}

void Procedure::go_to(std::size_t step_index) {
    taken_.resize(std::min(step_index, taken_.size()));
    current_ = taken_.size();
    start_step();
}

void Procedure::redo() {
    if (phase_ == Phase::Settling || phase_ == Phase::Measuring || phase_ == Phase::Turning) {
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
    while (step_index > 0 && steps_[step_index - 1].face == steps_[step_index].face) --step_index;
    return step_index;
}

void Procedure::back() {
    // From Review: back to the last face. Otherwise to the start of the previous face (on the
    // first face: to its start).
    const std::size_t face_start = first_step_of_face(std::min(current_, steps_.size() - 1));
    std::size_t target = face_start;
    if (phase_ != Phase::Review && face_start > 0) target = first_step_of_face(face_start - 1);
    if (target == current_ && phase_ == Phase::Waiting) {
        notify(Notice::Kind::Nothing, "Already at the first face.");
        return;
    }
    go_to(target);
    notify(Notice::Kind::Back, fmt::format("Back to face {}.", face_name(step().face)));
}

double Procedure::progress() const {
    if (phase_ == Phase::Measuring) {
        return static_cast<double>(measuring_.size()) / options_.samples_per_position;
    }
    if (phase_ == Phase::Turning) return std::min(1.0, coverage_.fraction() / options_.coverage_target);
    return 0.0;
}

Samples Procedure::samples() const {
    Samples out;
    for (const auto& taken : taken_) out.insert(out.end(), taken.samples.begin(), taken.samples.end());
    return out;
}

}  // namespace magcald::cli
