// Rotations between directions. Pure math.
#pragma once

#include <Eigen/Geometry>

namespace magcald {

// The shortest rotation taking the direction of `from` onto that of `to` (neither need be a
// unit vector; neither may be zero). For exactly opposite directions, half a turn about an axis
// across `from` (Eigen's unitOrthogonal(): for +-z, the y axis).
//
// What Eigen's Quaterniond::FromTwoVectors does, without its case for opposite directions,
// which instantiates a JacobiSVD: 14 s of compile under the sanitizers and 5 s at -O3 in each
// file that called it (the simulated hand and four test files).
Eigen::Quaterniond rotation_between(const Eigen::Vector3d& from, const Eigen::Vector3d& to);

}  // namespace magcald
