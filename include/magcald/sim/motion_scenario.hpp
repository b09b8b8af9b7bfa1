// Motion scenarios in time for the simulated board (issue #20's "simulated motion model"): a
// rolling boat, a car or robot turning and braking, a hand-held walk, and the boat through a
// magnetic disturbance. Pure functions of the scenario's seconds, deterministic for a seed, with
// the truth at every instant.
//
// Frames and conventions: the world NWU (x north, y west, z up: sensor_model.hpp), the body FLU
// (x forward, y left, z up); heading degrees clockwise from north in [0, 360), pitch nose up +,
// roll right side down + (tilt.md section 4); rate of turn (marine ROT) degrees per second about
// the vertical, positive turning to starboard, i.e. minus the world-z component of the angular
// rate.
//
// How a scenario is built: the body is the aircraft rotation
//   body_to_world = Rz(-heading) Ry(-pitch) Rx(roll)       (euler_orientation's order)
// of three angle signals known with their first two derivatives, so the angular rate and the
// angular acceleration are analytic (no differencing). The sensor sits at `lever_arm_body_m`
// from the point the body rotates about, so its linear acceleration is the platform's (along its
// course, and v * course rate across it) plus alpha x r + omega x (omega x r) (the rigid-body
// terms: on the boat the rolling itself accelerates the sensor, fusion.md section 4).
//
// Every scenario starts at rest, level, at a seeded heading, for kRestSeconds (a filter
// initialises and learns the gyro's bias); the motion then grows in over kRampSeconds. Every
// signal is built from sines under the quintic smootherstep envelope and from smootherstep
// pulses, so the angles, their rates and the accelerations are continuous (no jumps in
// acceleration), and so is the angular acceleration.
//
//   boat            roll +-20 deg at 0.1-0.2 Hz (seeded), pitch +-5 deg at 0.2-0.35 Hz, a slow
//                   yaw swing of +-5 deg at 0.03-0.07 Hz, the sensor 3 m above the roll (and
//                   pitch) axis; 3 m/s ahead, and a 90 degree course change (to port or starboard,
//                   seeded) after every straight leg of 20-30 s: 5 deg/s held for 14 s between
//                   4 s ramps, the centripetal v * rate (0.026 g) across the course meanwhile.
//   car             the sensor at the centre of rotation. From rest it speeds up at 0.15 g to
//                   v = 0.3 g / (30 deg/s) = 5.62 m/s, then repeats: a straight of 4-8 s, a
//                   90 degree turn (port or starboard) at 30 deg/s held 2.6 s between 0.4 s ramps,
//                   so 0.3 g lateral (v * omega) in it, a straight of 3-6 s, and every second time
//                   a stop: braking at 0.2 g to standstill, 2 s still, away again at 0.15 g. The
//                   body rolls out of the turn by 4 deg per g of lateral acceleration and pitches
//                   by 2 deg per g of longitudinal (nose down braking).
//   walk            held in the hand: vertical bobbing of 0.1 g at the step rate (1.2-2 Hz), roll
//                   +-5 deg at the stride rate (half the step rate), pitch +-5 deg at 0.3-0.6 Hz,
//                   a heading wander of +-5 deg at 0.03-0.08 Hz; no turns.
//   boat-disturbed  the boat (the same motion for the same seed), plus a world-fixed stray field
//                   of 0.2 x |B| for 3 s from t = 30 s, horizontal, toward azimuth 45 deg (north-
//                   east) from magnetic north: it both changes the field's size and inclination
//                   (at 50 uT, 65 deg: |B| +8 %, inclination 65 -> 57 deg) and turns its
//                   horizontal direction (about 14 deg at 50 uT, 65 deg), so a filter without
//                   magnetic rejection swings its heading. It rises and falls over 0.25 s
//                   smootherstep edges inside its 3 s (zero outside them).
//
// Course changes are drawn for the first kProgramHours of the scenario; after that the course
// holds (the waves, the bobbing and any speed stay).
#pragma once

