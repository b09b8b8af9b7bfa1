// [Compat] SensorProxy=yes: iio-sensor-proxy's compass interface (net.hadess.SensorProxy), read
// by Debian's own monitor-sensor (package iio-sensor-proxy) run on the private bus as user geoclue
// (package geoclue-2.0 makes that user), and at the D-Bus level: the claims, their bound, clients
// leaving, the policy (magcald-sensorproxy.conf, included by dbus-test.conf), -1 without a
// heading, and the name already owned by another program.
#include "dbus_harness.hpp"

#include <fmt/core.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pwd.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <regex>
#include <sstream>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kName = "net.hadess.SensorProxy";
constexpr const char* kCompassPath = "/net/hadess/SensorProxy/Compass";
constexpr const char* kCompassInterface = "net.hadess.SensorProxy.Compass";
const std::string kCompass = std::string(kName) + " " + kCompassPath + " " + kCompassInterface;
const std::string kMain = "net.hadess.SensorProxy /net/hadess/SensorProxy net.hadess.SensorProxy";
const std::string kAsGeoclue = "setpriv --reuid=geoclue --regid=geoclue --clear-groups ";

DaemonOptions proxy_options(const std::string& extra = "", std::vector<std::string> control = {}) {
    return sim_options("[Compat]\nSensorProxy=yes\n" + extra, std::move(control));
}

// Waits for the daemon to own net.hadess.SensorProxy too (it asks right after its own name).
void wait_for_proxy(DaemonFixture& f) {
    ASSERT_TRUE(eventually([&] { return f.client().name_has_owner(kName); }, 10s)) << f.daemon_log();
}

// A client of the compass object: its calls, its properties, and the PropertiesChanged it receives.
class CompassClient {
public:
    explicit CompassClient(const std::string& address) : client_(std::make_unique<Client>(address)) {
        sd_bus_slot* raw = nullptr;
        const int r = sd_bus_match_signal(bus(), &raw, kName, kCompassPath, "org.freedesktop.DBus.Properties",
                                          "PropertiesChanged", on_signal, this);
        if (r < 0) throw std::runtime_error("AddMatch on the compass failed");
        slot_.reset(raw);
    }
    sd_bus* bus() const { return client_->bus(); }
    std::string unique_name() const {
        const char* name = nullptr;
        sd_bus_get_unique_name(bus(), &name);
        return name ? name : "";
    }

    // The D-Bus error name of a call ("" when it succeeded); `message` gets its words.
    std::string call(const char* method, std::string* message = nullptr) {
        sd_bus_error error = SD_BUS_ERROR_NULL;
        sd_bus_message* raw = nullptr;
        sd_bus_call_method(bus(), kName, kCompassPath, kCompassInterface, method, &error, &raw, "");
        service::MessagePtr reply(raw);
        const std::string name = error.name ? error.name : "";
        if (message) *message = error.message ? error.message : "";
        sd_bus_error_free(&error);
        return name;
    }
    double heading() {
        double value = 0;
        sd_bus_error error = SD_BUS_ERROR_NULL;
        const int r = sd_bus_get_property_trivial(bus(), kName, kCompassPath, kCompassInterface, "CompassHeading",
                                                  &error, 'd', &value);
        sd_bus_error_free(&error);
        if (r < 0) throw std::runtime_error("get CompassHeading failed");
        return value;
    }
    bool has_compass() {
        int value = 0;
        sd_bus_error error = SD_BUS_ERROR_NULL;
        const int r = sd_bus_get_property_trivial(bus(), kName, kCompassPath, kCompassInterface, "HasCompass", &error,
                                                  'b', &value);
        sd_bus_error_free(&error);
        if (r < 0) throw std::runtime_error("get HasCompass failed");
        return value != 0;
    }

