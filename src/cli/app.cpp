#include "magcald/cli/commands.hpp"
#include "magcald/cli/plain_help.hpp"
#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace magcald::cli {

int run_app(int argc, char** argv) {
    CLI::App app{"magcald: a calibrated HMC5883L compass daemon and its tools", "magcald"};
    app.set_version_flag("--version", MAGCALD_VERSION);
    app.require_subcommand(1);
    app.fallthrough(false);
    // Before the subcommands are added: each copies its parent's formatter.
    app.formatter(std::make_shared<PlainFormatter>());

    add_fit_command(app);
    add_apply_command(app);
    add_read_command(app);
    add_selftest_command(app);
    add_run_command(app);
    add_calibrate_command(app);
    add_field_command(app);
    add_status_command(app);
    add_watch_command(app);

    // Bare `magcald`: the overview of subcommands, but as a failure (nothing was done).
    if (argc <= 1) {
        std::cerr << app.help();
        return kUsageExitCode;
    }
    // CLI11 would only say "A subcommand is required" for a misspelt one: name it.
    std::string command;  // the subcommand the arguments are for, once known
    if (const std::string first = argv[1]; !first.starts_with('-')) {
        std::vector<std::string> names;
        for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
        if (std::find(names.begin(), names.end(), first) == names.end()) {
            fmt::print(stderr, "unknown subcommand '{}' (one of {})\nRun with --help for more information.\n", first,
                       fmt::join(names, ", "));
            return kUsageExitCode;
        }
        command = first;
        // CLI11 would report a misspelt option as "not expected", or as a missing required one.
        const std::vector<std::string> args(argv + 2, argv + argc);
        if (const auto message = unknown_option_message(*app.get_subcommand(first), args)) {
            fmt::print(stderr, "{}\n", *message);
            return kUsageExitCode;
        }
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help / --version (0), a failed verdict already printed (RuntimeError, its own code),
        // or a usage error: named with its subcommand, as a misspelt option is; the exit code
        // is kUsageExitCode.
        const bool usage_error = e.get_exit_code() != 0 && e.get_name() != "RuntimeError";
        if (usage_error && !command.empty()) {
            fmt::print(stderr, "{}\n", usage_error_message(command, plain_parse_error(e)));
            return kUsageExitCode;
        }
        const int code = app.exit(e);
        return usage_error ? kUsageExitCode : code;
    } catch (const Error& e) {
        fmt::print(stderr, "magcald: {}\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace magcald::cli
