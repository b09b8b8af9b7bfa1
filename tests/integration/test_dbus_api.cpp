// The D-Bus API of the real daemon on a private bus that mirrors the system bus policy:
// every property and method, with busctl and with an sd-bus client.
#include "dbus_harness.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/service/dbus_object.hpp"
#include "test_paths.hpp"

#include <fmt/core.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <thread>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

std::uint64_t realtime_usec() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

CommandResult busctl_get(const DaemonFixture& f, const std::string& property) {
    return run_command(f.busctl() + " get-property " + kObject + " " + property);
}

// Headings of `count` distinct samples (by timestamp), via GetSample.
std::vector<double> sample_headings(Client& client, int count) {
    std::vector<double> headings;
    std::uint64_t last = 0;
    eventually(
        [&] {
            const auto s = client.get_sample();
            if (s.timestamp_usec != last) {
                headings.push_back(s.heading);
                last = s.timestamp_usec;
            }
            return static_cast<int>(headings.size()) >= count;
        },
        10s);
    return headings;
}

TEST(DbusApi, EveryPropertyReadsWithBusctl) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=30\n[Compass]\nDeclination=4.5\n"));
    const std::map<std::string, std::string> expected{
        {"Chip", "s \"HMC5883L\""},      {"Device", "s \"sim\""},          {"Address", "q 30"},
        {"State", "s \"running\""},      {"SampleRate", "d 30"},           {"Declination", "d 4.5"},
        {"Calibrated", "b false"},       {"CalibrationMethod", "s \"identity\""},
        {"CalibrationTimeUSec", "t 0"},  {"StateDetail", "s \"\""}};
    for (const auto& [property, value] : expected) {
        const auto r = busctl_get(f, property);
        EXPECT_EQ(r.exit_code, 0) << property << ": " << r.err;
        EXPECT_EQ(r.out, value + "\n") << property;
    }
    EXPECT_TRUE(std::isnan(f.client().get_double("CalibrationExpectedErrorDeg"))) << "uncalibrated: unknown, not 0";
    EXPECT_EQ(busctl_get(f, "CalibrationPath").out, "s \"" + f.calibration_path() + "\"\n")
        << "the file it reads and SetCalibration writes";
    for (const std::string property : {"Heading", "TrueHeading", "FieldStrength"}) {
        const auto r = busctl_get(f, property);
        ASSERT_EQ(r.exit_code, 0) << property << ": " << r.err;
        ASSERT_THAT(r.out, ::testing::StartsWith("d ")) << property;
        EXPECT_TRUE(std::isfinite(std::stod(r.out.substr(2)))) << property << " " << r.out;
    }
    EXPECT_THAT(busctl_get(f, "Field").out, ::testing::MatchesRegex("\\(ddd\\) [-0-9.e]+ [-0-9.e]+ [-0-9.e]+\n"));
    EXPECT_THAT(busctl_get(f, "RawField").out, ::testing::MatchesRegex("\\(nnn\\) -?[0-9]+ -?[0-9]+ -?[0-9]+\n"));
    const auto ts = busctl_get(f, "TimestampUSec");
    ASSERT_THAT(ts.out, ::testing::StartsWith("t "));
    const auto usec = std::stoull(ts.out.substr(2));
    EXPECT_LT(realtime_usec() - usec, 2'000'000u) << "TimestampUSec is CLOCK_REALTIME of a recent sample";

    // True heading is the magnetic heading plus the declination, from the same snapshot.
    const auto s = f.client().get_sample();
    EXPECT_NEAR(heading_difference(s.true_heading, s.heading), 4.5, 1e-9);
}