    struct Change {
        std::optional<bool> has_compass;
        std::optional<double> heading;
        std::chrono::steady_clock::time_point received;
    };
    // Everything the daemon sent before now is received (a round trip to it), then forgotten.
    void drain() {
        sd_bus_error error = SD_BUS_ERROR_NULL;
        sd_bus_message* raw = nullptr;
        sd_bus_call_method(bus(), kName, "/net/hadess/SensorProxy", "org.freedesktop.DBus.Peer", "Ping", &error, &raw,
                           "");
        sd_bus_error_free(&error);
        service::MessagePtr reply(raw);
        while (sd_bus_process(bus(), nullptr) > 0) {
        }
        changes_.clear();
    }
    // Receives for `duration`, or until `until` holds for what came.
    std::vector<Change> collect(std::chrono::milliseconds duration,
                                const std::function<bool(const std::vector<Change>&)>& until = nullptr) {
        const auto end = std::chrono::steady_clock::now() + duration;
        while (std::chrono::steady_clock::now() < end && !(until && until(changes_))) {
            const int r = sd_bus_process(bus(), nullptr);
            if (r < 0) throw std::runtime_error("sd_bus_process failed");
            if (r == 0) {
                const auto left = std::chrono::duration_cast<std::chrono::microseconds>(end - std::chrono::steady_clock::now());
                if (left.count() > 0) sd_bus_wait(bus(), static_cast<std::uint64_t>(left.count()));
            }
        }
        return changes_;
    }

private:
    static int on_signal(sd_bus_message* m, void* userdata, sd_bus_error*) {
        auto* self = static_cast<CompassClient*>(userdata);
        const char* interface = nullptr;
        if (sd_bus_message_read(m, "s", &interface) < 0) return 0;
        Change change;
        change.received = std::chrono::steady_clock::now();
        if (sd_bus_message_enter_container(m, 'a', "{sv}") < 0) return 0;
        while (sd_bus_message_enter_container(m, 'e', "sv") > 0) {
            const char* name = nullptr;
            if (sd_bus_message_read(m, "s", &name) < 0 || !name) return 0;
            if (std::string_view(name) == "HasCompass") {
                int value = 0;
                sd_bus_message_read(m, "v", "b", &value);
                change.has_compass = value != 0;
            } else if (std::string_view(name) == "CompassHeading") {
                double value = 0;
                sd_bus_message_read(m, "v", "d", &value);
                change.heading = value;
            } else {
                sd_bus_message_skip(m, "v");
            }
            sd_bus_message_exit_container(m);
        }
        if (std::string_view(interface) == kCompassInterface) self->changes_.push_back(change);
        return 0;
    }

    std::unique_ptr<Client> client_;
    service::SlotPtr slot_;
    std::vector<Change> changes_;
};

std::size_t headings_in(const std::vector<CompassClient::Change>& changes) {
    std::size_t n = 0;
    for (const auto& c : changes) n += c.heading ? 1 : 0;
    return n;
}

// The values monitor-sensor printed as "    Compass heading changed: X", in order.
std::vector<double> printed_headings(const std::string& output) {
    static const std::regex line(R"(^    Compass heading changed: (-?[0-9]+\.[0-9]{6})$)");
    std::vector<double> values;
    std::istringstream in(output);
    for (std::string text; std::getline(in, text);) {
        std::smatch match;
        if (std::regex_match(text, match, line)) values.push_back(std::stod(match[1].str()));
    }
    return values;
}

void require_root_and_geoclue() {
    if (::geteuid() != 0) GTEST_FAIL() << "needs root to run clients as other users (the suite runs as root in CI)";
    if (!::getpwnam("geoclue"))
        GTEST_FAIL() << "no user geoclue: install geoclue-2.0 (tools/deps.sh does), whose user monitor-sensor must run "
                        "as to look at the compass";
}