#include "magcald/sim/sim_target.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

namespace magcald::sim {

enum class ScenarioKind { Boat, Car, Walk, BoatDisturbed };
// "boat" "car" "walk" "boat-disturbed"; nullopt for any other name.
std::optional<ScenarioKind> scenario_named(std::string_view name);
std::string_view scenario_name(ScenarioKind kind);

struct ScenarioTruth {
    Eigen::Quaterniond body_to_world = Eigen::Quaterniond::Identity();  // NWU world, FLU body
    Eigen::Vector3d angular_rate_body_dps = Eigen::Vector3d::Zero();     // body frame, right hand
    Eigen::Vector3d linear_acceleration_world_g = Eigen::Vector3d::Zero();  // of the sensor
    Eigen::Vector3d field_disturbance_world = Eigen::Vector3d::Zero();   // uT, added to the world field
    double heading_deg = 0, pitch_deg = 0, roll_deg = 0, rate_of_turn_dps = 0;
};

// A smooth pulse of some quantity: 0 before `start`, rising to `amplitude` over `rise` seconds
// (smootherstep: value and first two derivatives continuous), held for `hold`, falling over
// `rise`. Its integral is amplitude * (rise + hold).
struct ScenarioPulse {
    double start = 0, rise = 1, hold = 0, amplitude = 0;
    double end() const { return start + 2 * rise + hold; }
    double integral() const { return amplitude * (rise + hold); }
};

// A sine under the scenario's envelope: amplitude * sin(2 pi hz (t - rest) + phase).
struct ScenarioOscillation {
    double amplitude = 0, hz = 0, phase_rad = 0;
};

// What a scenario is made of, as its seed drew it (for tests and the benchmark's report).
struct ScenarioParameters {
    ScenarioKind kind = ScenarioKind::Boat;
    double initial_heading_deg = 0;
    ScenarioOscillation roll_deg, pitch_deg, yaw_deg;  // the boat's waves, the walk's tilts
    ScenarioOscillation heave_g;                        // the walk's vertical bobbing
    Eigen::Vector3d lever_arm_body_m = Eigen::Vector3d::Zero();  // the sensor from the rotation centre
    // The car's tilt per g of its own acceleration: roll out of a turn, pitch nose down braking.
    double roll_deg_per_lateral_g = 0, pitch_deg_per_longitudinal_g = 0;
    std::vector<ScenarioPulse> course_rate_dps;  // heading rate pulses (+ to starboard)
    std::vector<ScenarioPulse> speed_rate_mps2;  // along-course acceleration pulses
    // The disturbance (boat-disturbed): its size (uT), azimuth (deg clockwise from north), window.
    double disturbance_ut = 0, disturbance_azimuth_deg = 0, disturbance_start_s = 0, disturbance_seconds = 0;
};

class MotionScenario {
public:
    static constexpr double kRestSeconds = 5.0;
    static constexpr double kRampSeconds = 10.0;
    static constexpr double kProgramHours = 6.0;
    static constexpr double kStandardGravity = 9.80665;  // m/s^2 per g

    // `field_ut`: |B| of the world field, for the disturbance's size.
    MotionScenario(ScenarioKind kind, std::uint64_t seed, double field_ut);

    ScenarioKind kind() const;
    const ScenarioParameters& parameters() const;
    // The truth at `seconds` of the scenario (before 0: at rest, as at 0).
    ScenarioTruth at(double seconds) const;

    // Adapters for the simulator: the scenario started at `start_seconds` of the sim's clock.
    // Cheap to copy: they share the scenario's program.
    SimTarget::Motion motion(double start_seconds = 0) const;
    SimTarget::Acceleration acceleration(double start_seconds = 0) const;
    SimTarget::FieldDisturbance field_disturbance(double start_seconds = 0) const;

private:
    struct Program;  // the parameters and what at() looks up in them
    std::shared_ptr<const Program> program_;
};

}  // namespace magcald::sim
