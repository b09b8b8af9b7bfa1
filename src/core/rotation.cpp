#include "magcald/core/rotation.hpp"

#include <cmath>

namespace magcald {

Eigen::Quaterniond rotation_between(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
    const Eigen::Vector3d a = from.normalized(), b = to.normalized();
    const Eigen::Vector3d across = a.cross(b);
    const double sine = across.norm();
    // The angle from atan2 of its sine and cosine: accurate at every angle, where acos of the
    // dot product alone loses half the digits near 0 and half a turn.
    const double angle = std::atan2(sine, a.dot(b));
    // Where the cross product vanishes (equal or opposite directions) any axis across `from`
    // serves: at 0 the turn is none, at half a turn each is a shortest one.
    const Eigen::Vector3d axis = sine > 0.0 ? Eigen::Vector3d(across / sine) : a.unitOrthogonal();
    return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
}

}  // namespace magcald
