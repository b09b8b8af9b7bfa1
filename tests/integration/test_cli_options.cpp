// The command line itself: help, usage errors and their exit codes.
#include "cli_process.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace magcald::test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(CliOptions, NoSubcommandPrintsHelpAndFails) {
    const ProcessResult r = run_magcald({});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("Usage: magcald [OPTIONS] SUBCOMMAND"));
    for (const char* command : {"fit", "apply", "read", "selftest"}) EXPECT_THAT(r.err, HasSubstr(command));
}

TEST(CliOptions, HelpOfEverySubcommandNamesItsOptions) {
    const std::vector<std::pair<std::string, std::vector<std::string>>> expected{
        {"fit", {"--method", "--input", "--output", "--gain", "--keep-backup"}},
        {"apply", {"--calibration", "--input", "--output"}},
        {"read", {"--device", "--address", "--count", "--interval-ms", "--calibration", "--gain"}},
        {"selftest", {"--device", "--address"}},
        {"field", {"--latitude", "--longitude", "--altitude-km", "--date", "--model", "--allow-outside-validity"}},
    };
    for (const auto& [command, options] : expected) {
        const ProcessResult r = run_magcald({command, "--help"});
        EXPECT_EQ(r.exit_code, 0) << command;
        EXPECT_THAT(r.out, HasSubstr("Usage: magcald " + command)) << command;
        for (const std::string& option : options) EXPECT_THAT(r.out, HasSubstr(option)) << command;
    }
}

TEST(CliOptions, TopLevelHelpAndVersionSucceed) {
    EXPECT_EQ(run_magcald({"--help"}).exit_code, 0);
    const ProcessResult version = run_magcald({"--version"});
    EXPECT_EQ(version.exit_code, 0);
    EXPECT_THAT(version.out, HasSubstr(MAGCALD_VERSION));
}

TEST(CliOptions, UnknownSubcommandIsAUsageError) {
    const ProcessResult r = run_magcald({"calibrat"});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("calibrat"));
}

TEST(CliOptions, UnknownOptionIsNamed) {
    const ProcessResult r = run_magcald({"apply", "--calibration", "c", "--input", "i", "--frobnicate"});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("--frobnicate"));
}

TEST(CliOptions, MissingRequiredOptionIsNamed) {
    const ProcessResult r = run_magcald({"fit", "--method", "seed", "--input", "samples.csv"});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("--output is required"));
}

TEST(CliOptions, MissingValueIsNamed) {
    const ProcessResult r = run_magcald({"read", "--device"});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("--device"));
}

TEST(CliOptions, UnknownMethodListsTheChoices) {
    const ProcessResult r = run_magcald({"fit", "--method", "magneto", "--input", "i", "--output", "o"});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("--method: magneto not in {seed,six-face,ellipsoid,hybrid,gravity,auto}"));
}

TEST(CliOptions, GainMustBeSomeChipsGain) {
    const ProcessResult r = run_magcald({"fit", "--method", "seed", "--input", "i", "--output", "o", "--gain", "1000"});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("--gain: 1000 LSB/gauss is no chip's gain (HMC5883L: 1370 1090 820 660 440 390 330 230; QMC5883L: 12000 3000)"));
    EXPECT_THAT(run_magcald({"read", "--device", "sim", "--gain", "lots"}).err, HasSubstr("--gain: lots is not a number"));
}

TEST(CliOptions, AddressAndCountAreChecked) {
    const ProcessResult address = run_magcald({"read", "--device", "sim", "--address", "0x80"});
    EXPECT_EQ(address.exit_code, kUsageError);
    EXPECT_THAT(address.err, HasSubstr("--address"));
    const ProcessResult count = run_magcald({"read", "--device", "sim", "--count", "-1"});
    EXPECT_EQ(count.exit_code, kUsageError);
    EXPECT_THAT(count.err, HasSubstr("--count"));
    EXPECT_THAT(run_magcald({"read", "--device", "sim", "--count", "two"}).err, HasSubstr("--count"));
}

TEST(CliOptions, UsageErrorsDoNotPrintAMagcaldErrorLine) {
    // Usage errors come from CLI11 once; "magcald: ..." lines are for errors while working.
    EXPECT_THAT(run_magcald({"fit", "--method", "seed"}).err, Not(HasSubstr("magcald: ")));
}

// Help is for people: no CLI11 type jargon, and every subcommand listed.
TEST(CliOptions, HelpIsInPlainWords) {
    const ProcessResult top = run_magcald({"--help"});
    for (const char* command : {"fit", "apply", "read", "selftest", "run", "calibrate", "field", "introspect", "status",
                                "watch"})
        EXPECT_THAT(top.out, HasSubstr(std::string("\n  ") + command + " ")) << command;
    for (const char* command : {"fit", "apply", "read", "selftest", "run", "calibrate", "field", "status", "watch"}) {
        const ProcessResult r = run_magcald({command, "--help"});
        for (const char* jargon : {"ENUM", "FLOAT", "INT:", "->", "OR {", "LSB_PER_GAUSS", "REQUIRED", "Needs:"})
            EXPECT_THAT(r.out, Not(HasSubstr(jargon))) << command << " --help shows " << jargon;
    }
    EXPECT_THAT(run_magcald({"read", "--help"}).out, HasSubstr("--count N (default 10)"));
    EXPECT_THAT(run_magcald({"fit", "--help"}).out, HasSubstr("--latitude NUMBER (needs --longitude)"));
}

// A misspelt option used to come out as "--method is required" or "arguments were not expected".
TEST(CliOptions, AMisspeltOptionIsAnsweredWithTheOneMeant) {
    const ProcessResult typo = run_magcald({"fit", "--methd", "seed", "--input", "i", "--output", "o"});
    EXPECT_EQ(typo.exit_code, kUsageError);
    EXPECT_THAT(typo.err, HasSubstr("magcald fit: there is no option --methd; did you mean --method?"));
    const ProcessResult prefix = run_magcald({"read", "--device", "sim", "--calib=c.conf"});
    EXPECT_EQ(prefix.exit_code, kUsageError);
    EXPECT_THAT(prefix.err, HasSubstr("did you mean --calibration?"));
    const ProcessResult unrelated = run_magcald({"read", "--device", "sim", "--frobnicate"});
    EXPECT_EQ(unrelated.exit_code, kUsageError);
    EXPECT_THAT(unrelated.err, HasSubstr("there is no option --frobnicate"));
    EXPECT_THAT(unrelated.err, Not(HasSubstr("did you mean")));
}

// Usage errors exit 2 everywhere, before anything is asked or opened.
TEST(CliOptions, ABadCalibrateSampleCountIsAUsageError) {
    const ProcessResult r = run_magcald({"calibrate", "--device", "sim", "--samples", "-5"});
    EXPECT_EQ(r.exit_code, kUsageError);
    EXPECT_THAT(r.err, HasSubstr("--samples"));
}

}  // namespace
}  // namespace magcald::test
