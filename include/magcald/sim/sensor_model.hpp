// The physical model behind the simulated chips: a world field seen by a body in some
// orientation through an imperfect sensor. reading = quantise(A h_body + o + noise).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>

namespace magcald::sim {

// World frame: x north, y west, z up (so a level body facing north has its x forward,
// y left, z up axes on the world's axes). Inclination is positive downward.
struct WorldField {
    double total_ut = 50.0;
    double inclination_deg = 65.0;
    Eigen::Vector3d vector_ut() const;  // in the world frame
    double horizontal_ut() const;
    double vertical_ut() const;         // signed, world z (negative where the field dips down)
};

// Body orientation helpers. heading: degrees clockwise from north, level body.
Eigen::Quaterniond level_orientation(double heading_deg);
// The orientation with `face` pointing up (axis 0..2, sign +-1), turned by `turn_deg`
// about the vertical, on a surface tilted by `tilt_rotation_vector` (degrees, world frame):
// the turn then happens about the tilted surface normal.
Eigen::Quaterniond face_orientation(int axis, int sign, double turn_deg,
                                    const Eigen::Vector3d& tilt_rotation_vector = Eigen::Vector3d::Zero());
// Any orientation, as the aircraft angles of the body (x forward, y left, z up): `yaw_deg` the
// heading (clockwise from north), then `pitch_deg` nose up, then `roll_deg` the right side down
// (the left side up). (0, 0, yaw) is level_orientation(yaw).
Eigen::Quaterniond euler_orientation(double roll_deg, double pitch_deg, double yaw_deg);

// The imperfect sensor: distortion A (gains, non-orthogonality, soft iron, mount rotation),
// hard-iron offset (a field, uT, so it scales with the gain setting like the real thing),
// white noise (counts per axis: the ADC's noise is roughly constant in LSB).
struct SensorErrors {
    Eigen::Matrix3d distortion = Eigen::Matrix3d::Identity();
    Eigen::Vector3d offset_ut = Eigen::Vector3d::Zero();
    double noise_counts = 0.0;
};

// Builds a distortion matrix from named physical errors (all small):
// per-axis gain errors (fractions), non-orthogonality (deg, of Y toward X and Z toward X/Y),
// soft iron (symmetric, fraction), and a mount rotation (deg, rotation vector).
struct ErrorBudget {
    Eigen::Vector3d gain_error = Eigen::Vector3d::Zero();
    Eigen::Vector3d nonorthogonality_deg = Eigen::Vector3d::Zero();  // yx, zx, zy
    Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Zero();           // symmetric part added to I
    Eigen::Vector3d mount_rotation_deg = Eigen::Vector3d::Zero();
};
Eigen::Matrix3d make_distortion(const ErrorBudget& budget);

// A random sensor with errors of the given sizes (each drawn with random sign/direction).
struct RandomSensorSpec {
    double gain_mismatch = 0.05;       // fraction, max
    double nonorthogonality_deg = 2.0;
    double mount_error_deg = 1.0;
    double soft_iron = 0.05;
    double offset_counts = 150.0;      // max per axis, in counts at the default gain 1090
    double noise_counts = 2.0;
};
SensorErrors random_sensor(const RandomSensorSpec& spec, std::mt19937_64& rng);

class SensorModel {
public:
    SensorModel(WorldField field, SensorErrors errors, double gain_lsb_per_gauss, std::uint64_t seed);

    void set_orientation(const Eigen::Quaterniond& body_to_world) { orientation_ = body_to_world; }
    const Eigen::Quaterniond& orientation() const { return orientation_; }
    void set_gain(double gain_lsb_per_gauss) { gain_ = gain_lsb_per_gauss; }
    double gain() const { return gain_; }
    const WorldField& field() const { return field_; }
    const SensorErrors& errors() const { return errors_; }
    void set_errors(const SensorErrors& errors) { errors_ = errors; }
    // A stray field added to the world field (world frame, uT: a passing car, a motor), as it is
    // at the measurement's instant; the chips set it from their disturbance before each one.
    void set_field_disturbance_ut(const Eigen::Vector3d& world_ut) { disturbance_ut_ = world_ut; }
    const Eigen::Vector3d& field_disturbance_ut() const { return disturbance_ut_; }

    // True field in the body frame (uT), the disturbance included.
    Eigen::Vector3d body_field_ut() const;
    // Analog reading in counts before quantisation (no noise): A h + o.
    Eigen::Vector3d ideal_counts() const;
    // One noisy, rounded reading in counts (not clipped: the chip decides on overflow).
    Eigen::Vector3d sample_counts();

private:
    WorldField field_;
    SensorErrors errors_;
    double gain_;
    Eigen::Quaterniond orientation_ = Eigen::Quaterniond::Identity();
    Eigen::Vector3d disturbance_ut_ = Eigen::Vector3d::Zero();
    std::mt19937_64 rng_;
    std::normal_distribution<double> noise_{0.0, 1.0};
};

// The sensor where a stray field (world frame, uT: steel or a magnet near it) adds to the
// Earth's. A model's world field always points north, so the sum's model comes with the turn
// about the vertical that keeps the sum's azimuth: orient the body by `world_turn * pose`.
struct StrayFieldSensor {
    SensorModel model;
    Eigen::Quaterniond world_turn = Eigen::Quaterniond::Identity();
};
StrayFieldSensor with_stray_field(const SensorModel& sensor, const Eigen::Vector3d& stray_ut, std::uint64_t seed);

}  // namespace magcald::sim
