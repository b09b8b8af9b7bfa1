#include "magcald/core/face_centres.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/planar_ellipse.hpp"
#include "magcald/core/text.hpp"
#include "magcald/core/units.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace magcald {
namespace {

std::string face_label(Face face) { return "face " + std::string(face_name(face)); }

double wrap_turn(double turn_deg) {
    double t = std::fmod(turn_deg, 360.0);
    if (t < 0.0) t += 360.0;
    return t;
}

struct Position {
    double turn_deg = 0.0;
    std::vector<Eigen::Vector3d> readings_ut;
    Eigen::Vector3d mean() const {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (const auto& r : readings_ut) sum += r;
        return sum / static_cast<double>(readings_ut.size());
    }
};

struct FaceData {
    std::vector<Position> positions;             // samples with a turn value, grouped
    std::vector<Eigen::Vector3d> all_readings;   // every sample of the face
    bool has_whole_turn = false;                 // some sample had no turn value
};

// Pooled residual sums for the noise estimate: noise^2 = sum_sq / dof.
struct NoiseTally {
    double sum_sq = 0.0;
    double dof = 0.0;
    double in_plane_sq = 0.0;    // the whole turns' distances from their ellipses, in the plane
    double in_plane_dof = 0.0;
    void add_position(const Position& p) {
        const Eigen::Vector3d m = p.mean();
        for (const auto& r : p.readings_ut) sum_sq += (r - m).squaredNorm();
        dof += 3.0 * (static_cast<double>(p.readings_ut.size()) - 1.0);
    }
};

std::array<FaceData, 6> group_by_face(const Samples& samples, double counts_to_ut) {
    std::array<FaceData, 6> faces;
    for (const Sample& s : samples) {
        if (!s.face) continue;  // free-rotation samples carry no face geometry
        FaceData& face = faces[static_cast<std::size_t>(*s.face)];
        const Eigen::Vector3d reading = s.raw * counts_to_ut;
        face.all_readings.push_back(reading);
        if (!s.turn_deg) {
            face.has_whole_turn = true;
            continue;
        }
        Position* match = nullptr;
        for (auto& p : face.positions)
            if (turn_distance_deg(p.turn_deg, *s.turn_deg) <= kPositionToleranceDeg) match = &p;
        if (!match) {
            face.positions.push_back(Position{wrap_turn(*s.turn_deg), {}});
            match = &face.positions.back();
        }
        match->readings_ut.push_back(reading);
    }
    for (Face face : kAllFaces)
        if (faces[static_cast<std::size_t>(face)].all_readings.empty())
            throw FitError(face_label(face) + " is missing: no samples were taken with " + std::string(face_name(face)) +
                           " up (the six-face fits need all six faces: +x -x +y -y +z -z)");
    return faces;
}

const Position* find_position(const FaceData& face, double turn_deg) {
    for (const auto& p : face.positions)
        if (turn_distance_deg(p.turn_deg, turn_deg) <= kPositionToleranceDeg) return &p;
    return nullptr;
}

std::string list_turns(const FaceData& face) {
    std::string list;
    for (const auto& p : face.positions) list += (list.empty() ? "" : ", ") + format_number(p.turn_deg);
    return list.empty() ? "none" : list;
}

// Centre of a pair of opposite positions and its variance factor (per-axis, in noise^2).
FaceCentre pair_centre(const Position& first, const Position& second) {
    FaceCentre c;
    c.centre_ut = (first.mean() + second.mean()) / 2.0;
    c.variance_factor = (1.0 / first.readings_ut.size() + 1.0 / second.readings_ut.size()) / 4.0;
    c.samples_used = static_cast<int>(first.readings_ut.size() + second.readings_ut.size());
    return c;
}

FaceCentre positions_centre(Face face, const FaceData& data) {
    FaceCentre sum;
    int pairs = 0;
    const auto& ps = data.positions;
    for (std::size_t i = 0; i < ps.size(); ++i) {
        for (std::size_t j = i + 1; j < ps.size(); ++j) {
            if (std::abs(turn_distance_deg(ps[i].turn_deg, ps[j].turn_deg) - 180.0) > kPositionToleranceDeg) continue;
            const FaceCentre c = pair_centre(ps[i], ps[j]);
            sum.centre_ut += c.centre_ut;
            sum.variance_factor += c.variance_factor;
            sum.samples_used += c.samples_used;
            ++pairs;
        }
    }
    if (pairs == 0)
        throw FitError(face_label(face) + " has no two positions 180 degrees apart (turns: " + list_turns(data) +
                       "); record turn 0 and turn 180, or a whole turn with an empty turn column");
    sum.centre_ut /= pairs;
    sum.variance_factor /= static_cast<double>(pairs) * pairs;
    return sum;
}

FaceCentre ellipse_centre(Face face, const FaceData& data, const CentreOptions& options, NoiseTally& tally) {
    const PlanarEllipse e = fit_planar_ellipse(data.all_readings, face_label(face) + " (whole turn)");
    if (e.coverage_deg < options.min_turn_coverage_deg)
        throw FitError(face_label(face) + ": the whole-turn samples cover only " + format_number(e.coverage_deg) +
                       " degrees of the turn (need at least " + format_number(options.min_turn_coverage_deg) +
                       " for an ellipse fit); turn the brick all the way round while recording");
    FaceCentre c;
    c.centre_ut = e.centre;
    c.from_ellipse = true;
    c.samples_used = e.point_count;
    // A circle's centre from N evenly spread points: variance 2 sigma^2 / N per in-plane axis.
    c.variance_factor = 2.0 / e.point_count;
    tally.sum_sq += e.point_count * (e.rms_in_plane * e.rms_in_plane + e.rms_out_of_plane * e.rms_out_of_plane);
    tally.dof += 2.0 * e.point_count - 8.0;  // two residual directions, plane (3) + conic (5) unknowns
    tally.in_plane_sq += e.point_count * e.rms_in_plane * e.rms_in_plane;
    tally.in_plane_dof += e.point_count - 5.0;
    return c;
}

void finish_noise(FaceCentres& centres, const NoiseTally& tally, const CentreOptions& options) {
    const double counts_to_ut = 100.0 / options.gain_lsb_per_gauss;
    const double floor_ut = kQuantisationNoiseCounts * counts_to_ut;
    centres.noise_measured = tally.dof > 0.0;
    const double measured = centres.noise_measured ? std::sqrt(tally.sum_sq / tally.dof) : 0.0;
    centres.noise_ut = centres.noise_measured ? std::max(measured, floor_ut) : options.assumed_noise_counts * counts_to_ut;
    centres.centre_noise_ut = centres.noise_ut;
    if (tally.in_plane_dof > 0.0)
        centres.centre_noise_ut = std::max(centres.noise_ut, std::sqrt(tally.in_plane_sq / tally.in_plane_dof));
    for (const auto& f : centres.faces) centres.samples_used += f.samples_used;
}

double counts_to_ut(const CentreOptions& options) {
    if (!(options.gain_lsb_per_gauss > 0.0) || !std::isfinite(options.gain_lsb_per_gauss))
        throw FitError("gain " + format_number(options.gain_lsb_per_gauss) + " LSB/gauss is not a positive number");
    return 100.0 / options.gain_lsb_per_gauss;
}

}  // namespace

