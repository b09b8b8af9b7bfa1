#include "magcald/core/tilt.hpp"

#include "magcald/core/heading.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace magcald {
namespace {
// Named apart from the other core files' helpers: the core is compiled as unity units, where
// every file's anonymous namespace is one.
namespace tilt_internal {

// Below this share of the field's strength across the vertical (|m x u| / |m|, the cosine of
// the inclination against the measured horizontal: beyond 89.4 degrees of dip) the heading is
// not published: a calibration residual of half a percent of the field, across the vertical,
// would already swing it by 30 degrees, and at 0 it has no direction at all.
constexpr double kMinHorizontalShare = 0.01;

// |pitch| > the limit is |up_x| > sin(limit) for a unit up: no atan2 on every sample's way.
const double kMaxUpX = std::sin(kMaxTiltCompensatedPitchDeg * kDegToRad);

bool usable(const Eigen::Vector3d& v) { return v.allFinite() && (v.x() != 0.0 || v.y() != 0.0 || v.z() != 0.0); }

// Why a reading cannot be used, in words.
std::string unusable_reason(const Eigen::Vector3d& v, const char* what, const char* who) {
    if (!v.allFinite()) return fmt::format("no {} (the {} reading is not a finite number)", what, who);
    return fmt::format("no {} (the {} reads zero)", what, who);
}

// The direction of a usable reading. The square of its length overflows beyond about 1e154
// and loses its digits (subnormal) below 1e-154; stableNorm does neither, at a cost no
// ordinary reading should pay.
Eigen::Vector3d unit(const Eigen::Vector3d& v) {
    const double squared = v.squaredNorm();
    if (std::isnormal(squared)) return v / std::sqrt(squared);
    return v / v.stableNorm();
}

double pitch_deg_of(const Eigen::Vector3d& f) { return std::atan2(f.x(), std::hypot(f.y(), f.z())) * kRadToDeg; }

}  // namespace tilt_internal
}  // namespace

std::optional<Tilt> tilt_from_specific_force(const Eigen::Vector3d& specific_force_g) {
    if (!tilt_internal::usable(specific_force_g)) return std::nullopt;
    const Eigen::Vector3d& f = specific_force_g;
    Tilt tilt;
    tilt.pitch_deg = tilt_internal::pitch_deg_of(f);
    tilt.roll_deg = std::atan2(f.y(), f.z()) * kRadToDeg;
    // atan2 gives -180 for (-0, negative): the documented range is (-180, 180].
    if (tilt.roll_deg <= -180.0) tilt.roll_deg = 180.0;
    return tilt;
}

TiltHeading tilt_compensated_heading(const Eigen::Vector3d& field, const Eigen::Vector3d& specific_force_g) {
    TiltHeading result;
    result.inclination_deg = std::numeric_limits<double>::quiet_NaN();
    if (!tilt_internal::usable(specific_force_g)) {
        result.why_not = tilt_internal::unusable_reason(specific_force_g, "specific force", "accelerometer");
        return result;
    }
    if (!tilt_internal::usable(field)) {
        result.why_not = tilt_internal::unusable_reason(field, "magnetic field", "magnetometer");
        return result;
    }
    // Directions only: the heading and the dip do not depend on either reading's size.
    const Eigen::Vector3d up = tilt_internal::unit(specific_force_g);
    const Eigen::Vector3d m = tilt_internal::unit(field);
    result.inclination_deg = std::asin(std::clamp(-m.dot(up), -1.0, 1.0)) * kRadToDeg;

    if (std::abs(up.x()) > tilt_internal::kMaxUpX) {
        const double pitch = tilt_internal::pitch_deg_of(up);
        result.why_not = fmt::format(
            "pitch {:.1f} degrees is beyond the {:.0f}-degree limit: the body's x axis points nearly straight {}, "
            "so it has no heading",
            pitch, kMaxTiltCompensatedPitchDeg, pitch > 0.0 ? "up" : "down");
        return result;
    }
    // The vector form (tilt.md section 4): east = m x up, north = up x east, both in the body
    // frame; the heading of body x is the angle of (x . north, x . east).
    const Eigen::Vector3d east_unnormalised = m.cross(up);
    const double horizontal_share = east_unnormalised.norm();
    if (!(horizontal_share >= tilt_internal::kMinHorizontalShare)) {
        result.why_not = fmt::format(
            "the field is along the vertical (its dip is {:.1f} degrees against the measured horizontal): "
            "it has no horizontal direction to give a heading",
            result.inclination_deg);
        return result;
    }
    const Eigen::Vector3d east = east_unnormalised / horizontal_share;
    const Eigen::Vector3d north = up.cross(east);
    // heading_degrees(hx, hy) is atan2(hy, hx) in [0, 360): the level formula, which this is
    // for a level body (north = the field's horizontal part, east = north turned 90 degrees).
    result.heading_deg = heading_degrees(north.x(), east.x());
    if (!result.heading_deg) {
        // Not reached: pitch within the limit leaves x a horizontal part of at least cos 80.
        result.why_not = "the body's x axis has no horizontal part";
    }
    return result;
}

}  // namespace magcald
