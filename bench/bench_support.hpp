// What the benchmark programs share: the true heading error a calibration leaves on the
// simulated sensor, and percentiles of a figure over a population.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace magcald::bench {

// A direction uniform over the sphere.
inline Eigen::Vector3d random_direction(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// A rotation vector of `degrees` about a horizontal axis in a uniform direction: a surface's tilt.
inline Eigen::Vector3d random_horizontal(std::mt19937_64& rng, double degrees) {
    const double a = std::uniform_real_distribution<double>(0.0, 2.0 * std::numbers::pi)(rng);
    return Eigen::Vector3d(std::cos(a), std::sin(a), 0.0) * degrees;
}

// The rotation a rotation vector in degrees describes.
inline Eigen::Quaterniond small_rotation(const Eigen::Vector3d& degrees) {
    const double angle = degrees.norm();
    if (angle == 0.0) return Eigen::Quaterniond::Identity();
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle * std::numbers::pi / 180.0, degrees / angle));
}

// An orientation uniform over all of them (a normalised Gaussian quaternion).
inline Eigen::Quaterniond random_orientation(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

// RMS heading error over level headings 0..355 step 5: from noise-free analog readings (what
// the calibration itself leaves), or one noisy rounded reading per heading.
inline double level_heading_rms_error(const Calibration& cal, const sim::SensorModel& reference,
                                      bool with_noise = false) {
    sim::SensorModel model = reference;
    double sum_sq = 0.0;
    int n = 0;
    for (double heading = 0.0; heading < 360.0; heading += 5.0) {
        model.set_orientation(sim::level_orientation(heading));
        const Eigen::Vector3d counts = with_noise ? model.sample_counts() : model.ideal_counts();
        const Eigen::Vector3d h = apply_calibration(cal, counts_to_microtesla(counts, model.gain()));
        const double error = std::remainder(heading_degrees(h.x(), h.y()).value_or(heading + 180.0) - heading, 360.0);
        sum_sq += error * error;
        ++n;
    }
    return std::sqrt(sum_sq / n);
}

// The p-quantile (0..1), linear between neighbours; NaN for no values.
inline double percentile(std::vector<double> values, double p) {
    if (values.empty()) return NAN;
    std::sort(values.begin(), values.end());
    const double pos = p * static_cast<double>(values.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (values[hi] - values[lo]) * (pos - static_cast<double>(lo));
}

}  // namespace magcald::bench
