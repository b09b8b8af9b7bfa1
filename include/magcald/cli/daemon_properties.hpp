// The daemon's properties as a client reads them over sd-bus, for `magcald status` and `magcald
// watch`: who owns the name now (its unique name), GetAll in one round trip, and the a{sv} of a
// reply or a PropertiesChanged read into BusProperties whatever the values' types.
#pragma once

#include "magcald/core/bus_value.hpp"

#include <systemd/sd-bus.h>

#include <optional>
#include <string>

namespace magcald::cli {

// The unique name (":1.42") owning org.magcald.Magnetometer1 on `bus`; nullopt when nobody
// does. Throws magcald::Error when the bus cannot be asked.
std::optional<std::string> daemon_owner(sd_bus* bus);

// org.freedesktop.DBus.Properties.GetAll of the daemon's interface, sent to `destination` (the
// owner's unique name, so the answer comes from the daemon the caller follows). Throws
// magcald::Error with the bus's reason.
BusProperties get_all_properties(sd_bus* bus, const std::string& destination);

// Reads an a{sv} at the message's read position. Values of a type BusValue has no slot for (an
// array, a nested struct) are skipped and given as the text "<unsupported SIGNATURE>". Throws
// magcald::Error when the message is not an a{sv} there.
BusProperties read_property_dict(sd_bus_message* message);

}  // namespace magcald::cli
