// Everything the daemon shows on D-Bus, as one value, so a snapshot (GetSample, a property
// read, a PropertiesChanged signal) is always consistent.
#pragma once

#include "magcald/core/accel_model.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/core/compass.hpp"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

namespace magcald::service {

// The State property. Text only at the D-Bus edge (state_name).
enum class SensorState {
    Starting,     // no sample yet
    Running,      // samples are coming in
    Disturbed,    // samples are coming in, but the field is not the Earth's (a magnet, a motor, steel
                  // nearby): its strength or inclination departs from the expected for a while.
                  // The heading is still published. NoDevice, DeviceError and Saturated take
                  // precedence (they have no valid field to judge).
    NoDevice,     // nothing at the device node or the address
    DeviceError,  // the device answers wrongly (another chip, bus errors, no data)
    Saturated,    // the chip over-ranged: the field is too strong for the gain
};

// "starting", "running", "disturbed", "no-device", "device-error", "saturated".
std::string_view state_name(SensorState state);

// Where the Declination property comes from.
enum class DeclinationSource {
    Config,    // [Compass] Declination= a number (or no location: the default 0)
    Model,     // Declination=auto: the World Magnetic Model for today at the location
    Fallback,  // Declination=auto, but the model is unavailable (no file, a bad file, a date
               // outside its validity): 0, with a warning in StateDetail and LocationDetail
};

// "config", "model", "fallback".
std::string_view declination_source_name(DeclinationSource source);

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct PublishedState {
    CompassSample sample;
    SensorState state = SensorState::Starting;
    std::string state_detail;        // words for a state other than running (or a running warning)
    double declination_deg = 0.0;
    // What the location gives (location.hpp); NaN where it is not known.
    DeclinationSource declination_source = DeclinationSource::Config;
    Eigen::Vector3d location = Eigen::Vector3d::Constant(kNaN);  // latitude, longitude (deg), altitude (km)
    std::string location_detail;     // where the declination and the expected field come from, in words
    double expected_field_ut = kNaN;
    double expected_inclination_deg = kNaN;
    // 100 (FieldStrength - expected) / expected of the last sample; NaN when nothing is expected.
    double disturbance_percent = kNaN;
    double sample_rate_hz = 0.0;
    bool calibrated = false;
    CalibrationMethod calibration_method = CalibrationMethod::Identity;
    std::uint64_t calibration_time_usec = 0;
    // The applied calibration's ExpectedHeadingErrorDeg; NaN when uncalibrated or not estimated.
    double calibration_expected_error_deg = kNaN;
    std::string calibration_path;    // the config's CalibrationPath=: read, and written by SetCalibration
    std::optional<ChipModel> chip;   // the chip found (Chip=auto: none before the first probe)
    std::string device;              // const on the bus
    std::uint16_t address = 0;       // of the chip found (or configured); 0 before
    std::uint64_t reinitialisations = 0;  // configuration read-backs that found the chip reset
    // The accelerometer (accel_supervisor.hpp): the chip found, and the tilt's state in words:
    // "none" (no accelerometer: the heading assumes a level body), "steady", "holding", "unknown"
    // (tilt_monitor.hpp), with why in tilt_detail.
    std::optional<AccelModel> accel_chip;
    std::uint16_t accel_address = 0;
    std::string tilt_state = "none";
    std::string tilt_detail;
    // The gyroscope and the attitude filter: "none" without one, else attitude_filter.hpp's words.
    std::string filter_state = "none";
    std::string filter_detail;
    std::array<double, 4> attitude{kNaN, kNaN, kNaN, kNaN};  // w x y z, body (FLU) -> local level (NWU)
    double rate_of_turn_dps = kNaN;                           // + to starboard
    Eigen::Vector3d gyro_bias_dps = Eigen::Vector3d::Constant(kNaN);
    double gyro_temperature_c = kNaN;
    std::uint64_t fifo_overflows = 0;
};

}  // namespace magcald::service
