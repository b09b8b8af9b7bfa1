// Who may do what: reading is open, the writing methods are for root and group magcald,
// enforced by the bus policy and, behind it, by the daemon's own sender check.
#include "dbus_harness.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace magcald::testing {
namespace {

using ::testing::HasSubstr;

const std::string kSetIdentity = " call " + kObject + " SetCalibration adadsa{sv} 9 1 0 0 0 1 0 0 0 1 3 0 0 0 six-face 0";

TEST(DbusAccess, NobodyMayReadEverything) {
    DaemonFixture f;
    for (const std::string property : {"Heading", "State", "Chip", "Field"}) {
        const auto r = run_command(kAsNobody + f.busctl() + " get-property " + kObject + " " + property);
        EXPECT_EQ(r.exit_code, 0) << property << ": " << r.err;
    }
    EXPECT_EQ(run_command(kAsNobody + f.busctl() + " call " + kObject + " GetSample").exit_code, 0);
    EXPECT_EQ(run_command(kAsNobody + f.busctl() + " call " + kObject + " ReadRaw u 2").exit_code, 0);
    EXPECT_EQ(run_command(kAsNobody + f.busctl() + " introspect org.magcald.Magnetometer1 /org/magcald/Magnetometer1")
                  .exit_code,
              0);
}

TEST(DbusAccess, NobodyIsDeniedTheWritingMethodsByThePolicy) {
    DaemonFixture f;
    auto r = run_command(kAsNobody + f.busctl() + kSetIdentity);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_THAT(r.err, HasSubstr("Access denied"));
    r = run_command(kAsNobody + f.busctl() + " call " + kObject + " ReloadCalibration");
    EXPECT_NE(r.exit_code, 0);
    EXPECT_THAT(r.err, HasSubstr("Access denied"));
    EXPECT_FALSE(f.client().get_bool("Calibrated"));
    EXPECT_FALSE(exists(f.calibration_path()));
    // Nobody may not own the name either.
    r = run_command(kAsNobody + shell_quote(magcald_binary()) + " run --device sim --bus " + shell_quote(f.address()) +
                    " --config " + shell_quote(f.config_path()));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("cannot own org.magcald.Magnetometer1"));

    // Root may.
    r = run_command(f.busctl() + kSetIdentity);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(f.client().get_bool("Calibrated"));
}

TEST(DbusAccess, TheDaemonChecksTheSenderEvenOnAPermissiveBus) {
    TempDir dir;
    write_text(dir.file("permissive.conf"), permissive_bus_config());
    DaemonOptions options;
    options.bus_config = dir.file("permissive.conf");
    DaemonFixture f(options);
    // The policy lets the calls through here; the daemon's answer is its own (an sd-bus
    // client run as nobody, since busctl shows only "Access denied").
    const std::string set = as_nobody([&] {
        Client client(f.address());
        std::string message;
        const std::string name = client.set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "six-face", &message);
        return name + ": " + message;
    });
    EXPECT_EQ(set, "org.freedesktop.DBus.Error.AccessDenied: only root and members of group magcald may change "
                   "the calibration (caller uid 65534)");
    const std::string reload = as_nobody([&] {
        Client client(f.address());
        std::string message;
        return client.reload_calibration(&message) + ": " + message;
    });
    EXPECT_THAT(reload, HasSubstr("org.freedesktop.DBus.Error.AccessDenied: only root and members of group magcald"));
    const std::string read = as_nobody([&] {
        Client client(f.address());
        return client.get_string("State");
    });
    EXPECT_EQ(read, "running") << "reading stays open";
    EXPECT_FALSE(f.client().get_bool("Calibrated"));
    EXPECT_FALSE(exists(f.calibration_path()));
    EXPECT_EQ(run_command(f.busctl() + kSetIdentity).exit_code, 0);
}

}  // namespace
}  // namespace magcald::testing
