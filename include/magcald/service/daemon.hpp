// `magcald run`: one sd-event loop that polls the sensor on a timer, applies the stored
// calibration and the mount rotation, and serves the result on D-Bus (see dbus_object.hpp).
// Sensor failures never end it: State tells what is wrong, reads retry with backoff, and a
// recovered or replugged device is set up again. SIGHUP reloads the config and the
// calibration (a bad new file is refused, the old one kept); SIGTERM and SIGINT end it.
#pragma once

#include <optional>
#include <string>

namespace magcald::service {

struct RunOptions {
    std::string config_path;            // empty: default_config_path(), may be missing
    std::optional<std::string> device;  // --device, overrides the config's Device=
    std::string bus = "system";         // system, session, or a D-Bus address
    bool verbose = false;               // debug lines too
};

// Runs until SIGTERM/SIGINT (returns 0) or a lost bus connection (throws Error). Throws
// magcald::Error for what stops it from starting: a bad config, no bus, the name taken.
void run_daemon(const RunOptions& options);

}  // namespace magcald::service