TEST(DbusApi, IntrospectionShowsTheInstalledInterface) {
    DaemonFixture f;
    const auto r = run_command(f.busctl() + " introspect --xml-interface org.magcald.Magnetometer1 /org/magcald/Magnetometer1");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string xml = read_text(magcald::test_paths::interface_xml());
    ASSERT_FALSE(xml.empty()) << "the build generates " << magcald::test_paths::interface_xml();
    for (const std::string member :
         {"Heading", "TrueHeading", "Declination", "Field", "FieldStrength", "RawField", "TimestampUSec",
          "SampleRate", "State", "Calibrated", "CalibrationMethod", "CalibrationTimeUSec", "Chip", "Device",
          "Address", "GetSample", "ReadRaw", "ReloadCalibration", "SetCalibration", "DeclinationSource", "Location",
          "LocationDetail", "ExpectedFieldStrength", "ExpectedInclination", "Inclination", "Disturbance",
          "CalibrationExpectedErrorDeg", "CalibrationPath", "Reinitialisations"}) {
        EXPECT_THAT(r.out, HasSubstr("name=\"" + member + "\"")) << member;
        EXPECT_THAT(xml, HasSubstr("name=\"" + member + "\"")) << member;
        EXPECT_THAT(xml, HasSubstr("<!-- " + member + ": ")) << member << " is documented";
    }
    // Const properties are annotated const, live and in the file.
    EXPECT_THAT(r.out, HasSubstr("<property name=\"Device\" type=\"s\" access=\"read\">\n   <annotation "
                                 "name=\"org.freedesktop.DBus.Property.EmitsChangedSignal\" value=\"const\"/>"));
    // Chip and Address follow a board swap: announced, not const.
    EXPECT_THAT(r.out, HasSubstr("<property name=\"Chip\" type=\"s\" access=\"read\">\n  </property>"));
    EXPECT_THAT(xml, HasSubstr("<property name=\"Device\" type=\"s\" access=\"read\">\n   <annotation "
                               "name=\"org.freedesktop.DBus.Property.EmitsChangedSignal\" value=\"const\"/>"));
}

TEST(DbusApi, GetSampleIsOneConsistentSnapshot) {
    DaemonFixture f(sim_options("[Compass]\nDeclination=-10\n"));
    std::uint64_t previous = 0;
    for (int i = 0; i < 20; ++i) {
        const auto s = f.client().get_sample();
        ASSERT_TRUE(s.field.allFinite());
        double expected = std::atan2(s.field.y(), s.field.x()) * 180.0 / M_PI;
        if (expected < 0) expected += 360.0;
        EXPECT_NEAR(heading_difference(s.heading, expected), 0.0, 1e-9) << "heading from this very field";
        EXPECT_GE(s.heading, 0.0);
        EXPECT_LT(s.heading, 360.0);
        EXPECT_NEAR(heading_difference(s.true_heading, s.heading), -10.0, 1e-9);
        EXPECT_GE(s.timestamp_usec, previous);
        previous = s.timestamp_usec;
    }
    const auto s = f.client().get_sample();
    EXPECT_LT(realtime_usec() - s.timestamp_usec, 2'000'000u);
    // FieldStrength is |Field| of the same sample: both read between two equal TimestampUSec.
    ASSERT_TRUE(eventually(
        [&] {
            const std::uint64_t before = f.client().get_sample().timestamp_usec;
            const double strength = f.client().get_double("FieldStrength");
            const Eigen::Vector3d field = f.client().get_field();
            if (f.client().get_sample().timestamp_usec != before) return false;  // a sample came in between
            EXPECT_NEAR(strength, field.norm(), 1e-12 * field.norm());
            return true;
        },
        10s));
}

TEST(DbusApi, HeadingMatchesTheSimulatorWithinHalfADegreeOnceCalibrated) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n[Compass]\nDeclination=2\n", {"heading 0"}));
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    ASSERT_TRUE(f.client().get_bool("Calibrated"));
    for (double truth : {30.0, 120.0, 200.0, 315.0}) {
        f.control(fmt::format("heading {}", truth));
        // Let the new pose reach the daemon, then average out the sensor noise (2 counts).
        ASSERT_TRUE(eventually([&] { return std::abs(heading_difference(f.client().get_double("Heading"), truth)) < 3; }, 5s));
        const double heading = mean_heading(sample_headings(f.client(), 40));
        EXPECT_NEAR(heading_difference(heading, truth), 0.0, 0.5) << "truth " << truth;
        // TrueHeading is that sample's Heading plus the 2 degrees of Declination, exactly.
        const auto sample = f.client().get_sample();
        EXPECT_NEAR(heading_difference(sample.true_heading, sample.heading), 2.0, 1e-9) << "truth " << truth;
    }
    // Uncalibrated, the demo sensor's hard iron pulls the heading well off.
    f.control("heading 120");
    ASSERT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "identity"), "");
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 10s));
    EXPECT_GT(std::abs(heading_difference(mean_heading(sample_headings(f.client(), 20)), 120)), 1.0);
}

