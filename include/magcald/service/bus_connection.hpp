// Connecting to a D-Bus by the name users give it: the daemon, `magcald calibrate` and the
// benchmarks all accept the same --bus values.
#pragma once

#include "magcald/service/sd_handles.hpp"

#include <string>

namespace magcald::service {

struct BusOptions {
    // Whether file descriptors may arrive with messages. The daemon takes none: a connection
    // that does not negotiate them cannot be sent any (the bus refuses such a message to the
    // sender), so no caller can make the daemon hold descriptors.
    bool accept_fds = true;
};

// "system", "session", or a D-Bus address such as unix:path=/run/x. Throws magcald::Error
// naming the bus and the reason when the connection cannot be made.
BusPtr connect_bus(const std::string& bus, const BusOptions& options = {});

// "system bus", "session bus" or "bus ADDRESS", for messages.
std::string describe_bus(const std::string& bus);

}  // namespace magcald::service
