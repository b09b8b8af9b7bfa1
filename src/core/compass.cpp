#include "magcald/core/compass.hpp"

#include "magcald/core/heading.hpp"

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

}  // namespace magcald
