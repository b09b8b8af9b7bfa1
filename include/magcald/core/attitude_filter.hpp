// The attitude filter (issue #20): the gyroscope integrated, corrected by gravity (the
// accelerometer) and by the magnetic field, so that the heading holds while the platform moves.
//
// Inside it is x-io Fusion (third_party/fusion, MIT, unmodified: FusionAhrs in the NWU
// convention, FusionBias for the gyroscope bias at still periods; fusion.md section 2), as the
// issue's rule says ("if magcald's filter does not beat Fusion on the benchmark, use Fusion
// itself"); a Mahony filter (mahony_filter.hpp) is the other candidate, chosen by
// AttitudeFilterSettings::algorithm. Fusion works in float; the conversion is done here.
//
// Frames and signs (the conventions of core/tilt.hpp and the simulator):
//   body:  x forward, y left, z up (FLU), the same axes as Fusion's sensor frame;
//   world: the local level frame NWU, x magnetic north, y west, z up;
//   attitude(): the rotation body -> world (a body vector v is attitude() * v in the world);
//   heading: of body x, degrees [0, 360) clockwise from magnetic north;
//   pitch nose up positive, roll right side down positive (tilt_from_specific_force of the
//   filter's own up direction);
//   rate of turn: deg/s about the vertical, positive turning to starboard (clockwise seen from
//   above), i.e. minus the world-z component of the bias-corrected body rate.
//
// What magcald adds over bare Fusion (each explained where it is done, attitude_filter.cpp):
// the caller's own field check forcing the magnetometer out; the state word; a field held
// between magnetometer samples (the field comes slower than the gyroscope); the start-up ramp
// run again when the first field comes late; the rate of turn; skipping non-finite samples.
//
// update() allocates nothing (the one allocation is the constructor's).
#pragma once

#include "magcald/core/mahony_filter.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <optional>
#include <string_view>

