// The client examples under examples/ (README: reading the heading from a program), run as a
// user would against the real daemon on a simulated chip on a private bus (MAGCALD_BUS): each
// prints the daemon's heading, and the turned board's new heading.
#include "status_watch_support.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>

namespace magcald::testing::examples {
namespace {

using namespace std::chrono_literals;

std::string example(const std::string& name) { return std::string(magcald::test_paths::examples_dir()) + "/" + name; }

// An exactly calibrated, noise-free simulated board held still at `heading`: the daemon's
// Heading is the board's and the same from sample to sample.
DaemonOptions calibrated_still_board(double heading) {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=20\n", {"heading " + std::to_string(heading)});
    options.env["MAGCALD_SIM_SENSOR"] = "noise_counts=0";
    return options;
}

void calibrate_exactly(DaemonFixture& f) {
    const auto exact = exact_demo_calibration();
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
}

// The number after "heading " in each line the example printed.
std::vector<double> printed_headings(const Background& program) {
    static const std::regex heading("^heading (-?[0-9.]+)");
    std::vector<double> headings;
    for (const std::string& line : program.lines()) {
        std::smatch match;
        if (std::regex_search(line, match, heading)) headings.push_back(std::stod(match[1]));
    }
    return headings;
}

// Waits until the example's last printed heading is within `tolerance` (its printed precision)
// of the daemon's Heading and near the board's `truth`.
::testing::AssertionResult prints_the_daemons_heading(const Background& program, DaemonFixture& f, double truth,
                                                      double tolerance) {
    double last = std::nan("");
    double daemon = std::nan("");
    const bool matched = eventually(
        [&] {
            const std::vector<double> headings = printed_headings(program);
            if (headings.empty()) return false;
            last = headings.back();
            daemon = f.client().get_double("Heading");
            return std::fabs(heading_difference(last, daemon)) <= tolerance &&
                   std::fabs(heading_difference(daemon, truth)) < 0.5;
        },
        20s);
    if (matched) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "printed " << last << ", the daemon's Heading " << daemon << ", the board "
                                         << truth << "\nstdout:\n" << read_text(program.out_path()) << "stderr:\n"
                                         << program.err();
}

void follows_the_board(const std::vector<std::string>& argv, double tolerance,
                       const std::map<std::string, std::string>& extra_env = {}) {
    DaemonFixture f(calibrated_still_board(30));
    calibrate_exactly(f);
    std::map<std::string, std::string> env = extra_env;
    env["MAGCALD_BUS"] = f.address();
    Background program(f.dir(), "example", argv, env);
    EXPECT_TRUE(prints_the_daemons_heading(program, f, 30, tolerance));
    f.control("heading 250");
    EXPECT_TRUE(prints_the_daemons_heading(program, f, 250, tolerance));
}

TEST(Examples, ThePythonClientPrintsTheHeadingAsItChanges) {
    follows_the_board({example("heading.py")}, 0.005 + 1e-9);  // two decimals
}

TEST(Examples, TheWatchAndJqScriptPrintsTheHeadingAsItChanges) {
    // jq rounds to two decimals (and drops trailing zeros).
    follows_the_board({example("heading-watch.sh")}, 0.005 + 1e-9, {{"MAGCALD", magcald_binary()}});
}

TEST(Examples, TheBusctlScriptPrintsTheHeadingOnceAndFollowsIt) {
    DaemonFixture f(calibrated_still_board(120));
    calibrate_exactly(f);
    const double heading = f.client().get_double("Heading");
    const CommandResult once = run_command("MAGCALD_BUS=" + shell_quote(f.address()) + " " + example("heading-busctl.sh"));
    ASSERT_EQ(once.exit_code, 0) << once.err;
    std::smatch match;
    ASSERT_TRUE(std::regex_match(once.out, match, std::regex("heading (-?[0-9.]+)\n"))) << once.out;
    // busctl prints six significant digits.
    EXPECT_NEAR(std::stod(match[1]), heading, 0.0005 + 1e-9);
    // --follow: the turned board's heading.
    follows_the_board({example("heading-busctl.sh"), "--follow"}, 0.0005 + 1e-9);
}

TEST(Examples, EachSaysWhenTheDaemonIsNotRunning) {
    TempDir dir;
    PrivateBus bus(dbus_test_config(), dir.file("dbus.log"));
    const std::string env = "MAGCALD_BUS=" + shell_quote(bus.address()) + " MAGCALD=" + shell_quote(magcald_binary());
    const CommandResult python = run_command(env + " " + example("heading.py"));
    EXPECT_NE(python.exit_code, 0);
    EXPECT_THAT(python.err, ::testing::HasSubstr("magcald is not running on the bus " + bus.address()));
    const CommandResult watch = run_command(env + " " + example("heading-watch.sh"));
    EXPECT_NE(watch.exit_code, 0);
    EXPECT_THAT(watch.err, ::testing::HasSubstr("magcald is not running on the bus " + bus.address()));
    const CommandResult busctl = run_command(env + " " + example("heading-busctl.sh"));
    EXPECT_NE(busctl.exit_code, 0);
}

}  // namespace
}  // namespace magcald::testing::examples