// The real consumer: monitor-sensor looks at the compass only when run as user geoclue (the only
// user iio-sensor-proxy's policy, and ours, lets claim it).
TEST(SensorProxy, MonitorSensorAsGeoclueShowsTheCompassAndFollowsTheDaemonsHeading) {
    require_root_and_geoclue();
    // A declination: CompassHeading is the magnetic Heading, not TrueHeading (10 degrees on).
    DaemonFixture f(proxy_options("[Sensor]\nSampleRate=30\n[Compass]\nDeclination=10\n", {"heading 40"}));
    wait_for_proxy(f);
    const std::string out = f.dir().file("monitor-sensor.out");
    Process monitor({"setpriv", "--reuid=geoclue", "--regid=geoclue", "--clear-groups", "monitor-sensor"}, out,
                    {{"DBUS_SYSTEM_BUS_ADDRESS", f.address()}});
    ASSERT_TRUE(eventually([&] { return read_text(out).find("=== Has compass") != std::string::npos; }, 10s))
        << "monitor-sensor printed:\n" << read_text(out) << "\nmagcald:\n" << f.daemon_log();
    const std::string start = read_text(out);
    // It claimed the accelerometer, the light and the proximity sensor first (or it would have exited).
    EXPECT_THAT(start, HasSubstr("=== No accelerometer\n=== No ambient light sensor\n=== No proximity sensor\n"));
    // Its known bug: the initial heading is looked up on the main interface's proxy.
    EXPECT_THAT(start, HasSubstr("=== Has compass (heading: unset)"));

    // Each turn of the board: the heading monitor-sensor prints settles on the daemon's Heading.
    std::optional<double> previous;
    for (const double truth : {40.0, 160.0, 290.0}) {
        f.control(fmt::format("heading {}", truth));
        const std::size_t before = printed_headings(read_text(out)).size();
        double heading = 0;
        // The daemon's own Heading (uncalibrated: the sim's hard iron pulls it off the truth) once
        // it has followed the turn, and monitor-sensor printing that value.
        const bool agreed = eventually(
            [&] {
                heading = f.client().get_double("Heading");
                if (previous && std::abs(heading_difference(heading, *previous)) < 30) return false;  // not turned yet
                const std::vector<double> printed = printed_headings(read_text(out));
                return printed.size() > before && std::abs(heading_difference(printed.back(), heading)) < 1.0 &&
                       std::abs(heading_difference(f.client().get_double("Heading"), heading)) < 1.0;
            },
            10s);
        const std::vector<double> printed = printed_headings(read_text(out));
        EXPECT_TRUE(agreed) << "truth " << truth << ": the daemon's Heading " << heading << ", monitor-sensor printed "
                            << (printed.empty() ? std::string("nothing") : std::to_string(printed.back()));
        previous = heading;
    }
    for (const double value : printed_headings(read_text(out))) {
        EXPECT_GE(value, 0.0);
        EXPECT_LT(value, 360.0);
    }

    // The chip gone: the compass disappears and the heading is unknown (-1); back: it appears.
    f.control("unplug");
    ASSERT_TRUE(eventually([&] { return read_text(out).find("--- Compass disappeared") != std::string::npos; }, 10s))
        << read_text(out);
    ASSERT_TRUE(eventually(
        [&] {
            const auto printed = printed_headings(read_text(out));
            return !printed.empty() && printed.back() == -1.0;
        },
        10s))
        << read_text(out);
    f.control("replug");
    ASSERT_TRUE(eventually([&] { return read_text(out).find("+++ Compass appeared") != std::string::npos; }, 20s))
        << read_text(out) << f.daemon_log();
    ASSERT_TRUE(eventually(
        [&] {
            const auto printed = printed_headings(read_text(out));
            return !printed.empty() && printed.back() >= 0.0;
        },
        10s));
    EXPECT_TRUE(monitor.running()) << read_text(out);
}

// Any other user: monitor-sensor claims the main interface's sensors (everyone may) and never
// looks at the compass; it keeps running.
TEST(SensorProxy, MonitorSensorAsAnotherUserUsesTheMainInterfaceOnly) {
    if (::geteuid() != 0) GTEST_FAIL() << "needs root to run monitor-sensor as nobody";
    DaemonFixture f(proxy_options());
    wait_for_proxy(f);
    const std::string out = f.dir().file("monitor-sensor.out");
    Process monitor({"setpriv", "--reuid=nobody", "--regid=nogroup", "--clear-groups", "monitor-sensor"}, out,
                    {{"DBUS_SYSTEM_BUS_ADDRESS", f.address()}});
    ASSERT_TRUE(eventually([&] { return read_text(out).find("=== No proximity sensor") != std::string::npos; }, 10s))
        << read_text(out);
    EXPECT_TRUE(monitor.running());
    EXPECT_THAT(read_text(out), Not(HasSubstr("ompass")));
    EXPECT_THAT(read_text(out), Not(HasSubstr("Failed")));
}

