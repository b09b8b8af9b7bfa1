// The location-aware compass on a private bus: the declination from the World Magnetic Model
// for today, TrueHeading following it, the disturbed state driven by the simulator's field
// (`field UT INCL`) with the PropertiesChanged signals a client sees, and a missing model file
// not stopping the daemon.
#include "dbus_harness.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/core/wmm.hpp"
#include "magcald/io/wmm_file.hpp"
#include "magcald/service/dbus_object.hpp"

#include <fmt/core.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <ctime>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

std::uint64_t now_usec() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

// The model the daemon finds (the same lookup), evaluated for a UTC date at 00:00.
MagneticElements model_field(const GeodeticPosition& place, const UtcDate& day) {
    static const WmmModel model =
        io::load_wmm_model(io::locate_wmm_file(io::wmm_file_candidates("", std::getenv("MAGCALD_WMM_FILE"))));
    return evaluate(model, place,
                    decimal_year_of_date(day.year, static_cast<int>(day.month), static_cast<int>(day.day)))
        .field;
}

std::string location_config(const GeodeticPosition& place, const std::string& extra = "") {
    return fmt::format("[Sensor]\nSampleRate=30\n[Location]\nLatitude={}\nLongitude={}\nAltitudeKm={}\n{}",
                       place.latitude_deg, place.longitude_deg, place.altitude_km, extra);
}

// A PropertiesChanged watcher on its own connection that sees the values of State: processes
// signals until `done` says so or `timeout` passes; returns whether `done` said so.
class StateWatcher {
public:
    explicit StateWatcher(const std::string& address) : client_(address) {
        sd_bus_slot* raw = nullptr;
        if (sd_bus_match_signal(client_.bus(), &raw, service::kBusName, service::kObjectPath,
                                "org.freedesktop.DBus.Properties", "PropertiesChanged", &StateWatcher::on_signal,
                                this) < 0)
            throw std::runtime_error("AddMatch failed");
        slot_.reset(raw);
    }

    struct Signal {
        std::vector<std::string> names;
        std::string state;  // empty when State is not in it
    };

