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
//
// The MPU6050's gyroscope shares the accelerometer's die, so it sees the body's angular rate
// through the same M (fusion.md section 1 for the figures):
//
//   rate_dps  = G (M w_body) + bias_25 + tempco (T - 25 C) + noise
//
// G the gyro's scale (diagonal) and cross-axis (off-diagonal) errors, bias_25 the zero-rate
// output (ZRO) at 25 C, tempco its drift per degree of chip temperature T, noise white per axis
// with the RMS of its rate noise density over the low-pass bandwidth. The register's rounding
// and rails are the chip's (SimMpu6050).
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

// The gyroscope's errors: all zero by default (a perfect gyro).
struct GyroErrors {
    Eigen::Matrix3d scale = Eigen::Matrix3d::Identity();         // G: 1 + scale error on the diagonal, cross-axis off
    Eigen::Vector3d bias_dps = Eigen::Vector3d::Zero();          // zero-rate output at kGyroBiasReferenceC
    Eigen::Vector3d bias_tempco_dps_per_c = Eigen::Vector3d::Zero();  // its drift per degree C
    double noise_density_dps_per_rt_hz = 0.0;                    // white rate noise, per axis
};
// The temperature the bias is given at: the product specification's 25 C.
inline constexpr double kGyroBiasReferenceC = 25.0;

// The per-sample RMS (deg/s) of white noise of `density` (deg/s/sqrt(Hz)) behind a low-pass of
// `bandwidth_hz`: its equivalent noise bandwidth taken as 1.57 x the -3 dB bandwidth, the factor
// tilt.md section 2 uses for the accelerometer (0.005 at 98 Hz: 0.062 deg/s, against the
// product specification's 0.05 deg/s total RMS at DLPF_CFG 2, fusion.md section 1).
double gyro_noise_rms_dps(double density_dps_per_rt_hz, double bandwidth_hz);

// The sizes of a random gyroscope's errors, by fusion.md section 1's MPU6050 figures: scale
// +-3 % and cross-axis +-2 % (the specification's); the noise density 0.005 deg/s/sqrt(Hz). The
// specification allows a ZRO of +-20 deg/s and +-20 deg/s more over -40..85 C (0.16 deg/s/C at
// worst); the defaults draw a more typical part, a bias of a few deg/s and a drift of up to
// 0.03 deg/s/C, large enough that a filter must learn it and track it while the chip warms.
struct RandomGyroSpec {
    Eigen::Vector3d bias_dps{3.0, 3.0, 3.0};  // max per axis
    double bias_tempco_dps_per_c = 0.03;      // max per axis
    double scale = 0.03;                      // max per axis, fraction
    double cross_axis = 0.02;                 // max per element, fraction
    double noise_density_dps_per_rt_hz = 0.005;
};
// Uniform within the sizes, random signs.
GyroErrors random_gyro_errors(const RandomGyroSpec& spec, std::mt19937_64& rng);

class AccelSensorModel {
public:
    // `seed` drives the accelerometer's noise; the gyroscope's noise has a generator of its own
    // derived from it, so giving the part a gyro changes none of the accelerometer's readings.
    explicit AccelSensorModel(AccelErrors errors = {}, std::uint64_t seed = 1, GyroErrors gyro = {});

    const AccelErrors& errors() const { return errors_; }
    void set_errors(const AccelErrors& errors) { errors_ = errors; }
    const GyroErrors& gyro_errors() const { return gyro_; }
    void set_gyro_errors(const GyroErrors& gyro) { gyro_ = gyro; }

    // A (M f + chip_force) + offset: the reading without noise, g.
    Eigen::Vector3d ideal_g(const Eigen::Vector3d& specific_force_body_g,
                            const Eigen::Vector3d& chip_force_g = Eigen::Vector3d::Zero()) const;
    // The same plus white noise of `noise_rms_g` per axis.
    Eigen::Vector3d sample_g(const Eigen::Vector3d& specific_force_body_g, const Eigen::Vector3d& chip_force_g,
                             double noise_rms_g);

    // G (M w_body) + bias at `temperature_c`: the gyro's reading without noise, deg/s in the
    // chip's frame, for a body-frame angular rate (deg/s, right hand).
    Eigen::Vector3d ideal_dps(const Eigen::Vector3d& angular_rate_body_dps, double temperature_c) const;
    // The same plus white noise of `noise_rms_dps` per axis.
    Eigen::Vector3d sample_dps(const Eigen::Vector3d& angular_rate_body_dps, double temperature_c,
                               double noise_rms_dps);

private:
    AccelErrors errors_;
    GyroErrors gyro_;
    std::mt19937_64 rng_;
    std::mt19937_64 gyro_rng_;
    // One distribution per stream: a normal_distribution keeps the second value of each pair it
    // draws, so sharing one would mix the streams.
    std::normal_distribution<double> noise_{0.0, 1.0};
    std::normal_distribution<double> gyro_noise_{0.0, 1.0};
};

}  // namespace magcald::sim