TEST(SensorProxy, OffByDefault) {
    DaemonFixture f;
    EXPECT_FALSE(f.client().name_has_owner(kName));
    EXPECT_THAT(f.daemon_log(), Not(HasSubstr("SensorProxy")));
}

TEST(SensorProxy, AReloadTurnsItOnAndOff) {
    DaemonFixture f;
    f.write_config("[Compat]\nSensorProxy=yes\n");
    f.reload();
    ASSERT_TRUE(eventually([&] { return f.client().name_has_owner(kName); }, 10s)) << f.daemon_log();
    EXPECT_TRUE(CompassClient(f.address()).has_compass());
    f.write_config("[Compat]\nSensorProxy=no\n");
    f.reload();
    ASSERT_TRUE(eventually([&] { return !f.client().name_has_owner(kName); }, 10s)) << f.daemon_log();
    EXPECT_EQ(f.client().get_string("State"), "running");
}

// The bus restarted (every client reconnects): magcald serves the compass again on the new one.
TEST(SensorProxy, ALostBusConnectionServesTheCompassAgain) {
    DaemonOptions options = proxy_options();
    options.fixed_bus_address = true;
    DaemonFixture f(options);
    wait_for_proxy(f);
    f.bus().restart();
    const std::string magcald = "org.magcald.Magnetometer1";
    Client again(f.address());
    ASSERT_TRUE(eventually([&] { return again.name_has_owner(kName) && again.name_has_owner(magcald); }, 15s))
        << f.daemon_log();
    EXPECT_EQ(name_owner(again, kName), name_owner(again, magcald.c_str())) << "one connection owns both";
    CompassClient fresh(f.address());
    EXPECT_TRUE(eventually([&] { return fresh.has_compass(); }, 10s));
    EXPECT_EQ(fresh.call("ClaimCompass"), "");
}

// The policy mirrors iio-sensor-proxy's: the compass for geoclue and root, the main interface
// for everyone.
TEST(SensorProxy, OnlyGeoclueAndRootMayClaimOrReadTheCompass) {
    require_root_and_geoclue();
    DaemonFixture f(proxy_options());
    wait_for_proxy(f);
    for (const std::string& what : {" call " + kCompass + " ClaimCompass", " get-property " + kCompass + " CompassHeading",
                                   " introspect " + std::string(kName) + " " + kCompassPath}) {
        const auto nobody = run_command(kAsNobody + f.busctl() + what);
        EXPECT_NE(nobody.exit_code, 0) << what;
        EXPECT_THAT(nobody.err, HasSubstr("Access denied")) << what;
        const auto geoclue = run_command(kAsGeoclue + f.busctl() + what);
        EXPECT_EQ(geoclue.exit_code, 0) << what << ": " << geoclue.err;
        const auto root = run_command(f.busctl() + what);
        EXPECT_EQ(root.exit_code, 0) << what << ": " << root.err;
    }
    for (const std::string& what : {" call " + kMain + " ClaimAccelerometer", " call " + kMain + " ReleaseLight",
                                   " get-property " + kMain + " HasAccelerometer HasAmbientLight HasProximity"}) {
        const auto nobody = run_command(kAsNobody + f.busctl() + what);
        EXPECT_EQ(nobody.exit_code, 0) << what << ": " << nobody.err;
    }
    EXPECT_EQ(run_command(kAsNobody + f.busctl() + " get-property " + kMain + " HasAccelerometer HasAmbientLight "
                                                                           "HasProximity")
                  .out,
              "b false\nb false\nb false\n");
    // Nobody may not own the name.
    const auto own = run_command(kAsNobody + shell_quote(magcald_binary()) + " run --device sim --bus " +
                                 shell_quote(f.address()) + " --config " + shell_quote(f.config_path()));
    EXPECT_NE(own.exit_code, 0);
}