namespace magcald {

// One IMU sample, calibrated, body frame (x forward, y left, z up).
struct ImuSample {
    Eigen::Vector3d gyro_dps = Eigen::Vector3d::Zero();          // angular rate, right hand, deg/s (bias NOT removed: the filter tracks it)
    Eigen::Vector3d specific_force_g = Eigen::Vector3d::UnitZ();  // accelerometer, g
    std::optional<Eigen::Vector3d> field;                        // calibrated magnetic field (any unit), when a new one arrived with this sample
};

// Initialising: the start-up ramp (after construction, restart(), a gyroscope over-range, or
// the first field arriving), no field yet, or no gyroscope bias yet (bias_known()). MagneticallyDisturbed: the field is left out
// (the caller's check, or the filter's own magnetic rejection). Accelerating: the accelerometer
// is left out (acceleration rejection). When both are out, MagneticallyDisturbed is the word:
// it is the one that leaves the heading to the gyroscope alone.
enum class FilterState { Initialising, Running, Accelerating, MagneticallyDisturbed };
// "initialising" "running" "accelerating" "magnetically-disturbed"
std::string_view filter_state_word(FilterState state);

enum class AttitudeAlgorithm { Fusion, Mahony };
// "fusion" "mahony"
std::string_view attitude_algorithm_word(AttitudeAlgorithm algorithm);

// The defaults are the fusion benchmark's choice (bench/fusion_benchmark.cpp, "Fusion accuracy" in
// docs/tilt-and-fusion.md). In this wrapper (rest detector, field check, held field) at gain 0.05
// Fusion's algorithm was ahead of the Mahony candidate on every scenario (by 0.01-0.08 deg RMS):
// Mahony does not beat Fusion, so Fusion it is, as the rule says. Both are far ahead of
// Fusion at its recommended settings, whose FusionBias never learns a bias above its 3 deg/s
// threshold (and takes a slow steady turn for one).
struct AttitudeFilterSettings {
    AttitudeAlgorithm algorithm = AttitudeAlgorithm::Fusion;
    // The nominal rate: Fusion counts its start-up ramp, rejection timeout and bias still
    // period in samples of it (dt_s of each update is used for the integration itself).
    double sample_rate_hz = 100.0;
    // The feedback gain (Fusion's gain, Mahony's Kp): a time constant of about 1/gain seconds
    // (fusion.md section 2). Below Fusion's 0.5 because a boat's roll tips the accelerometer's
    // vertical and that leaks into the heading: fusion.md section 4, roll +-20 deg at 0.15 Hz,
    // 3 m above the axis, gain 0.5 -> heading +-2.6 deg, gain 0.1 -> +-0.15 deg. The start-up
    // ramp (gain 10 falling over 3 s) still makes the start fast. The cost: a bias left in the
    // gyroscope shows as a steady heading error of about bias/gain, hence the bias tracking.
    // Measured: 0.03 .. 0.2 tried on the candidates, 0.05 best over the four scenarios.
    double gain = 0.05;
    // Mahony only: Ki, the integral (online bias) gain. Kp^2/4 damps the PI loop critically
    // (natural frequency sqrt(Ki), damping Kp / (2 sqrt(Ki)) = 1): bias learnt in ~2/Kp = 40 s.
    double mahony_integral_gain = 0.000625;
    // The gyroscope's full scale: over 98 % of it Fusion restarts keeping the attitude (the
    // rate clipped, the integration no longer true). 500 deg/s is the driver's choice for
    // platforms that turn at tens of deg/s.
    double gyro_range_dps = 500.0;
    // Fusion's README value. A car's 0.3 g in a turn tips the vertical by atan(0.3) = 17 deg:
    // rejected; a boat's roll error stays under 10 deg (fusion.md section 4): not rejected.
    double acceleration_rejection_deg = 10.0;
    // Fusion's README value; the direction test beside the daemon's own field check
    // (field_disturbed), which sees the field's strength.
    double magnetic_rejection_deg = 10.0;
    // Fusion's README value: longer than a 90 deg turn at 30 deg/s (3 s) and the 3 s
    // magnetic disturbance, short enough that the gyroscope's drift stays small meanwhile.
    double rejection_timeout_s = 5.0;
    // Fusion: FusionBias learns the bias through still periods. Mahony: Ki does (0 when off).
    bool track_gyro_bias = true;
    // "Still" (FusionBias): every axis of the bias-corrected rate within this. Fusion's own
    // 3 deg/s: wide enough for ~20 degC of MPU6050 drift past a stored bias (0.16 deg/s/degC,
    // fusion.md section 1), while a boat's roll (peak 19 deg/s) or any turn resets the timer.
    double bias_still_threshold_dps = 3.0;
    // ... for this long before the bias moves (Fusion's default; it then follows at 0.02 Hz).
    double bias_still_period_s = 3.0;
    // The rate of turn's low-pass, seconds (0: none). None by default: the gyroscope's noise
    // (0.05 deg/s RMS, fusion.md section 1) is already below what a display shows, and 0.1 s
    // of lag cost 1.5 deg/s RMS in the car's turns (the benchmark).
    double rate_of_turn_time_constant_s = 0.0;
    // The last field is carried (rotated by the gyroscope) for updates without a new one, for
    // at most this long: the magnetometer often runs slower than the gyroscope's FIFO, and
    // Fusion's heading correction acts only on updates with a field, so without the hold its
    // gain would fall by the ratio of the rates. 0: each field used once.
    double field_hold_s = 0.5;
    // The rest detector (magcald's, beside FusionBias): over each window of rest_window_s the
    // gyroscope's spread (RMS about its mean, every axis), the accelerometer's and the field's
    // turn in the body frame are measured; a window in which all three are at the sensors' noise
    // is rest, and its mean rate is the bias, whatever its size. FusionBias alone learns only a
    // bias already under its 3 deg/s threshold, and an MPU6050's is up to 20 deg/s (fusion.md
    // section 1): at gain 0.1 every deg/s left is about 10 deg of heading. The spread tests
    // catch a roll, a walk or a bump; the field's turn catches a slow steady turn (constant rate,
    // no spread). 0: off.
    double rest_window_s = 2.0;
    double rest_gyro_spread_dps = 0.2;    // a quiet MPU6050 is 0.05 deg/s RMS (fusion.md section 1)
    double rest_accel_spread_g = 0.01;    // 3.3 mg of noise; a bump or a roll is tens of mg
    double rest_field_turn_deg = 0.3;     // of gravity's and the field's directions, a line through the window
    // After the first window of rest, each later one moves the bias this share of the way to its
    // mean (the first sets it, unless set_gyro_bias_dps gave one).
    double rest_share = 0.25;
};

// Fusion's recommended settings as its README gives them (gain 0.5, rejection 10 deg, 5 s
// timeout, range = the gyro's full scale; FusionBias with its defaults, 3 deg/s for 3 s), for
// the benchmark's side-by-side run. Our additions (field hold, rate-of-turn filter) as above.
AttitudeFilterSettings fusion_recommended_settings(double sample_rate_hz, double gyro_range_dps);

class AttitudeFilter {
public:
    // Throws Error naming a setting that is out of range (a rate that is not positive, a
    // negative gain, angle, time or range).
    explicit AttitudeFilter(AttitudeFilterSettings settings = {});
    ~AttitudeFilter();
    AttitudeFilter(const AttitudeFilter& other);
    AttitudeFilter& operator=(const AttitudeFilter& other);
    AttitudeFilter(AttitudeFilter&& other) noexcept;             // the moved-from filter may
    AttitudeFilter& operator=(AttitudeFilter&& other) noexcept;  // only be assigned or destroyed

    // dt_s: seconds since the previous sample (the FIFO's sample period). field_disturbed: the
    // daemon's own expected-field check says the field is off (magnetic rejection from outside).
    // A sample whose gyroscope or accelerometer reading is not finite, or whose dt_s is not a
    // positive finite number, is skipped whole (counted in skipped_samples(); the attitude and
    // state are as before); a non-finite or zero field is treated as no field.
    void update(const ImuSample& sample, double dt_s, bool field_disturbed = false);
    // After a FIFO overflow / NACK / chip reset: re-initialise (identity attitude, the start-up
    // ramp, no field seen). The gyroscope bias is kept: the chip's bias did not change.
    void restart();

    Eigen::Quaterniond attitude() const;   // body (FLU) -> local level frame NWU (x magnetic north, y west, z up)
    double heading_deg() const;            // of body x, [0,360) clockwise from magnetic north
    double pitch_deg() const;
    double roll_deg() const;               // the conventions of core/tilt.hpp
    double rate_of_turn_dps() const;       // about the vertical, + turning to starboard (clockwise from above), bias removed
    FilterState state() const;
    Eigen::Vector3d gyro_bias_dps() const;
    void set_gyro_bias_dps(const Eigen::Vector3d& bias_dps);  // a stored bias from calibrate
    long updates() const;                  // samples used since construction (restart() does not reset it)
    long skipped_samples() const;          // non-finite samples skipped since construction
    long rest_windows() const;             // windows of rest that set the bias (rest_window_s)
    // The bias is known: a window of rest, a stored one (set_gyro_bias_dps), or no tracking asked
    // for (FusionBias's own, or none). Until then the state is Initialising.
    bool bias_known() const;
    const AttitudeFilterSettings& settings() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace magcald