    bool wait(std::chrono::milliseconds timeout, const std::function<bool(const Signal&)>& done) {
        done_ = &done;
        satisfied_ = false;
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        while (!satisfied_ && std::chrono::steady_clock::now() < deadline) {
            const int r = sd_bus_process(client_.bus(), nullptr);
            if (r < 0) throw std::runtime_error("sd_bus_process failed");
            if (r == 0) sd_bus_wait(client_.bus(), 100'000);
        }
        done_ = nullptr;
        return satisfied_;
    }
    const std::vector<Signal>& seen() const { return seen_; }

private:
    static int on_signal(sd_bus_message* m, void* userdata, sd_bus_error*) {
        auto* self = static_cast<StateWatcher*>(userdata);
        const char* interface = nullptr;
        if (sd_bus_message_read(m, "s", &interface) < 0) return 0;
        Signal signal;
        if (sd_bus_message_enter_container(m, 'a', "{sv}") < 0) return 0;
        while (sd_bus_message_enter_container(m, 'e', "sv") > 0) {
            const char* name = nullptr;
            sd_bus_message_read(m, "s", &name);
            signal.names.emplace_back(name);
            if (std::string(name) == "State") {
                const char* value = nullptr;
                sd_bus_message_read(m, "v", "s", &value);
                signal.state = value;
            } else {
                sd_bus_message_skip(m, "v");
            }
            sd_bus_message_exit_container(m);
        }
        self->seen_.push_back(signal);
        if (self->done_ && (*self->done_)(signal)) self->satisfied_ = true;
        return 0;
    }

    Client client_;
    service::SlotPtr slot_;
    const std::function<bool(const Signal&)>* done_ = nullptr;
    bool satisfied_ = false;
    std::vector<Signal> seen_;
};

bool has(const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
}

TEST(DbusLocation, DeclinationIsTheModelsForTodayAndTrueHeadingFollowsIt) {
    const GeodeticPosition new_york{40.71, -74.01, 0.01};
    const UtcDate before = utc_date(now_usec());
    DaemonFixture f(sim_options(location_config(new_york)));
    const double declination = f.client().get_double("Declination");
    const UtcDate after = utc_date(now_usec());
    // The daemon evaluates the model once for today's date (00:00 UTC), as `magcald field` does.
    const MagneticElements today = model_field(new_york, before);
    const MagneticElements tomorrow = model_field(new_york, after);
    EXPECT_TRUE(declination == today.declination_deg || declination == tomorrow.declination_deg)
        << declination << " vs " << today.declination_deg;
    EXPECT_LT(declination, -10.0) << "New York's declination is about -12.7 deg";
    EXPECT_EQ(f.client().get_string("DeclinationSource"), "model");
    EXPECT_NEAR(f.client().get_double("ExpectedFieldStrength"), today.total_nt / 1000.0, 1e-6);
    EXPECT_NEAR(f.client().get_double("ExpectedInclination"), today.inclination_deg, 1e-6);
    EXPECT_THAT(f.client().get_string("LocationDetail"), HasSubstr("WMM-2025"));
    EXPECT_EQ(f.client().get_string("StateDetail"), "");
    EXPECT_THAT(run_command(f.busctl() + " get-property " + kObject + " Location").out,
                ::testing::StartsWith("(ddd) 40.71 -74.01 0.01"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("<6>location: WMM-2025"));

    // `magcald field` for today prints the same declination (4 decimals).
    const auto field = run_command(shell_quote(magcald_binary()) + " field --latitude 40.71 --longitude -74.01 "
                                   "--altitude-km 0.01");
    ASSERT_EQ(field.exit_code, 0) << field.err;
    const std::string row = field.out.substr(field.out.find('\n') + 1);
    EXPECT_NEAR(std::stod(row.substr(0, row.find(','))), declination, 1e-3);

    // TrueHeading = Heading + the model's declination, sample by sample, while the sim turns.
    for (int i = 0; i < 10; ++i) {
        const auto s = f.client().get_sample();
        ASSERT_TRUE(std::isfinite(s.heading));
        EXPECT_NEAR(heading_difference(s.true_heading, s.heading), declination, 1e-9);
    }
    EXPECT_NEAR(heading_difference(f.client().get_double("TrueHeading"), f.client().get_double("Heading")), declination,
                5.0) << "two property reads, the sim turning 6 deg/s in between";

    // A number in the config overrides the model (SIGHUP), the expected field stays.
    f.write_config(location_config(new_york, "[Compass]\nDeclination=2.5\n"));
    f.reload();
    ASSERT_TRUE(eventually([&] { return f.client().get_string("DeclinationSource") == "config"; }, 10s));
    EXPECT_EQ(f.client().get_double("Declination"), 2.5);
    const auto s = f.client().get_sample();
    EXPECT_NEAR(heading_difference(s.true_heading, s.heading), 2.5, 1e-9);
    EXPECT_TRUE(std::isfinite(f.client().get_double("ExpectedFieldStrength")));
}

TEST(DbusLocation, AFieldChangeDrivesStateToDisturbedAndBackWithSignals) {
    const GeodeticPosition leiden{52.16, 4.49, 0.0};
    const MagneticElements here = model_field(leiden, utc_date(now_usec()));
    const double total = here.total_nt / 1000.0, inclination = here.inclination_deg;
    DaemonFixture f(sim_options(location_config(leiden, "[Compass]\nDisturbanceHoldSec=0.5\n"),
                                {fmt::format("field {} {}", total, inclination), "heading 30"}));
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");

    // The Earth's field as the model says: running, no departure, the inclination measured.
    ASSERT_TRUE(eventually([&] { return std::abs(f.client().get_double("Disturbance")) < 2.0; }, 10s))
        << f.client().get_double("Disturbance");
    EXPECT_EQ(f.client().get_string("State"), "running");
    EXPECT_NEAR(f.client().get_double("Inclination"), inclination, 1.0) << "level, positive down in the north";
    EXPECT_NEAR(f.client().get_double("FieldStrength"), total, 1.0);

    // A magnet comes near: 30 % stronger. State goes to disturbed, and a client sees it.
    StateWatcher watcher(f.address());
    f.control(fmt::format("field {} {}", total * 1.3, inclination));
    ASSERT_TRUE(watcher.wait(20s, [](const StateWatcher::Signal& s) { return s.state == "disturbed"; }))
        << f.daemon_log();
    const auto& entered = watcher.seen().back();
    EXPECT_TRUE(has(entered.names, "StateDetail"));
    EXPECT_TRUE(has(entered.names, "Disturbance"));
    const std::string detail = f.client().get_string("StateDetail");
    EXPECT_THAT(detail, HasSubstr("% above the"));
    EXPECT_THAT(detail, HasSubstr(fmt::format("{:.1f} uT expected from the World Magnetic Model", total)));
    EXPECT_THAT(detail, HasSubstr("limits 10.0 % and 5.7 deg"));
    EXPECT_NEAR(f.client().get_double("Disturbance"), 30.0, 3.0);
    EXPECT_TRUE(std::isfinite(f.client().get_double("Heading"))) << "the heading is still published";
    EXPECT_TRUE(std::isfinite(f.client().get_sample().true_heading));
    EXPECT_THAT(f.daemon_log(), HasSubstr("<4>field disturbed: the field is"));

    // It goes away: back to running, StateDetail empty.
    f.control(fmt::format("field {} {}", total, inclination));
    ASSERT_TRUE(watcher.wait(20s, [](const StateWatcher::Signal& s) { return s.state == "running"; }))
        << f.daemon_log();
    EXPECT_EQ(f.client().get_string("StateDetail"), "");
    EXPECT_THAT(f.daemon_log(), HasSubstr("<5>field back to the expected"));

    // Steel bending the field: same strength, inclination 12 deg steeper.
    f.control(fmt::format("field {} {}", total, inclination + 12.0));
    ASSERT_TRUE(watcher.wait(20s, [](const StateWatcher::Signal& s) { return s.state == "disturbed"; }));
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("deg off the expected"));
    EXPECT_NEAR(f.client().get_double("Inclination"), inclination + 12.0, 1.0);
    f.control(fmt::format("field {} {}", total, inclination));
    ASSERT_TRUE(watcher.wait(20s, [](const StateWatcher::Signal& s) { return s.state == "running"; }));

    // Saturation takes precedence over disturbed.
    f.control(fmt::format("field {} {}", total * 1.3, inclination));
    ASSERT_TRUE(watcher.wait(20s, [](const StateWatcher::Signal& s) { return s.state == "disturbed"; }));
    f.control("saturate on");
    ASSERT_TRUE(watcher.wait(20s, [](const StateWatcher::Signal& s) { return s.state == "saturated"; }));
    EXPECT_TRUE(std::isnan(f.client().get_double("Disturbance")));
}

TEST(DbusLocation, WithoutALocationTheCalibrationsMeanFieldIsTheReference) {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=30\n[Compass]\nDisturbanceHoldSec=0.3\n", {"heading 10"});
    DaemonFixture f(options);
    ASSERT_EQ(f.stop(), 0);
    const auto exact = exact_demo_calibration(1);
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) cal.matrix(r, c) = exact.matrix[static_cast<std::size_t>(3 * r + c)];
    cal.offset_ut = Eigen::Vector3d(exact.offset[0], exact.offset[1], exact.offset[2]);
    cal.quality.mean_field_ut = 50.0;  // the demo sim's field
    write_text(f.calibration_path(), format_calibration(cal));
    f.start();
    EXPECT_TRUE(std::isnan(f.client().get_double("ExpectedFieldStrength")));
    EXPECT_EQ(f.client().get_string("DeclinationSource"), "config");
    ASSERT_TRUE(eventually([&] { return std::abs(f.client().get_double("Disturbance")) < 2.0; }, 10s));
    f.control("field 35 65");
    ASSERT_TRUE(f.wait_for_state("disturbed", 20s)) << f.daemon_log();
    EXPECT_THAT(f.client().get_string("StateDetail"), HasSubstr("% below the 50.0 uT expected from the calibration"));
    EXPECT_THAT(f.client().get_string("StateDetail"), ::testing::Not(HasSubstr("inclination")));
    f.control("field 50 40");  // no location: the inclination is not judged
    ASSERT_TRUE(f.wait_for_state("running", 20s));
}

