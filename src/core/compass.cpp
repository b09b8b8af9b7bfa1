#include "magcald/core/compass.hpp"

#include "magcald/core/heading.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <limits>

namespace magcald {

CompassSample compute_sample(const RawSample& raw, const CompassSettings& settings, std::uint64_t timestamp_usec) {
    CompassSample sample;
    sample.raw = raw;
    sample.timestamp_usec = timestamp_usec;
    if (raw.saturated) return sample;

    const Eigen::Vector3d counts(raw.counts[0], raw.counts[1], raw.counts[2]);
    const Eigen::Vector3d raw_ut = counts_to_microtesla(counts, raw.gain_lsb_per_gauss);
    const Eigen::Vector3d body = settings.mount * apply_calibration(settings.calibration, raw_ut);
    sample.valid = true;
    sample.field_ut = body;
    sample.field_strength_ut = body.norm();
    sample.inclination_deg = level_inclination_degrees(body.x(), body.y(), body.z());
    if (auto heading = heading_degrees(body.x(), body.y())) {
        sample.heading_deg = *heading;
        sample.true_heading_deg = true_heading_degrees(*heading, settings.declination_deg);
    }
    return sample;
}

Eigen::Matrix3d mount_rotation_matrix(const Eigen::Vector3d& roll_pitch_yaw_deg) {
    const Eigen::Vector3d r = roll_pitch_yaw_deg * kDegToRad;
    return (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
}

Eigen::Vector3d body_specific_force(const Eigen::Vector3d& raw_g, const CompassSettings& settings) {
    // A calibration made on the brick's faces maps the accelerometer into the brick's frame,
    // its mounting included, as the magnetometer's maps the field: the body is `mount` away
    // from both. Uncalibrated, the configured accel_mount turns it onto the magnetometer first.
    if (settings.accel_calibration.is_identity()) return settings.mount * settings.accel_mount * raw_g;
    return settings.mount * apply_accel_calibration(settings.accel_calibration, raw_g);
}

Eigen::Vector3d body_angular_rate(const Eigen::Vector3d& raw_dps, const CompassSettings& settings) {
    if (settings.accel_calibration.is_identity()) return settings.mount * settings.accel_mount * raw_dps;
    // The polar decomposition's rotation, U V^T of the SVD; a reflection (a mirror-image fit is
    // refused upstream, but never turn the rate's sense) keeps the determinant +1.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(settings.accel_calibration.matrix, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d u = svd.matrixU();
    if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(2) = -u.col(2);
    return settings.mount * (u * svd.matrixV().transpose()) * raw_dps;
}

std::string apply_tilt(CompassSample& sample, const std::optional<Eigen::Vector3d>& gravity_g,
                       double declination_deg) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    sample.tilt_compensated = false;
    sample.heading_deg = sample.true_heading_deg = kNaN;
    sample.gravity_g = gravity_g.value_or(Eigen::Vector3d::Constant(kNaN));
    sample.pitch_deg = sample.roll_deg = kNaN;
    if (!gravity_g) return "the tilt is not known";
    if (const std::optional<Tilt> tilt = tilt_from_specific_force(*gravity_g)) {
        sample.pitch_deg = tilt->pitch_deg;
        sample.roll_deg = tilt->roll_deg;
    }
    if (!sample.valid) return "no valid field";
    const TiltHeading heading = tilt_compensated_heading(sample.field_ut, *gravity_g);
    sample.inclination_deg = heading.inclination_deg;
    if (!heading.heading_deg) return heading.why_not;
    sample.tilt_compensated = true;
    sample.heading_deg = *heading.heading_deg;
    sample.true_heading_deg = true_heading_degrees(*heading.heading_deg, declination_deg);
    return {};
}

}  // namespace magcald
