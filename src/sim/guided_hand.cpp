#include "magcald/sim/guided_hand.hpp"

#include "magcald/core/rotation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace magcald::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
    return a.angularDistance(b) / kDegToRad;
}

Eigen::Quaterniond uniform_orientation(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

}  // namespace

GuidedHand::GuidedHand(const GuidedHandOptions& options, std::uint64_t seed, const Eigen::Quaterniond& start)
    : options_(options), rng_(seed), orientation_(start.normalized()) {}

void GuidedHand::aim(const std::optional<HandAim>& aim) { aim_ = aim; }

// A turn of at most the hand's rate in one reading's time, along the shortest way.
void GuidedHand::turn_towards(const Eigen::Quaterniond& target) {
    const double step_deg = options_.turn_rate_deg_s / options_.sample_rate_hz;
    const double left_deg = angle_deg(orientation_, target);
    orientation_ = left_deg <= step_deg ? target : orientation_.slerp(step_deg / left_deg, target);
    orientation_.normalize();
}

// Without an instruction a person turns the sensor towards poses of their own choosing.
void GuidedHand::wander() {
    if (!wander_target_ || angle_deg(orientation_, *wander_target_) < 1.0) wander_target_ = uniform_orientation(rng_);
    turn_towards(*wander_target_);
}

const Eigen::Quaterniond& GuidedHand::next() {
    if (!aim_) {
        wander();
        return orientation_;
    }
    wander_target_.reset();
    const Eigen::Vector3d pointing = orientation_ * aim_->body_axis;
    const Eigen::Quaterniond to_aim = rotation_between(pointing, aim_->world_direction);
    const Eigen::Quaterniond target = (to_aim * orientation_).normalized();
    if (angle_deg(orientation_, target) > options_.arrived_deg) {
        turn_towards(target);
        return orientation_;
    }
    // There: round about the line, while the last few degrees close.
    turn_towards(target);
    const Eigen::AngleAxisd round(options_.round_rate_deg_s / options_.sample_rate_hz * kDegToRad,
                                  aim_->world_direction);
    orientation_ = (Eigen::Quaterniond(round) * orientation_).normalized();
    return orientation_;
}

Eigen::Vector3d euler_angles_of(const Eigen::Quaterniond& body_to_world) {
    // euler_orientation is Rz(-yaw) Ry(-pitch) Rx(roll): the Z-Y-X angles of the matrix, signs
    // turned back.
    const Eigen::Matrix3d r = body_to_world.toRotationMatrix();
    const double z = std::atan2(r(1, 0), r(0, 0));
    const double y = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
    const double x = std::atan2(r(2, 1), r(2, 2));
    return Eigen::Vector3d(x, -y, -z) / kDegToRad;
}

}  // namespace magcald::sim
