// `magcald run`: the daemon (src/service/daemon.cpp), and `magcald introspect`
// that prints the D-Bus interface XML from the real vtable (used at build time).
#include "magcald/cli/commands.hpp"
#include "magcald/service/daemon.hpp"
#include "magcald/service/config.hpp"
#include "magcald/service/dbus_object.hpp"

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <cstdio>
#include <memory>

namespace magcald::cli {

void add_run_command(CLI::App& app) {
    auto options = std::make_shared<service::RunOptions>();
    auto* run = app.add_subcommand("run", "Run the compass daemon: poll the sensor, serve org.magcald.Magnetometer1 on D-Bus");
    run->add_option("--config", options->config_path,
                    fmt::format("Config file (default {}; missing is fine there)", service::default_config_path()));
    run->add_option_function<std::string>(
        "--device", [options](const std::string& device) { options->device = device; },
        "I2C device node, or sim for the simulated HMC5883L (overrides Device= in the config)");
    run->add_option("--bus", options->bus, "system, session, or a D-Bus address like unix:path=/run/x")
        ->default_val("system");
    run->add_flag("--verbose", options->verbose, "Log debug lines too");
    run->callback([options] { service::run_daemon(*options); });

    // Listed in the help: the build uses it, and so can a user writing a client.
    auto* introspect = app.add_subcommand("introspect", "Print the D-Bus interface of the daemon (org.magcald.Magnetometer1) as introspection XML");
    introspect->callback([] { fmt::print("{}", service::DbusObject::introspection_xml()); });
}

}  // namespace magcald::cli
