// Everything the daemon shows on D-Bus, as one value, so a snapshot (GetSample, a property
// read, a PropertiesChanged signal) is always consistent.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/core/compass.hpp"

#include <cstdint>
#include <string>
#include <string_view>

namespace magcald::service {

// The State property. Text only at the D-Bus edge (state_name).
enum class SensorState {
    Starting,     // no sample yet
    Running,      // samples are coming in
    NoDevice,     // nothing at the device node or the address
    DeviceError,  // the device answers wrongly (another chip, bus errors, no data)
    Saturated,    // the chip over-ranged: the field is too strong for the gain
};

// "starting", "running", "no-device", "device-error", "saturated".
std::string_view state_name(SensorState state);

struct PublishedState {
    CompassSample sample;
    SensorState state = SensorState::Starting;
    std::string state_detail;        // words for a state other than running
    double declination_deg = 0.0;
    double sample_rate_hz = 0.0;
    bool calibrated = false;
    CalibrationMethod calibration_method = CalibrationMethod::Identity;
    std::uint64_t calibration_time_usec = 0;
    ChipModel chip = ChipModel::Hmc5883l;  // const on the bus
    std::string device;              // const on the bus
    std::uint16_t address = 0;       // const on the bus
};

}  // namespace magcald::service
