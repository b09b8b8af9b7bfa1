#include "magcald/cli/commands.hpp"
#include "magcald/core/error.hpp"

#include <fmt/core.h>

#include <cstdio>

namespace magcald::cli {

int run_app(int argc, char** argv) {
    CLI::App app{"magcald: a calibrated HMC5883L compass daemon and its tools", "magcald"};
    app.set_version_flag("--version", MAGCALD_VERSION);
    app.require_subcommand(1);
    app.fallthrough(false);

    add_fit_command(app);
    add_apply_command(app);
    add_read_command(app);
    add_selftest_command(app);
    add_run_command(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const Error& e) {
        fmt::print(stderr, "magcald: {}\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace magcald::cli
