// `magcald status` and `magcald watch`: the real binary against the real daemon on a simulated
// chip on a private dbus-daemon. The heading they print is the daemon's; watch follows the
// turned board, prints JSON a strict parser takes, follows a restarted daemon and never prints
// a signal another connection sends in the daemon's name.
#include "status_watch_support.hpp"

#include "magcald/core/utc_time.hpp"
#include "magcald/service/dbus_object.hpp"
#include "magcald/sys/clock.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>

namespace magcald::testing::status_watch {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::Not;
using service::kObjectPath;

// No sensor noise: a board held still gives the same heading sample after sample, so a value
// printed a moment ago is the daemon's value now.
DaemonOptions still_board(const std::string& heading) {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=20\n", {"heading " + heading});
    options.env["MAGCALD_SIM_SENSOR"] = "noise_counts=0";
    return options;
}

CommandResult magcald(const std::string& arguments) { return run_command(shell_quote(magcald_binary()) + " " + arguments); }

// The number after "LABEL:" and spaces on the screen, or NaN.
double screen_number(const std::string& screen, const std::string& label) {
    std::smatch match;
    if (!std::regex_search(screen, match, std::regex("\n" + label + ": +([0-9.]+)")))
        return std::nan("");
    return std::stod(match[1]);
}

TEST(StatusWatch, StatusShowsTheDaemonsHeadingChipAndCalibration) {
    DaemonFixture f(still_board("120"));
    const auto exact = exact_demo_calibration();
    const std::string made = format_utc_timestamp(sys::realtime_usec() - 3 * 86400ull * 1'000'000u - 3600ull * 1'000'000u);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face", nullptr,
                                         {{"Date", made}, {"ExpectedHeadingErrorDeg", "0.25"}}),
              "");
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    const double heading = f.client().get_double("Heading");
    const CommandResult r = magcald("status --bus " + shell_quote(f.address()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    // Printed to a tenth of a degree; the exact calibration gives the board's own heading.
    EXPECT_NEAR(screen_number(r.out, "Heading"), heading, 0.05 + 1e-9) << r.out;
    EXPECT_NEAR(heading, 120.0, 0.5) << "calibrated: the simulated board's true heading";
    EXPECT_THAT(r.out, HasSubstr("magcald on the bus " + f.address() + " (:1."));
    EXPECT_THAT(r.out, HasSubstr("\nState:         running\n"));
    EXPECT_THAT(r.out, HasSubstr("\nChip:          HMC5883L at 0x1e on sim, 20 samples/s\n"));
    EXPECT_THAT(r.out, HasSubstr("\nAccelerometer: none\n"));
    EXPECT_THAT(r.out, HasSubstr("\nCalibration:   six-face, made 3 days ago (" + made + ")\n"));
    EXPECT_THAT(r.out, HasSubstr("expected heading error 0.25° RMS\n"));
    EXPECT_THAT(r.out, HasSubstr("               " + f.calibration_path() + "\n"));
    EXPECT_THAT(r.out, HasSubstr("\nTilt:          not measured (no accelerometer"));
}

TEST(StatusWatch, StatusOnAGy87ShowsPitchRollAndTheFilter) {
    DaemonOptions options = still_board("40");
    options.device = "sim:gy87";
    DaemonFixture f(options);
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    const CommandResult r = magcald("status --bus " + shell_quote(f.address()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, ::testing::ContainsRegex("\nTilt:          pitch -?[0-9.]+°, roll -?[0-9.]+° \\(steady\\)\n"));
    EXPECT_THAT(r.out, ::testing::ContainsRegex("\nGyroscope:     attitude filter [a-z-]+"));
    EXPECT_THAT(r.out, HasSubstr("\nAccelerometer: MPU6050 at 0x68\n"));
}

// The installed bus policy (mirrored by dbus-test.conf) lets anyone GetAll and receive the
// signals: status and watch work for a user with no privilege at all.
TEST(StatusWatch, AnUnprivilegedUserReadsStatusAndWatch) {
    DaemonFixture f(still_board("45"));
    const std::string as_nobody = "setpriv --reuid=nobody --regid=nogroup --clear-groups ";
    const std::string bus = " --bus " + shell_quote(f.address());
    const CommandResult status = run_command(as_nobody + shell_quote(magcald_binary()) + " status" + bus);
    ASSERT_EQ(status.exit_code, 0) << status.err;
    EXPECT_THAT(status.out, ::testing::ContainsRegex("\nHeading: +[0-9.]+° magnetic\n"));
    // The whole state, then two changes (the daemon's samples): head ends it after three lines.
    const CommandResult watch =
        run_command(as_nobody + "timeout 20 " + shell_quote(magcald_binary()) + " watch" + bus + " | head -n 3");
    EXPECT_EQ(std::count(watch.out.begin(), watch.out.end(), '\n'), 3) << watch.out << watch.err;
    EXPECT_THAT(watch.out, HasSubstr(" Chip=\"HMC5883L\" "));
    EXPECT_THAT(watch.out, HasSubstr(" TimestampUSec="));
}

TEST(StatusWatch, WithoutTheDaemonBothSayItIsNotRunningAndFail) {
    TempDir dir;
    PrivateBus bus(dbus_test_config(), dir.file("dbus.log"));
    for (const std::string command : {"status", "watch", "watch --once", "watch --json"}) {
        const CommandResult r = magcald(command + " --bus " + shell_quote(bus.address()));
        EXPECT_EQ(r.exit_code, 1) << command;
        EXPECT_EQ(r.out, "") << command;
        EXPECT_EQ(r.err, "magcald: magcald is not running on the bus " + bus.address() +
                             " (no owner of org.magcald.Magnetometer1): start it with magcald run --bus " +
                             bus.address() + "\n")
            << command;
    }
    const CommandResult nobus = magcald("status --bus unix:path=" + shell_quote(dir.file("no-bus")));
    EXPECT_EQ(nobus.exit_code, 1);
    EXPECT_THAT(nobus.err, HasSubstr("cannot connect to the bus unix:path=" + dir.file("no-bus")));
}

TEST(StatusWatch, WatchOncePrintsTheWholeStateOnceAndExits) {
    DaemonFixture f(still_board("200"));
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    const double heading = f.client().get_double("Heading");
    const CommandResult plain = magcald("watch --once --bus " + shell_quote(f.address()));
    ASSERT_EQ(plain.exit_code, 0) << plain.err;
    ASSERT_EQ(std::count(plain.out.begin(), plain.out.end(), '\n'), 1) << plain.out;
    EXPECT_THAT(plain.out, ::testing::MatchesRegex("[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9:]{8}\\.[0-9]{3}Z .*\n"));
    EXPECT_THAT(plain.out, HasSubstr(" Chip=\"HMC5883L\" "));
    EXPECT_THAT(plain.out, HasSubstr(" State=\"running\" "));
    EXPECT_THAT(plain.out, HasSubstr(" CalibrationExpectedErrorDeg=nan "));
    std::smatch match;
    ASSERT_TRUE(std::regex_search(plain.out, match, std::regex(" Heading=([0-9.]+) "))) << plain.out;
    EXPECT_NEAR(std::stod(match[1]), heading, 0.00005 + 1e-9) << "four decimals";

    TempDir dir;
    const CommandResult json = magcald("watch --once --json --bus " + shell_quote(f.address()));
    ASSERT_EQ(json.exit_code, 0) << json.err;
    write_text(dir.file("once.json"), json.out);
    std::string error;
    const auto objects = json_fields(dir.file("once.json"),
                                     {"Heading", "Chip", "CalibrationExpectedErrorDeg", "Calibrated", "Address",
                                      "RawField", "time"},
                                     &error);
    ASSERT_TRUE(objects) << error << json.out;
    ASSERT_EQ(objects->size(), 1u);
    const JsonFields& once = objects->front();
    EXPECT_EQ(std::stod(once.at("Heading")), heading) << "JSON numbers lose nothing";
    EXPECT_EQ(once.at("Chip"), "\"HMC5883L\"");
    EXPECT_EQ(once.at("CalibrationExpectedErrorDeg"), "null") << "NaN is null";
    EXPECT_EQ(once.at("Calibrated"), "false");
    EXPECT_EQ(once.at("Address"), "30");
    EXPECT_THAT(once.at("RawField"), ::testing::MatchesRegex("\\[-?[0-9]+, -?[0-9]+, -?[0-9]+\\]")) << "a struct is an array";
    EXPECT_THAT(once.at("time"), ::testing::MatchesRegex("\"[0-9T:.-]+Z\""));
}

// The last "Heading" of the JSON lines printed so far, read in C++ (Python judges them at the end).
std::optional<double> last_json_heading(const Background& watch) {
    static const std::regex heading("\"Heading\":(-?[0-9.e+-]+)[,}]");
    std::optional<double> last;
    for (const std::string& line : watch.lines()) {
        std::smatch match;
        if (std::regex_search(line, match, heading)) last = std::stod(match[1]);
    }
    return last;
}

TEST(StatusWatch, WatchJsonFollowsTheTurnedBoardInLinesAStrictParserTakes) {
    DaemonFixture f(still_board("10"));
    const auto exact = exact_demo_calibration();
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 5s));
    const double before = f.client().get_double("Heading");
    EXPECT_NEAR(heading_difference(before, 10.0), 0.0, 0.5) << "calibrated: the board's heading";
    auto watch = start_watch(f, "watch", {"--json"});
    ASSERT_TRUE(watch->wait_lines(3)) << watch->err();

    f.control("heading 190");
    // Until a printed heading is the turned board's and is the daemon's value now, to the bit.
    std::optional<double> printed_last;
    const bool followed = eventually(
        [&] {
            printed_last = last_json_heading(*watch);
            return printed_last && std::fabs(heading_difference(*printed_last, 190.0)) < 0.5 &&
                   *printed_last == f.client().get_double("Heading");
        },
        15s);
    EXPECT_TRUE(followed) << "first " << before << ", last printed " << printed_last.value_or(std::nan("")) << ", the daemon's "
                          << f.client().get_double("Heading") << "\n" << read_text(watch->out_path());
    std::string error;
    const auto objects = json_fields(watch->out_path(), {"Heading", "Chip", "time"}, &error);
    ASSERT_TRUE(objects) << error;
    ASSERT_GE(objects->size(), 3u);
    const std::vector<double> headings = json_numbers(*objects, "Heading");
    ASSERT_FALSE(headings.empty());
    EXPECT_EQ(headings.front(), before) << "the first line is the state when it started";
    if (followed) {
        EXPECT_EQ(headings.back(), *printed_last) << "Python reads the same number";
    }
    // The first line is the whole state, the others the changes only, each with its time.
    EXPECT_EQ(objects->front().at("Chip"), "\"HMC5883L\"");
    EXPECT_EQ(objects->back().at("Chip"), "null") << "an unchanged property is not repeated";
    for (const JsonFields& object : *objects) EXPECT_NE(object.at("time"), "null");
    EXPECT_EQ(watch->err(), "");
}

