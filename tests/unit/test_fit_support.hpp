// Shared by the fit tests: six-face recordings from the simulated sensor, and the heading error
// a calibration leaves on a level brick.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/samples.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

namespace magcald::test {

// uT per count at the gain the simulated sensors here use (1090 LSB/G, the HMC5883L's default).
inline constexpr double kCountsToUt = 100.0 / kDefaultGainLsbPerGauss;

// A random sensor (sim::random_sensor) at 1090 LSB/G in a 50 uT field, inclined 72 degrees
// unless told otherwise.
inline sim::SensorModel random_model(std::uint64_t seed, double inclination_deg = 72.0, double noise_counts = 2.0) {
    std::mt19937_64 rng(seed);
    sim::RandomSensorSpec spec;
    spec.noise_counts = noise_counts;
    return sim::SensorModel(sim::WorldField{50.0, inclination_deg}, sim::random_sensor(spec, rng), 1090.0, seed);
}

// Per-face surface tilt (rotation vector, degrees, world frame); zero by default.
using FaceTilts = std::array<Eigen::Vector3d, 6>;
inline FaceTilts no_tilts() {
    FaceTilts t;
    t.fill(Eigen::Vector3d::Zero());
    return t;
}

// Each face tilted `degrees` about a random horizontal axis.
inline FaceTilts random_tilts(std::uint64_t seed, double degrees) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> angle(0.0, 2.0 * 3.141592653589793);
    FaceTilts tilts;
    for (auto& t : tilts) {
        const double a = angle(rng);
        t = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0) * degrees;
    }
    return tilts;
}

// The samples of `a`, then those of `b`.
inline Samples joined(Samples a, const Samples& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

// The paper's recording: on each face `per_position` readings at turn 0 and at 180 + error,
// noisy (sample_counts) or noise-free (ideal_counts).
inline Samples record_seed(sim::SensorModel& model, int per_position, double second_turn_error_deg = 0.0,
                           const FaceTilts& tilts = no_tilts(), bool noisy = true) {
    Samples samples;
    for (Face face : kAllFaces) {
        for (double turn : {0.0, 180.0}) {
            const double actual = turn == 0.0 ? 0.0 : turn + second_turn_error_deg;
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), actual,
                                                        tilts[static_cast<std::size_t>(face)]));
            for (int i = 0; i < per_position; ++i)
                samples.push_back({noisy ? model.sample_counts() : model.ideal_counts(), face, turn});
        }
    }
    return samples;
}

// A whole turn per face: `count` readings evenly over 360 degrees, no turn values.
inline Samples record_whole_turns(sim::SensorModel& model, int count, const FaceTilts& tilts = no_tilts(),
                                  double span_deg = 360.0) {
    Samples samples;
    for (Face face : kAllFaces) {
        for (int i = 0; i < count; ++i) {
            const double turn = 7.0 + span_deg * i / count;
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn,
                                                        tilts[static_cast<std::size_t>(face)]));
            samples.push_back({model.sample_counts(), face, std::nullopt});
        }
    }
    return samples;
}

// RMS and worst heading error (degrees) over level headings 0..355 step 5, from noise-free
// (unrounded) readings: what the calibration itself leaves.
struct HeadingError {
    double rms_deg = 0.0;
    double max_deg = 0.0;
};
inline HeadingError level_heading_error(const Calibration& cal, const sim::SensorModel& reference) {
    sim::SensorModel model = reference;
    HeadingError e;
    double sum_sq = 0.0;
    int n = 0;
    for (double heading = 0.0; heading < 360.0; heading += 5.0) {
        model.set_orientation(sim::level_orientation(heading));
        const Eigen::Vector3d h = apply_calibration(cal, counts_to_microtesla(model.ideal_counts(), model.gain()));
        double diff = *heading_degrees(h.x(), h.y()) - heading;
        diff = std::remainder(diff, 360.0);
        sum_sq += diff * diff;
        e.max_deg = std::max(e.max_deg, std::abs(diff));
        ++n;
    }
    e.rms_deg = std::sqrt(sum_sq / n);
    return e;
}

}  // namespace magcald::test
