// Shared by the ellipsoid, hybrid and auto tests: free-rotation recordings from the simulated
// sensor, and the truth a free-rotation fit can be checked against.
#pragma once

#include "magcald/core/samples.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

namespace magcald::test {

// Nearly uniform unit vectors on the sphere (Fibonacci lattice): every cell of equal area gets
// nearly the same number.
inline std::vector<Eigen::Vector3d> fibonacci_sphere(int n) {
    std::vector<Eigen::Vector3d> v;
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - z * z);
        v.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
    }
    return v;
}

inline Eigen::Quaterniond random_orientation(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

// `count` readings at uniformly random orientations; `keep` may veto an orientation by the
// field it puts in the body frame (to leave part of the sphere empty). `noisy` false gives the
// unrounded analog readings.
inline Samples record_free(sim::SensorModel& model, int count, std::uint64_t seed, bool noisy = true,
                           const std::function<bool(const Eigen::Vector3d&)>& keep = {}) {
    std::mt19937_64 rng(seed);
    Samples samples;
    while (static_cast<int>(samples.size()) < count) {
        model.set_orientation(random_orientation(rng));
        if (keep && !keep(model.body_field_ut())) continue;
        samples.push_back({noisy ? model.sample_counts() : model.ideal_counts(), std::nullopt, std::nullopt});
    }
    return samples;
}

inline sim::SensorModel random_sensor_model(std::uint64_t seed, double inclination_deg = 65.0, double noise_counts = 2.0) {
    std::mt19937_64 rng(seed);
    sim::RandomSensorSpec spec;
    spec.noise_counts = noise_counts;
    return sim::SensorModel(sim::WorldField{50.0, inclination_deg}, sim::random_sensor(spec, rng), 1090.0, seed);
}

// The symmetric matrix a free-rotation fit should find up to scale: (A A^T)^-1/2, which makes
// M A a rotation (the polar part of A, transposed) and is the only symmetric such M.
inline Eigen::Matrix3d symmetric_inverse_shape(const Eigen::Matrix3d& a) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(a * a.transpose());
    return eigen.eigenvectors() * eigen.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() *
           eigen.eigenvectors().transpose();
}

// Per-axis noise of one reading in uT: the noise plus rounding to counts.
inline double reading_sigma_ut(double noise_counts, double gain = 1090.0) {
    return std::sqrt(noise_counts * noise_counts + 1.0 / 12.0) * 100.0 / gain;
}

}  // namespace magcald::test
