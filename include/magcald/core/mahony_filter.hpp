// A Mahony explicit complementary filter (fusion.md section 2, "Mahony vs original Madgwick"):
// the second candidate behind AttitudeFilter (attitude_filter.hpp), so the benchmark can choose
// between it and x-io Fusion by measurement (issue #20).
//
// It is Fusion's structure in double precision with an integral term: the body rate is the
// gyroscope minus the bias estimate plus Kp times the error, and the bias estimate moves by
// -Ki times the error (the integral of a PI loop: Ki > 0 is the online gyro-bias estimate that
// Fusion does not have). The error terms are Fusion's, so the two differ only in the integral:
//   gravity: cross(measured up, predicted up), which corrects the inclination only;
//   field:   cross(normalise(predicted up x field), predicted west), which uses the horizontal
//            field only and so corrects the heading only (unlike Madgwick's 2011 Mahony code,
//            whose 3-D field error also tips roll and pitch).
// Also Fusion's: the start-up ramp (Kp from 10 down to Kp over 3 s, rejection off, here the
// integral frozen too), the rejection test (a sensor whose direction disagrees with the
// prediction by more than its threshold is left out of that update) and the recovery counter
// (+1 a rejected update, -9 an accepted one; past the timeout the sensor is used every update
// until the counter is back at 0), and the gyroscope over-range restart that keeps the attitude.
//
// Frames: body x forward, y left, z up (FLU); world x magnetic north, y west, z up (NWU).
// attitude() maps body vectors into the world. Units: gyroscope deg/s, specific force g (a
// level body at rest reads +1 g on z), field in any calibrated unit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>

namespace magcald {

struct MahonySettings {
    double sample_rate_hz = 100.0;      // sets the start-up ramp's and the timeout's sample counts
    double proportional_gain = 0.1;     // Kp, rad/s per unit of error (Fusion's gain)
    double integral_gain = 0.0025;      // Ki, rad/s^2 per unit of error; 0: no bias estimate
    double gyro_range_dps = 500.0;      // over 98 % of it on any axis: restart; 0: no check
    double acceleration_rejection_deg = 10.0;  // 0: never rejected
    double magnetic_rejection_deg = 10.0;      // 0: never rejected
    double rejection_timeout_s = 5.0;   // 0 (or Kp 0): no rejection at all, as in Fusion
};

class MahonyFilter {
public:
    // Throws Error for a sample rate that is not positive, or a negative gain, range or angle.
    explicit MahonyFilter(const MahonySettings& settings = {});

    // Back to the identity attitude and the start-up ramp; the bias estimate is kept.
    void restart();
    // The start-up ramp again, the attitude and the bias estimate kept (Fusion's soft restart).
    void restart_ramp();
    // gyro_dps: body rate with its bias (the filter removes its own estimate). field: none,
    // or a zero vector, leaves the heading to the gyroscope for this update. All finite, dt_s > 0
    // (AttitudeFilter checks).
    void update(const Eigen::Vector3d& gyro_dps, const Eigen::Vector3d& specific_force_g,
                const std::optional<Eigen::Vector3d>& field, double dt_s);

    Eigen::Quaterniond attitude() const { return attitude_; }   // body (FLU) -> world (NWU)
    Eigen::Vector3d corrected_gyro_dps() const { return corrected_gyro_dps_; }  // last update's, bias removed
    Eigen::Vector3d gyro_bias_dps() const { return gyro_bias_dps_; }
    void set_gyro_bias_dps(const Eigen::Vector3d& bias_dps) { gyro_bias_dps_ = bias_dps; }
    bool starting_up() const { return starting_up_; }
    bool accelerometer_ignored() const { return accelerometer_.ignored; }
    bool magnetometer_ignored() const { return magnetometer_.ignored; }

    // One sensor's rejection, as Fusion keeps it (see the file comment).
    struct Rejection {
        double threshold = 0.0;   // |residual| above it rejects: sin of the angle; > 1 never
        int timeout = 0;          // updates
        int trigger = 0;          // the recovery counter
        int recovery_threshold = 0;
        bool ignored = false;
    };

private:
    double proportional_gain_now();
    Eigen::Vector3d gravity_error(const Eigen::Vector3d& specific_force_g, const Eigen::Vector3d& up);
    Eigen::Vector3d field_error(const std::optional<Eigen::Vector3d>& field, const Eigen::Vector3d& up);

    MahonySettings settings_;
    Eigen::Quaterniond attitude_ = Eigen::Quaterniond::Identity();
    Eigen::Vector3d gyro_bias_dps_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d corrected_gyro_dps_ = Eigen::Vector3d::Zero();
    bool starting_up_ = true;
    double startup_gain_ = 0.0;
    Rejection accelerometer_;
    Rejection magnetometer_;
};

}  // namespace magcald