// Another connection sends a PropertiesChanged on the daemon's path and interface: a client that
// matches on path and interface alone receives it (so the bus delivers it), watch does not print it.
TEST(StatusWatch, WatchNeverPrintsASignalFromAnotherConnection) {
    DaemonFixture f(still_board("70"));
    auto watch = start_watch(f, "watch", {"--json"});
    auto plain = start_watch(f, "plain", {});
    ASSERT_TRUE(watch->wait_lines(2)) << watch->err();
    ASSERT_TRUE(plain->wait_lines(2)) << plain->err();

    Client naive(f.address());
    bool impostor_seen = false;
    sd_bus_slot* raw = nullptr;
    ASSERT_GE(sd_bus_match_signal(
                  naive.bus(), &raw, nullptr, kObjectPath, "org.freedesktop.DBus.Properties", "PropertiesChanged",
                  [](sd_bus_message* m, void* seen, sd_bus_error*) {
                      // The impostor's signal is the one with State "impostor".
                      const char* interface = nullptr;
                      if (sd_bus_message_read(m, "s", &interface) < 0) return 0;
                      if (sd_bus_message_enter_container(m, 'a', "{sv}") <= 0) return 0;
                      while (sd_bus_message_enter_container(m, 'e', "sv") > 0) {
                          const char* name = nullptr;
                          const char* text = nullptr;
                          if (sd_bus_message_read(m, "s", &name) < 0) return 0;
                          if (std::string(name) == "State" && sd_bus_message_read(m, "v", "s", &text) >= 0 && text &&
                              std::string(text) == "impostor")
                              *static_cast<bool*>(seen) = true;
                          else if (sd_bus_message_skip(m, "v") < 0)
                              return 0;
                          sd_bus_message_exit_container(m);
                      }
                      return 0;
                  },
                  &impostor_seen),
              0);
    const service::SlotPtr slot(raw);

    const CommandResult emitted =
        run_command(f.busctl() + " emit " + kObjectPath + " org.freedesktop.DBus.Properties PropertiesChanged " +
                    "'sa{sv}as' org.magcald.Magnetometer1 2 Heading d 999.5 State s impostor 0");
    ASSERT_EQ(emitted.exit_code, 0) << emitted.err;
    ASSERT_TRUE(eventually(
        [&] {
            while (sd_bus_process(naive.bus(), nullptr) > 0) {
            }
            return impostor_seen;
        },
        10s))
        << "the bus did not deliver the impostor's signal to a client matching on path and interface";
    // Delivered to every subscriber at once: lines the daemon's samples bring after it come after it.
    const std::size_t json_seen = watch->lines().size();
    const std::size_t plain_seen = plain->lines().size();
    ASSERT_TRUE(watch->wait_lines(json_seen + 3)) << watch->err();
    ASSERT_TRUE(plain->wait_lines(plain_seen + 3)) << plain->err();
    for (const auto* program : {watch.get(), plain.get()}) {
        const std::string out = read_text(program->out_path());
        EXPECT_THAT(out, Not(HasSubstr("impostor")));
        EXPECT_THAT(out, Not(HasSubstr("999.5")));
    }
}