TEST(DbusApi, ReadRawRepliesWithFreshRawSamples) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n"));
    std::vector<std::array<std::int16_t, 3>> samples;
    const auto start = realtime_usec();
    ASSERT_EQ(f.client().read_raw(30, &samples), "");
    ASSERT_EQ(samples.size(), 30u);
    EXPECT_GT(realtime_usec() - start, 300'000u) << "30 samples at 75 Hz take about 0.4 s: they are fresh";
    for (const auto& s : samples)
        for (auto c : s) EXPECT_LT(std::abs(c), 2048);
    // The sim turns: the raw field changes over the call.
    EXPECT_NE(samples.front(), samples.back());
    // busctl too.
    const auto r = run_command(f.busctl() + " call " + kObject + " ReadRaw u 3");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, ::testing::MatchesRegex("a\\(nnn\\) 3( -?[0-9]+){9}\n"));
}

TEST(DbusApi, InvalidArgumentsAreRefusedWithTheReasonAndChangeNothing) {
    DaemonFixture f;
    const std::vector<double> identity{1, 0, 0, 0, 1, 0, 0, 0, 1};
    struct Case {
        std::vector<double> matrix, offset;
        std::string method, reason;
    };
    const double nan = std::nan("");
    const std::vector<Case> cases{
        {{1, 0, 0, 0, 1, 0, 0, 0}, {0, 0, 0}, "six-face", "9 numbers"},
        {identity, {0, 0}, "six-face", "3 numbers"},
        {{1, 0, 0, 0, nan, 0, 0, 0, 1}, {0, 0, 0}, "six-face", ""},
        {identity, {0, INFINITY, 0}, "six-face", ""},
        {{1, 2, 3, 2, 4, 6, 0, 0, 1}, {0, 0, 0}, "six-face", ""},  // singular
        {identity, {0, 0, 0}, "six\nface", "method"},
        {identity, {0, 0, 0}, "", "method"},
    };
    for (const auto& c : cases) {
        std::string message;
        EXPECT_EQ(f.client().set_calibration(c.matrix, c.offset, c.method, &message),
                  "org.freedesktop.DBus.Error.InvalidArgs")
            << c.method;
        EXPECT_FALSE(message.empty());
        if (!c.reason.empty()) {
            EXPECT_THAT(message, HasSubstr(c.reason));
        }
    }
    EXPECT_FALSE(f.client().get_bool("Calibrated"));
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "identity");
    EXPECT_FALSE(exists(f.calibration_path())) << "nothing was written";

    std::string message;
    EXPECT_EQ(f.client().read_raw(0, nullptr, &message), "org.freedesktop.DBus.Error.InvalidArgs");
    EXPECT_THAT(message, HasSubstr("1..1000"));
    EXPECT_EQ(f.client().read_raw(100000, nullptr, &message), "org.freedesktop.DBus.Error.InvalidArgs");
    // At 15 Hz, 1000 samples would take over a minute: refused rather than left hanging.
    EXPECT_EQ(f.client().read_raw(1000, nullptr, &message), "org.freedesktop.DBus.Error.InvalidArgs");
    EXPECT_THAT(message, HasSubstr("at most 60 s"));

    // busctl shows the same error.
    const auto r = run_command(f.busctl() + " call " + kObject + " SetCalibration adadsa{sv} 2 1 0 3 0 0 0 x 0");
    EXPECT_NE(r.exit_code, 0);
    EXPECT_THAT(r.err, HasSubstr("9 numbers"));
}

