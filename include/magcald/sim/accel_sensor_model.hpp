// The physical model behind the simulated accelerometers: the specific force a body feels (what
// an accelerometer at rest measures: +1 g up) through an imperfect sensor.
//
//   f_body    = R^T (up * 1 g + a_world)        R = body_to_world (world frame of sensor_model.hpp:
//                                               x north, y west, z up), a_world the body's linear
//                                               acceleration in g; a level body at rest: (0, 0, +1 g)
//   reading_g = A (M f_body + s) + offset + noise
//
// M is a small rotation (the accelerometer's frame against the magnetometer's body frame: the
// chips sit on one board but are not mounted perfectly parallel), A the scale (diagonal) and
// cross-axis (off-diagonal) errors, offset the zero-g offset, noise white per axis. `s` is a force
// the chip adds itself, in its own frame (the self-test's electrostatic deflection): it goes
// through A like an acceleration.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>

namespace magcald::sim {

// The body frame's specific force (g) for a pose and a linear acceleration (world frame, g).
Eigen::Vector3d specific_force_g(const Eigen::Quaterniond& body_to_world,
                                 const Eigen::Vector3d& linear_acceleration_world_g = Eigen::Vector3d::Zero());

// Pitch (nose up +) and roll (right side down +) of a specific force, degrees, by tilt.md
// section 4: the simulator's own copy of the convention, for tests' truth.
double pitch_of_specific_force_deg(const Eigen::Vector3d& f);
double roll_of_specific_force_deg(const Eigen::Vector3d& f);

// The accelerometer's own frame, the one the gravity method (no brick) calibrates into: x along
// the sensitivity of its x axis, y in the plane of its x and y axes (the rows of `sensing`,
// body frame to raw readings, orthonormalised in order). Returns body -> that frame: the
// tests' and the benchmark's truth for it.
Eigen::Matrix3d sensing_frame(const Eigen::Matrix3d& sensing);

// The noise figures below are per sample at this low-pass bandwidth; a chip scales them by
// sqrt(its bandwidth / this) (white noise: the RMS grows with the square root of the bandwidth).
inline constexpr double kAccelNoiseReferenceBandwidthHz = 44.0;

struct AccelErrors {
    Eigen::Matrix3d scale = Eigen::Matrix3d::Identity();         // A: 1 + scale error on the diagonal, cross-axis off
    Eigen::Matrix3d misalignment = Eigen::Matrix3d::Identity();  // M: a rotation, body frame -> accelerometer frame
    Eigen::Vector3d offset_g = Eigen::Vector3d::Zero();          // zero-g offset
    double noise_g = 0.0;  // RMS per axis per sample at kAccelNoiseReferenceBandwidthHz
};

// The sizes of a random accelerometer's errors: MPU6050 product specification figures (tilt.md
// section 2): zero-g offset +-50 mg X/Y and +-80 mg Z, scale +-3 %, cross-axis +-2 %; a mount
// misalignment of 1 to 2 degrees; 3.3 mg RMS noise (400 ug/sqrt(Hz) at a 44 Hz low-pass).
struct RandomAccelSpec {
    Eigen::Vector3d offset_g{0.050, 0.050, 0.080};  // max per axis
    double scale = 0.03;                            // max per axis, fraction
    double cross_axis = 0.02;                       // max per element, fraction
    double misalignment_min_deg = 1.0;
    double misalignment_max_deg = 2.0;
    double noise_g = 0.0033;
};
// Uniform within the sizes, random signs; the misalignment about a random axis.
AccelErrors random_accel_errors(const RandomAccelSpec& spec, std::mt19937_64& rng);

class AccelSensorModel {
public:
    explicit AccelSensorModel(AccelErrors errors = {}, std::uint64_t seed = 1);

    const AccelErrors& errors() const { return errors_; }
    void set_errors(const AccelErrors& errors) { errors_ = errors; }

    // A (M f + chip_force) + offset: the reading without noise, g.
    Eigen::Vector3d ideal_g(const Eigen::Vector3d& specific_force_body_g,
                            const Eigen::Vector3d& chip_force_g = Eigen::Vector3d::Zero()) const;
    // The same plus white noise of `noise_rms_g` per axis.
    Eigen::Vector3d sample_g(const Eigen::Vector3d& specific_force_body_g, const Eigen::Vector3d& chip_force_g,
                             double noise_rms_g);

private:
    AccelErrors errors_;
    std::mt19937_64 rng_;
    std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace magcald::sim
