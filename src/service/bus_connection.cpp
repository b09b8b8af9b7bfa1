#include "magcald/service/bus_connection.hpp"

#include "magcald/core/error.hpp"

#include <fmt/core.h>

#include <cstdlib>
#include <cstring>

namespace magcald::service {
namespace {

std::string environment(const char* name) {
    const char* value = std::getenv(name);
    return value ? value : "";
}

// The address sd_bus_open_system/_user would use (their documented lookup), so the
// connection can be set up before it starts.
std::string address_of(const std::string& bus) {
    if (bus == "system") {
        const std::string address = environment("DBUS_SYSTEM_BUS_ADDRESS");
        return address.empty() ? "unix:path=/run/dbus/system_bus_socket" : address;
    }
    if (bus == "session") {
        std::string address = environment("DBUS_SESSION_BUS_ADDRESS");
        if (!address.empty()) return address;  // moved out, not copied
        const std::string runtime = environment("XDG_RUNTIME_DIR");
        if (runtime.empty()) throw Error("cannot find the session bus: neither DBUS_SESSION_BUS_ADDRESS nor XDG_RUNTIME_DIR is set");
        return "unix:path=" + runtime + "/bus";
    }
    return bus;
}

}  // namespace

BusPtr connect_bus(const std::string& bus, const BusOptions& options) {
    sd_bus* raw = nullptr;
    int r = sd_bus_new(&raw);
    BusPtr connection(raw);
    const std::string address = address_of(bus);
    if (r >= 0) r = sd_bus_set_address(raw, address.c_str());
    if (r >= 0) r = sd_bus_set_bus_client(raw, 1);
    if (r >= 0) r = sd_bus_negotiate_fds(raw, options.accept_fds ? 1 : 0);
    // As sd_bus_open_system does: callers are not trusted, so sd-bus checks its own
    // per-method privileges (none of ours asks for any) and the creds the bus vouches for.
    if (r >= 0 && bus == "system") r = sd_bus_set_trusted(raw, 0);
    if (r >= 0) r = sd_bus_start(raw);
    if (r < 0) throw Error(fmt::format("cannot connect to the {}: {}", describe_bus(bus), std::strerror(-r)));
    return connection;
}

std::string describe_bus(const std::string& bus) {
    return bus == "system" || bus == "session" ? bus + " bus" : "bus " + bus;
}

}  // namespace magcald::service
