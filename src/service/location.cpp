#include "magcald/service/location.hpp"

#include <fmt/format.h>

#include <cmath>

namespace magcald::service {
namespace {

std::string place_text(const GeodeticPosition& p) {
    return fmt::format("latitude {} deg, longitude {} deg, altitude {} km", p.latitude_deg, p.longitude_deg,
                       p.altitude_km);
}

}  // namespace

LocationEstimate estimate_location(const DaemonConfig& config, const WmmSource& wmm, const UtcDate& today) {
    LocationEstimate e;
    e.declination_deg = config.declination_deg;
    if (!config.location) return e;

    const std::string date = format_utc_date(today);
    std::string problem = wmm.problem;
    std::optional<WmmResult> result;
    if (wmm.model) {
        try {
            result = evaluate(*wmm.model, *config.location, decimal_year_of_date(today.year, static_cast<int>(today.month),
                                                                                 static_cast<int>(today.day)));
        } catch (const Error& error) {
            problem = fmt::format("{} ({}) cannot be used on {}: {}", wmm.model->name, wmm.path, date, error.what());
        }
    } else if (problem.empty()) {
        problem = "no model loaded";
    }

    std::string model_text;
    if (result) {
        const MagneticElements& f = result->field;
        e.expected_field_ut = f.total_nt / 1000.0;
        e.expected_inclination_deg = f.inclination_deg;
        model_text = fmt::format("{} ({}) at {} on {}: declination {:.2f} deg, field {:.2f} uT, inclination {:.2f} deg",
                                 wmm.model->name, wmm.path, place_text(*config.location), date, f.declination_deg,
                                 *e.expected_field_ut, f.inclination_deg);
        if (std::isnan(f.declination_deg)) problem = "there is no declination at a geographic pole";
    }

    if (!config.declination_auto) {
        e.declination_source = DeclinationSource::Config;
        e.detail = result ? fmt::format("Declination {} deg from the config; {}", config.declination_deg, model_text)
                          : fmt::format("Declination {} deg from the config; no expected field: {}; disturbances are "
                                        "judged against the calibration's field",
                                        config.declination_deg, problem);
        return e;
    }
    if (result && !std::isnan(result->field.declination_deg)) {
        e.declination_deg = result->field.declination_deg;
        e.declination_source = DeclinationSource::Model;
        e.detail = model_text;
        return e;
    }
    e.declination_deg = 0.0;
    e.declination_source = DeclinationSource::Fallback;
    e.warning = fmt::format("TrueHeading uses declination 0 (Declination=auto, but the World Magnetic Model gives "
                            "none: {})",
                            problem);
    e.detail = result ? fmt::format("{}; {}", e.warning, model_text)
                      : fmt::format("{}; no expected field: disturbances are judged against the calibration's field",
                                    e.warning);
    return e;
}

FieldReference disturbance_reference(const LocationEstimate& estimate, const Calibration& calibration) {
    FieldReference reference;
    if (calibration.method == CalibrationMethod::Identity) return reference;
    if (estimate.expected_field_ut) {
        reference.strength_ut = estimate.expected_field_ut;
        reference.strength_origin = "the World Magnetic Model";
    } else if (calibration.quality.mean_field_ut > 0.0) {
        reference.strength_ut = calibration.quality.mean_field_ut;
        reference.strength_origin = "the calibration";
    }
    reference.inclination_deg = estimate.expected_inclination_deg;
    return reference;
}

void publish_location(const LocationEstimate& estimate, const DaemonConfig& config, PublishedState& state) {
    state.declination_deg = estimate.declination_deg;
    state.declination_source = estimate.declination_source;
    state.location = config.location ? Eigen::Vector3d(config.location->latitude_deg, config.location->longitude_deg,
                                                       config.location->altitude_km)
                                     : Eigen::Vector3d::Constant(kNaN);
    state.location_detail = estimate.detail;
    state.expected_field_ut = estimate.expected_field_ut.value_or(kNaN);
    state.expected_inclination_deg = estimate.expected_inclination_deg.value_or(kNaN);
}

}  // namespace magcald::service
