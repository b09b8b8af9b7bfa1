// What `magcald status` shows, from the daemon's properties as one GetAll returned them: pure
// text, no bus (the reading is in status.cpp).
#pragma once

#include "magcald/core/bus_value.hpp"

#include <cstdint>
#include <string>

namespace magcald::cli {

// The screen: state and why, heading and true heading with the declination and its source,
// tilt (pitch and roll) when an accelerometer is there, the attitude filter when a gyroscope
// is, the calibration (method, age, expected error, file), the chip (device, address, rate),
// the accelerometer, the location and the field. `where` names the bus and the daemon's
// unique name ("the system bus, :1.42"). A property the daemon does not have (an older one)
// leaves its part out or says "unknown"; nothing here throws.
std::string status_report(const BusProperties& properties, std::uint64_t now_usec, const std::string& where);

// How long ago `then_usec` was, for a person: "just now", "45 seconds ago", "12 minutes ago",
// "5 hours ago", "3 days ago"; "in the future (is the clock right?)" for a time after now.
std::string describe_age(std::uint64_t then_usec, std::uint64_t now_usec);

// The error when nobody owns the daemon's name on `bus` (system, session or an address): what
// is not running, where, and how to start it there.
std::string not_running_message(const std::string& bus);

}  // namespace magcald::cli