// The changes go out whether or not a client claims (unlike iio-sensor-proxy, which polls only
// while claimed): geoclue claims once, and a restarted magcald knows no claim.
TEST(SensorProxy, HeadingChangesGoOutRateLimitedWithOrWithoutAClaim) {
    DaemonFixture f(proxy_options("[Sensor]\nSampleRate=30\n[Service]\nSignalRate=5\n"));  // the sim turns
    wait_for_proxy(f);
    CompassClient watcher(f.address());  // never claims
    watcher.drain();
    const auto unclaimed = watcher.collect(3s);
    ASSERT_GE(headings_in(unclaimed), 5u) << "the turning board's heading";
    // At most SignalRate (5) a second, received over 3 s (a little slack for the receiving end).
    EXPECT_LE(headings_in(unclaimed), 1u + 3u * 5u + 2u);
    for (const auto& c : unclaimed) {
        if (c.heading) {
            EXPECT_TRUE(*c.heading >= 0.0 && *c.heading < 360.0) << *c.heading;
        }
    }
    // Each announced value is the one a reader gets then (the board turns 6 degrees a second).
    watcher.drain();
    const auto next = watcher.collect(3s, [](const auto& changes) { return headings_in(changes) > 0; });
    ASSERT_EQ(headings_in(next), 1u);
    EXPECT_NEAR(heading_difference(watcher.heading(), *next.back().heading), 0.0, 3.0);
    // And the magnetic Heading of magcald's own interface, not TrueHeading.
    EXPECT_NEAR(heading_difference(f.client().get_double("Heading"), watcher.heading()), 0.0, 3.0);

    // Claimed, released, claimed and left: the same.
    auto claimer = std::make_unique<CompassClient>(f.address());
    ASSERT_EQ(claimer->call("ClaimCompass"), "");
    ASSERT_EQ(claimer->call("ReleaseCompass"), "");
    ASSERT_EQ(claimer->call("ReleaseCompass"), "") << "releasing what is not claimed is fine";
    ASSERT_EQ(claimer->call("ClaimCompass"), "");
    claimer.reset();
    watcher.drain();
    EXPECT_GE(headings_in(watcher.collect(3s, [](const auto& changes) { return headings_in(changes) >= 3; })), 3u);
}

// At most 64 clients hold a claim; one leaving makes room.
TEST(SensorProxy, TheClaimsAreBounded) {
    DaemonFixture f(proxy_options());
    wait_for_proxy(f);
    std::vector<std::unique_ptr<CompassClient>> claimers;
    for (int i = 0; i < 64; ++i) {
        claimers.push_back(std::make_unique<CompassClient>(f.address()));
        ASSERT_EQ(claimers.back()->call("ClaimCompass"), "") << "claim " << i + 1;
    }
    ASSERT_EQ(claimers.front()->call("ClaimCompass"), "") << "a repeated claim takes no room";
    CompassClient late(f.address());
    std::string message;
    EXPECT_EQ(late.call("ClaimCompass", &message), "org.freedesktop.DBus.Error.LimitsExceeded");
    EXPECT_EQ(message, "64 clients claim the compass already (at most 64 at once): release a claim or try again later");
    // A claim made twice is one: one release ends it and makes room.
    ASSERT_EQ(claimers[5]->call("ClaimCompass"), "");
    ASSERT_EQ(claimers[5]->call("ReleaseCompass"), "");
    EXPECT_EQ(late.call("ClaimCompass"), "") << "a release makes room";
    EXPECT_EQ(CompassClient(f.address()).call("ClaimCompass"), "org.freedesktop.DBus.Error.LimitsExceeded");
    // A client that leaves without releasing: the bus's NameOwnerChanged releases its claim.
    const std::string leaving = claimers[9]->unique_name();
    claimers[9].reset();
    ASSERT_TRUE(eventually([&] { return !f.client().name_has_owner(leaving); }, 5s));
    CompassClient later(f.address());
    EXPECT_EQ(later.call("ClaimCompass"), "") << "a client leaving makes room";
    EXPECT_EQ(CompassClient(f.address()).call("ClaimCompass"), "org.freedesktop.DBus.Error.LimitsExceeded");
    EXPECT_EQ(f.client().get_string("State"), "running");
}