double turn_distance_deg(double a_deg, double b_deg) {
    const double d = std::abs(wrap_turn(a_deg) - wrap_turn(b_deg));
    return std::min(d, 360.0 - d);
}

double FaceCentres::centre_sigma_ut(Face face) const { return noise_ut * std::sqrt((*this)[face].variance_factor); }

void check_fit_samples(const Samples& samples, double gain_lsb_per_gauss) {
    static constexpr const char* kAxisNames[3] = {"x", "y", "z"};
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const Sample& s = samples[i];
        const std::string where = "sample " + std::to_string(i + 1) + (s.face ? " (" + face_label(*s.face) + ")" : "");
        for (int axis = 0; axis < 3; ++axis) {
            if (!std::isfinite(s.raw[axis]))
                throw FitError(where + " has a non-finite " + kAxisNames[axis] + " value");
            if (is_saturated_count(s.raw[axis], gain_lsb_per_gauss))
                throw FitError(where + " is saturated (" + std::to_string(static_cast<int>(s.raw[axis])) + " on " + kAxisNames[axis] +
                               "): the field overflowed the gain range; use a lower gain or move away from magnets");
        }
        if (s.turn_deg && !std::isfinite(*s.turn_deg)) throw FitError(where + " has a non-finite turn value");
    }
    // A chip that answers but does not measure (stuck, or left in standby: a QMC5883L's or an
    // idle HMC5883L's registers keep their last value) gives the same counts whatever the pose;
    // said here, before a fit takes it for a weak field or a turn that was never made.
    const bool all_alike = samples.size() >= 2 && std::all_of(samples.begin(), samples.end(), [&](const Sample& s) {
                               return s.raw == samples.front().raw;
                           });
    if (all_alike)
        throw FitError(fmt::format("all {} samples read the same ({} {} {} counts): the chip is not measuring (stuck, "
                                   "or left in standby); check it with `magcald read` while turning the sensor",
                                   samples.size(), samples.front().raw.x(), samples.front().raw.y(),
                                   samples.front().raw.z()));
}

FaceCentres seed_face_centres(const Samples& samples, const CentreOptions& options) {
    check_fit_samples(samples, options.gain_lsb_per_gauss);
    const auto faces = group_by_face(samples, counts_to_ut(options));
    FaceCentres centres;
    NoiseTally tally;
    for (Face face : kAllFaces) {
        const FaceData& data = faces[static_cast<std::size_t>(face)];
        const Position* first = find_position(data, 0.0);
        const Position* second = find_position(data, 180.0);
        for (auto [position, turn] : {std::pair{first, "0"}, std::pair{second, "180"}}) {
            if (position) continue;
            throw FitError(face_label(face) + " has no sample at turn " + turn + " (turns found: " + list_turns(data) +
                           (data.has_whole_turn ? "; whole-turn samples are for the six-face method" : "") +
                           "); the seed method needs positions 0 and 180 on every face");
        }
        tally.add_position(*first);
        tally.add_position(*second);
        centres.faces[static_cast<std::size_t>(face)] = pair_centre(*first, *second);
    }
    finish_noise(centres, tally, options);
    return centres;
}

FaceCentres six_face_centres(const Samples& samples, const CentreOptions& options) {
    check_fit_samples(samples, options.gain_lsb_per_gauss);
    const auto faces = group_by_face(samples, counts_to_ut(options));
    FaceCentres centres;
    NoiseTally tally;
    for (Face face : kAllFaces) {
        const FaceData& data = faces[static_cast<std::size_t>(face)];
        FaceCentre& out = centres.faces[static_cast<std::size_t>(face)];
        if (data.has_whole_turn) {
            out = ellipse_centre(face, data, options, tally);
        } else {
            for (const auto& p : data.positions) tally.add_position(p);
            out = positions_centre(face, data);
        }
    }
    finish_noise(centres, tally, options);
    return centres;
}

}  // namespace magcald
