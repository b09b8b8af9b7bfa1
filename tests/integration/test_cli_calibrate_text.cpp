// What `magcald calibrate` and the other subcommands tell a person, checked on the real binary
// (issue #24, items 5 to 8): paths refused before the first step and the rescue's advice,
// text at narrow terminal widths (help, verdict, the live status line), and command-line
// errors.
#include "calibrate_pty.hpp"
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <regex>
#include <set>

// The tests are compiled as unity units: the helpers keep to a namespace of their own.
namespace magcald::test::calibrate_text {
namespace {

using namespace std::chrono_literals;

// The subcommands `magcald --help` lists.
std::vector<std::string> subcommands() {
    const ProcessResult top = run_magcald({"--help"});
    std::vector<std::string> names;
    bool listed = false;
    for (const std::string& line : lines_of(top.out)) {
        if (line.starts_with("Subcommands:")) {
            listed = true;
        } else if (listed && line.starts_with("  ") && line.size() > 2 && line[2] != ' ') {
            names.push_back(line.substr(2, line.find(' ', 2) - 2));
        }
    }
    return names;
}

// The options of `command` that take a number, as its --help shows them ("--samples N",
// "--noise NUMBER").
std::vector<std::string> numeric_options(const std::string& command) {
    static const std::regex kNumberOption(R"(^\s+(?:-\w,)?(--[a-z0-9-]+) (N|NUMBER)\b.*)");
    std::vector<std::string> options;
    std::smatch match;
    for (const std::string& line : lines_of(run_magcald({command, "--help"}).out))
        if (std::regex_match(line, match, kNumberOption)) options.push_back(match[1]);
    return options;
}

// A usage error as every subcommand tells it: its name first, the way to its help last.
void expect_usage_error(const ProcessResult& r, const std::string& command, const std::string& first_line_start) {
    EXPECT_EQ(r.exit_code, kUsageError) << r.err;
    const std::vector<std::string> lines = lines_of(r.err);
    ASSERT_EQ(lines.size(), 2u) << r.err;
    EXPECT_TRUE(lines[0].starts_with(first_line_start)) << "wanted: " << first_line_start << "...\ngot: " << lines[0];
    EXPECT_EQ(lines[1], "Run 'magcald " + command + " --help' for its options.");
}

// Item 8: "--samples abc" said "Value abc not in range 10 to 100000" without the subcommand.
TEST(CalibrateTextOptions, EveryNumericOptionOfEverySubcommandSaysWhatIsWrongWithItsValue) {
    const std::vector<std::string> commands = subcommands();
    ASSERT_GE(commands.size(), 7u);
    int checked = 0;
    for (const std::string& command : commands) {
        for (const std::string& option : numeric_options(command)) {
            SCOPED_TRACE(command + " " + option);
            const std::string named = "magcald " + command + ": " + option;
            expect_usage_error(run_magcald({command, option, "abc"}), command, named + ": abc is not a number");
            const ProcessResult far = run_magcald({command, option, "-99999999"});
            expect_usage_error(far, command, named + ": -99999999 ");
            EXPECT_EQ(far.err.find("not a number"), std::string::npos) << far.err;
            expect_usage_error(run_magcald({command, option}), command, named + " needs a value");
            ++checked;
        }
    }
    EXPECT_GE(checked, 10) << "calibrate, read, fit, field and selftest have numbers to give";
}

TEST(CalibrateTextOptions, TheSampleCountIsANumberInItsRangeAndTheMethodOneOfTheMethods) {
    const auto samples = [](const std::string& value) { return run_magcald({"calibrate", "--samples", value}); };
    expect_usage_error(samples("abc"), "calibrate",
                       "magcald calibrate: --samples: abc is not a number (a whole number from 10 to 100000)");
    expect_usage_error(samples("5"), "calibrate",
                       "magcald calibrate: --samples: 5 is out of range (a whole number from 10 to 100000)");
    expect_usage_error(samples("12.5"), "calibrate", "magcald calibrate: --samples: 12.5 is not a whole number");
    expect_usage_error(run_magcald({"calibrate", "--method", "magneto"}), "calibrate",
                       "magcald calibrate: --method: magneto not in {seed,six-face,ellipsoid,hybrid,gravity,auto}");
    expect_usage_error(run_magcald({"fit", "--method", "seed"}), "fit", "magcald fit: --input is required");
    expect_usage_error(run_magcald({"selftest", "--address", "0x80"}), "selftest",
                       "magcald selftest: --address: 0x80 is out of range (a 7-bit address from 0x08 to 0x77)");
}

}  // namespace
}  // namespace magcald::test::calibrate_text
