// A person's hand turning the sensor the way `magcald calibrate`'s free rotation asks: "turn
// it nose down, and round about the vertical". The instruction names a body direction to point
// along a world direction; the hand turns there smoothly at a person's rate, then round about
// that direction, and between instructions (or before the first) waves the sensor towards
// orientations of its own choosing. For the simulated runs that measure how long a guided free
// rotation takes (tests, bench/free_rotation_guidance) and for the pty run that shows it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <random>

namespace magcald::sim {

// Point `body_axis` (unit, body frame) along `world_direction` (unit, world frame: x north,
// y west, z up), then turn round about `world_direction`.
struct HandAim {
    Eigen::Vector3d body_axis;
    Eigen::Vector3d world_direction;
};

struct GuidedHandOptions {
    double turn_rate_deg_s = 60.0;   // how fast a hand turns a small board towards a pose
    double round_rate_deg_s = 45.0;  // and round about the line once there
    double sample_rate_hz = 75.0;    // calibrate reads a chip at 75 Hz
    double arrived_deg = 15.0;       // within this of the pose, the hand turns round
};

class GuidedHand {
public:
    GuidedHand(const GuidedHandOptions& options, std::uint64_t seed,
               const Eigen::Quaterniond& start = Eigen::Quaterniond::Identity());

    // The instruction the person has just read; nullopt: none (the hand waves the sensor about).
    void aim(const std::optional<HandAim>& aim);
    // One reading's time later: the orientation (body to world).
    const Eigen::Quaterniond& next();
    const Eigen::Quaterniond& orientation() const { return orientation_; }

private:
    void wander();
    void turn_towards(const Eigen::Quaterniond& target);

    GuidedHandOptions options_;
    std::mt19937_64 rng_;
    Eigen::Quaterniond orientation_;
    std::optional<HandAim> aim_;
    std::optional<Eigen::Quaterniond> wander_target_;
};

// The roll, pitch and yaw (degrees) of an orientation, as euler_orientation takes them (the
// simulator's `orient` command): euler_orientation(r, p, y) gives the orientation back.
Eigen::Vector3d euler_angles_of(const Eigen::Quaterniond& body_to_world);

}  // namespace magcald::sim