TEST(DbusApi, SetCalibrationAppliesAtOnceAndSurvivesARestart) {
    DaemonFixture f;
    const std::vector<double> matrix{1.02, 0.01, 0, 0.01, 0.98, 0, 0, 0, 1.01};
    const std::vector<double> offset{12.5, -7.25, 3};
    const auto before = realtime_usec();
    std::string message;
    ASSERT_EQ(f.client().set_calibration(matrix, offset, "six-face", &message), "") << message;
    EXPECT_TRUE(f.client().get_bool("Calibrated"));
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "six-face");
    const auto made = f.client().get_u64("CalibrationTimeUSec");
    EXPECT_LE(made, realtime_usec());
    EXPECT_GE(made + 1'000'000u, before) << "made now, to the second";

    // The file is a valid calibration file with exactly these numbers.
    const Calibration saved = parse_calibration(read_text(f.calibration_path()), f.calibration_path());
    EXPECT_EQ(saved.method, CalibrationMethod::SixFace);
    EXPECT_DOUBLE_EQ(saved.matrix(0, 1), 0.01);
    EXPECT_DOUBLE_EQ(saved.offset_ut.y(), -7.25);

    ASSERT_EQ(f.stop(), 0);
    f.start();
    EXPECT_TRUE(f.client().get_bool("Calibrated"));
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "six-face");
    EXPECT_EQ(f.client().get_u64("CalibrationTimeUSec"), made);
}

TEST(DbusApi, SetCalibrationFieldIsTheCalibratedRawField) {
    // A fixed pose and a known calibration: Field must be M (raw * 100 / gain - offset).
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n", {"heading 40"}));
    const std::vector<double> matrix{2, 0, 0, 0, 0.5, 0, 0, 0, 1};
    const std::vector<double> offset{10, -5, 1};
    ASSERT_EQ(f.client().set_calibration(matrix, offset, "seed"), "");
    // Applied at once: even the sample taken before the call is shown calibrated now.
    // Property reads are separate calls; take RawField and Field until they come from one sample.
    bool matched = false;
    for (int attempt = 0; attempt < 200 && !matched; ++attempt) {
        const auto t1 = f.client().get_u64("TimestampUSec");
        const auto raw = f.client().get_raw_field();
        const auto field = f.client().get_field();
        if (f.client().get_u64("TimestampUSec") != t1) continue;
        const Eigen::Vector3d raw_ut = Eigen::Vector3d(raw[0], raw[1], raw[2]) * (100.0 / 1090.0);
        EXPECT_NEAR(field.x(), 2 * (raw_ut.x() - 10), 1e-9);
        EXPECT_NEAR(field.y(), 0.5 * (raw_ut.y() + 5), 1e-9);
        EXPECT_NEAR(field.z(), raw_ut.z() - 1, 1e-9);
        matched = true;
    }
    EXPECT_TRUE(matched);
}

TEST(DbusApi, MountRotationTurnsTheFieldIntoTheBodyFrameAfterTheCalibration) {
    // The sensor sits turned 90 degrees left (its x along the body's y, MountRotation yaw 90):
    // the body's nose points 90 degrees clockwise of the sensor's x.
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\nMountRotation=0 0 90\n", {"heading 100"}));
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 10s));
    const double heading = mean_heading(sample_headings(f.client(), 40));
    EXPECT_NEAR(heading_difference(heading, 190.0), 0.0, 0.5);
}

// The limit is checked on the samples the signals announce (their TimestampUSec), not on when
// the signals arrive here: a slow test process reading late must neither fail nor pass it.
TEST(DbusApi, PropertiesChangedObeysTheRateLimitAndCarriesOnlyChanges) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n[Service]\nSignalRate=10\n"));
    // The start-up's changes (starting -> running, the chip found) may still be held back by
    // the rate limit (at most 100 ms at 10 Hz): let them out first.
    f.client().watch_properties(300ms, [](const std::vector<std::string>&) {});
    // 75 samples a second, each changing Heading: at most 10 signals a second get out.
    const auto signals = f.client().collect_signals(20, 30s);
    ASSERT_EQ(signals.size(), 20u) << "the signals stopped coming";
    EXPECT_EQ(signals_exceeding_rate(signals, 10.0), "");
    std::map<std::string, int> seen;
    for (const auto& signal : signals)
        for (const auto& name : signal.changed) ++seen[name];
    EXPECT_GT(seen["Heading"], 10);
    EXPECT_GT(seen["TimestampUSec"], 10);
    // Unchanged and const properties are not announced.
    for (const std::string name : {"State", "Calibrated", "Declination", "SampleRate", "Chip", "Device", "Address"})
        EXPECT_EQ(seen[name], 0) << name;
}

