#include "magcald/service/bus_connection.hpp"

#include "magcald/core/error.hpp"

#include <fmt/core.h>

#include <cstring>

namespace magcald::service {

BusPtr connect_bus(const std::string& bus) {
    sd_bus* raw = nullptr;
    int r = 0;
    if (bus == "system") {
        r = sd_bus_open_system(&raw);
    } else if (bus == "session") {
        r = sd_bus_open_user(&raw);
    } else {
        r = sd_bus_new(&raw);
        if (r >= 0) r = sd_bus_set_address(raw, bus.c_str());
        if (r >= 0) r = sd_bus_set_bus_client(raw, 1);
        if (r >= 0) r = sd_bus_start(raw);
    }
    BusPtr connection(raw);
    if (r < 0) throw Error(fmt::format("cannot connect to the {}: {}", describe_bus(bus), std::strerror(-r)));
    return connection;
}

std::string describe_bus(const std::string& bus) {
    return bus == "system" || bus == "session" ? bus + " bus" : "bus " + bus;
}

}  // namespace magcald::service
