// The command-line front end: one file per subcommand under src/cli/, dispatched by app.cpp.
#pragma once

// Declared, not included: main.cpp needs only run_app, and CLI11's header alone takes 10 s to
// compile under the sanitizers (its validators are objects every unit that includes it
// builds). The files that add a subcommand include <CLI/CLI.hpp> themselves.
namespace CLI {
class App;
}  // namespace CLI

namespace magcald::cli {

// Exit codes: 0 success; 1 an error (magcald::Error, printed once as "magcald: <what>") or a
// failed verdict (selftest FAIL); kUsageExitCode for a bad command line (unknown option,
// missing or invalid value, no subcommand), which CLI11 reports naming the option.
inline constexpr int kUsageExitCode = 2;

// Runs the whole command line; returns the process exit code. Errors are printed once here.
int run_app(int argc, char** argv);

// Each subcommand adds itself to the top-level app. The callback it installs does the
// work and reports failure by throwing magcald::Error (printed by run_app, exit 1).
void add_fit_command(CLI::App& app);
void add_apply_command(CLI::App& app);
void add_read_command(CLI::App& app);
void add_selftest_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_field_command(CLI::App& app);
void add_status_command(CLI::App& app);
void add_watch_command(CLI::App& app);

}  // namespace magcald::cli