// No valid heading (the chip unplugged): HasCompass false and CompassHeading -1, as the
// interface documents for an unknown heading (iio-sensor-proxy itself starts at 0.0).
TEST(SensorProxy, NoValidHeadingIsMinusOne) {
    DaemonFixture f(proxy_options("", {"heading 100"}));
    wait_for_proxy(f);
    CompassClient claimer(f.address());
    ASSERT_EQ(claimer.call("ClaimCompass"), "");
    EXPECT_TRUE(claimer.has_compass());
    EXPECT_GE(claimer.heading(), 0.0);
    claimer.drain();
    f.control("unplug");
    const auto gone = claimer.collect(10s, [](const auto& changes) {
        return !changes.empty() && changes.back().has_compass == false;
    });
    ASSERT_FALSE(gone.empty());
    EXPECT_EQ(gone.back().has_compass, false);
    EXPECT_EQ(gone.back().heading, -1.0) << "the signal that says the compass is gone carries -1";
    EXPECT_FALSE(claimer.has_compass());
    EXPECT_EQ(claimer.heading(), -1.0);
    EXPECT_NE(f.client().get_string("State"), "running");
    f.control("replug");
    ASSERT_TRUE(eventually([&] { return claimer.has_compass() && claimer.heading() >= 0.0; }, 20s)) << f.daemon_log();
}

// Another program owns net.hadess.SensorProxy (say the real iio-sensor-proxy): magcald says who,
// serves its own interface as ever, and takes the name on SIGHUP once it is free.
TEST(SensorProxy, ANameOwnedByAnotherProgramIsRefusedClearlyAndMagcaldGoesOn) {
    // The fixture starts the bus with the daemon: the daemon is stopped, the other program (a
    // connection of this test process, which root may give the name) takes the name, and the
    // daemon starts again.
    DaemonOptions options = proxy_options();
    options.wait_running = false;
    auto f = std::make_unique<DaemonFixture>(options);
    ASSERT_EQ(f->stop(), 0);
    Client other(f->address());
    ASSERT_GE(sd_bus_request_name(other.bus(), kName, 0), 0);
    const char* other_name = nullptr;
    sd_bus_get_unique_name(other.bus(), &other_name);
    const std::string other_unique = other_name;
    write_text(f->log_path(), "");
    f->start(true);
    const std::string expected = fmt::format(
        "[Compat] SensorProxy=yes, but net.hadess.SensorProxy is owned by another program: magcald_dbus_te (pid {}, "
        "user root, connection {}). magcald serves org.magcald.Magnetometer1 only, not the iio-sensor-proxy compass "
        "interface: stop that program (the real iio-sensor-proxy: systemctl disable --now iio-sensor-proxy) and "
        "reload magcald to serve it",
        ::getpid(), other_unique);
    ASSERT_TRUE(eventually([&] { return f->daemon_log().find(expected) != std::string::npos; }, 10s))
        << f->daemon_log();
    EXPECT_THAT(f->daemon_log(), HasSubstr("<3>" + expected));
    EXPECT_EQ(name_owner(f->client(), kName), other_unique) << "the other program keeps its name";
    EXPECT_EQ(f->client().get_string("State"), "running");
    EXPECT_TRUE(std::isfinite(f->client().get_double("Heading")));
    EXPECT_TRUE(f->daemon().running());

    // The other program gone, a reload takes the name.
    ASSERT_GE(sd_bus_release_name(other.bus(), kName), 0);
    f->reload();
    const std::string magcald = name_owner(f->client(), "org.magcald.Magnetometer1");
    ASSERT_TRUE(eventually([&] { return name_owner(f->client(), kName) == magcald; }, 10s)) << f->daemon_log();
    CompassClient reader(f->address());
    EXPECT_TRUE(reader.has_compass());
}

}  // namespace
}  // namespace magcald::testing
