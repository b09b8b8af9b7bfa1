// Connecting to a D-Bus by the name users give it: the daemon, `magcald calibrate` and the
// benchmarks all accept the same --bus values.
#pragma once

#include "magcald/service/sd_handles.hpp"

#include <string>

namespace magcald::service {

// "system", "session", or a D-Bus address such as unix:path=/run/x. Throws magcald::Error
// naming the bus and the reason when the connection cannot be made.
BusPtr connect_bus(const std::string& bus);

// "system bus", "session bus" or "bus ADDRESS", for messages.
std::string describe_bus(const std::string& bus);

}  // namespace magcald::service
