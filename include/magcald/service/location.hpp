// What the daemon's location gives it: the declination it adds to the heading and the field it
// expects, from the World Magnetic Model for a date. Pure (the model is loaded, and the date
// read, by the daemon): the fallbacks are tested without files or clocks.
//
// How the declination is chosen:
//   - no [Location]:                         Declination= from the config (default 0);
//   - a location, Declination= a number:     that number; the model still gives the expected field;
//   - a location, Declination=auto (default): the model's for the date; when the model is
//     unavailable (no file, a bad file, a date outside its validity, a geographic pole) 0, with
//     a warning (LocationEstimate::warning, shown in StateDetail while running).
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/disturbance.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/core/wmm.hpp"
#include "magcald/service/config.hpp"
#include "magcald/service/published_state.hpp"

#include <optional>
#include <string>

namespace magcald::service {

// The loaded coefficient file, or why there is none.
struct WmmSource {
    std::optional<WmmModel> model;
    std::string path;     // the file it was read from
    std::string problem;  // why there is no model; empty when there is one
};

struct LocationEstimate {
    double declination_deg = 0.0;
    DeclinationSource declination_source = DeclinationSource::Config;
    std::optional<double> expected_field_ut;         // the model's total intensity, uT
    std::optional<double> expected_inclination_deg;  // the model's inclination, down positive
    std::string detail;   // for LocationDetail and the log; empty without a location
    std::string warning;  // non-empty when the declination is a fallback (StateDetail while running)
};

// The estimate for `config` on the UTC date `today` (the model evaluated once, at 00:00 UTC
// of that date, as `magcald field` does). Never throws: what the model cannot give is said in
// detail/warning.
LocationEstimate estimate_location(const DaemonConfig& config, const WmmSource& wmm, const UtcDate& today);

// What the disturbance monitor compares the field with: the model's strength and inclination
// when known; else the calibration's mean field (Quality::mean_field_ut, if the file has it).
// Nothing while uncalibrated (an identity calibration): the raw field's strength swings with
// the hard iron as the sensor turns and says nothing about disturbances.
FieldReference disturbance_reference(const LocationEstimate& estimate, const Calibration& calibration);

// Fills the PublishedState members the estimate (and the config's location) describes.
void publish_location(const LocationEstimate& estimate, const DaemonConfig& config, PublishedState& state);

}  // namespace magcald::service