TEST(DbusApi, SlowerSignalRateFromTheConfig) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n[Service]\nSignalRate=2\n"));
    const auto signals = f.client().collect_signals(6, 30s);
    ASSERT_EQ(signals.size(), 6u) << "the signals stopped coming";
    // Six signals at the default 10 a second would announce samples only half a second apart.
    EXPECT_EQ(signals_exceeding_rate(signals, 2.0), "");
}

TEST(DbusApi, SighupReloadsConfigAndCalibrationAndRefusesBadFiles) {
    DaemonFixture f(sim_options("[Compass]\nDeclination=1\n"));
    EXPECT_EQ(f.client().get_double("Declination"), 1.0);

    // Good new config and a good calibration file.
    f.write_config("[Compass]\nDeclination=7.5\n");
    Calibration cal;
    cal.method = CalibrationMethod::Seed;
    cal.date = "2026-01-02T03:04:05Z";
    cal.offset_ut = Eigen::Vector3d(1, 2, 3);
    write_text(f.calibration_path(), format_calibration(cal));
    f.reload();
    ASSERT_TRUE(eventually([&] { return f.client().get_double("Declination") == 7.5; }, 5s));
    ASSERT_TRUE(eventually([&] { return f.client().get_bool("Calibrated"); }, 5s));
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "seed");
    EXPECT_EQ(f.client().get_u64("CalibrationTimeUSec"), 1767323045000000u);

    // Bad new files: both refused with a logged reason, the old ones kept.
    f.write_config("[Compass]\nDeclination=99999\n");
    write_text(f.calibration_path(), "[Calibration]\nMethod=seed\nMatrix=1 2 3\n");
    f.reload();
    ASSERT_TRUE(eventually([&] { return f.daemon_log().find("calibration not reloaded") != std::string::npos; }, 5s));
    const std::string log = f.daemon_log();
    EXPECT_THAT(log, HasSubstr("<3>new configuration rejected, keeping the old one: " + f.config_path() + ":2:"));
    EXPECT_THAT(log, HasSubstr("Declination=99999"));
    EXPECT_THAT(log, HasSubstr("<3>calibration not reloaded, keeping the one in use:"));
    EXPECT_EQ(f.client().get_double("Declination"), 7.5);
    EXPECT_TRUE(f.client().get_bool("Calibrated"));
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "seed");
    EXPECT_EQ(f.client().get_string("State"), "running") << "still serving";

    // ReloadCalibration says the same over the bus.
    std::string message;
    EXPECT_EQ(f.client().reload_calibration(&message), "org.freedesktop.DBus.Error.Failed");
    EXPECT_THAT(message, HasSubstr(f.calibration_path()));
}

TEST(DbusApi, SigtermAndSigintExitCleanly) {
    DaemonFixture f;
    EXPECT_EQ(f.stop(), 0);
    EXPECT_THAT(f.daemon_log(), HasSubstr("<6>Terminated: exiting"));
    f.start();
    f.daemon().signal(SIGINT);
    EXPECT_EQ(f.daemon().wait(10s), std::optional<int>(0));
}

TEST(DbusApi, TheNameCannotBeTakenTwice) {
    DaemonFixture f;
    const auto r = run_command(shell_quote(magcald_binary()) + " run --device sim --config " +
                               shell_quote(f.config_path()) + " --bus " + shell_quote(f.address()));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("cannot own org.magcald.Magnetometer1"));
    EXPECT_EQ(f.client().get_string("State"), "running");
}

TEST(DbusApi, BadConfigStopsTheStartNamingTheLine) {
    TempDir dir;
    write_text(dir.file("bad.conf"), "[Sensor]\nSampleRate=15\nBogus=1\n");
    const auto r = run_command(shell_quote(magcald_binary()) + " run --device sim --bus unix:path=/nonexistent --config " +
                               shell_quote(dir.file("bad.conf")));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr(dir.file("bad.conf") + ":3: [Sensor] Bogus=1: unknown key in [Sensor]"));
}

}  // namespace
}  // namespace magcald::testing