TEST(DbusLocation, AMissingModelFileDoesNotStopTheDaemon) {
    const GeodeticPosition leiden{52.16, 4.49, 0.0};
    DaemonFixture f(sim_options(location_config(leiden, "Model=/nonexistent/WMM2025.COF\n")));
    EXPECT_EQ(f.client().get_string("State"), "running");
    EXPECT_EQ(f.client().get_string("DeclinationSource"), "fallback");
    EXPECT_EQ(f.client().get_double("Declination"), 0.0);
    EXPECT_TRUE(std::isnan(f.client().get_double("ExpectedFieldStrength")));
    const std::string detail = f.client().get_string("StateDetail");
    EXPECT_THAT(detail, HasSubstr("TrueHeading uses declination 0"));
    EXPECT_THAT(detail, HasSubstr("/nonexistent/WMM2025.COF ([Location] Model=)"));
    EXPECT_THAT(f.client().get_string("LocationDetail"), HasSubstr("no World Magnetic Model file found"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("<4>location: TrueHeading uses declination 0"));
    const auto s = f.client().get_sample();
    EXPECT_NEAR(heading_difference(s.true_heading, s.heading), 0.0, 1e-9);

    // The file named correctly and SIGHUP: the model's declination.
    f.write_config(location_config(leiden, fmt::format("Model={}\n", magcald::io::source_tree_wmm_file())));
    f.reload();
    ASSERT_TRUE(eventually([&] { return f.client().get_string("DeclinationSource") == "model"; }, 10s)) << f.daemon_log();
    EXPECT_NE(f.client().get_double("Declination"), 0.0);
    ASSERT_TRUE(eventually([&] { return f.client().get_string("StateDetail").empty(); }, 10s));
}

TEST(DbusLocation, DeclinationAutoWithoutALocationStopsTheStartNamingTheLine) {
    TempDir dir;
    write_text(dir.file("auto.conf"), "[Compass]\nDeclination=auto\n");
    const auto r = run_command(shell_quote(magcald_binary()) +
                               " run --device sim --bus unix:path=/nonexistent --config " +
                               shell_quote(dir.file("auto.conf")));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr(dir.file("auto.conf") + ":2: [Compass] Declination=auto: auto needs a location"));
}

}  // namespace
}  // namespace magcald::testing