TEST(StatusWatch, WatchSaysWhenTheDaemonLeavesAndFollowsItsRestart) {
    DaemonFixture f(still_board("300"));
    auto watch = start_watch(f, "watch", {});
    ASSERT_TRUE(watch->wait_lines(2)) << watch->err();
    EXPECT_EQ(f.stop(), 0);
    ASSERT_TRUE(watch->wait_err("magcald watch: magcald left the bus " + f.address() +
                                " (org.magcald.Magnetometer1 has no owner): waiting for it to come back"))
        << watch->err();
    EXPECT_TRUE(watch->process().running()) << "it waits for the daemon";
    const std::size_t before_restart = watch->lines().size();

    f.start();
    ASSERT_TRUE(watch->wait_err("magcald watch: magcald is back (restarted, now :1.")) << watch->err();
    // The new daemon's whole state, then its changes.
    ASSERT_TRUE(watch->wait_lines(before_restart + 3)) << watch->err();
    const std::vector<std::string> lines = watch->lines();
    EXPECT_THAT(lines[before_restart], HasSubstr(" Chip=\"HMC5883L\" ")) << "the whole state first";
    EXPECT_THAT(lines[before_restart + 2], HasSubstr(" TimestampUSec=")) << "then the new daemon's samples";
    EXPECT_THAT(lines[before_restart + 2], Not(HasSubstr(" Device="))) << "a constant is not repeated";
}

}  // namespace
}  // namespace magcald::testing::status_watch
