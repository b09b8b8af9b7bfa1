// The shipped binary, unmodified, on the real Linux I2C backend (/dev/i2c-N through libi2c
// and ioctl), served by the LD_PRELOAD emulation of the i2c-dev ABI (tools/i2c-sim-preload).
#include "dbus_harness.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/core.h>

#include <cmath>

#if MAGCALD_HAVE_I2C_SIM_PRELOAD

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;

DaemonOptions on_emulated_bus() {
    DaemonOptions options = sim_options("[Sensor]\nSampleRate=75\n", {"heading 75"});
    options.device = "/dev/i2c-78";
    options.env = {{"LD_PRELOAD", magcald::test_paths::i2c_sim_preload()},
                   {"MAGCALD_PRELOAD_I2C_BUS", "78"},
                   {"MAGCALD_SIM_SEED", "1"},
                   // Under ASan the runtime is not the first library loaded; let it start anyway.
                   {"ASAN_OPTIONS", "verify_asan_link_order=0:detect_leaks=0"}};
    return options;
}

TEST(DbusPreload, TheRealI2cBackendServesTheCalibratedHeading) {
    DaemonFixture f(on_emulated_bus());
    EXPECT_EQ(f.client().get_string("Device"), "/dev/i2c-78");
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face"), "");
    ASSERT_TRUE(wait_for_fresh_sample(f.client(), 10s));
    std::vector<double> headings;
    std::uint64_t last = 0;
    ASSERT_TRUE(eventually(
        [&] {
            const auto s = f.client().get_sample();
            if (s.timestamp_usec != last) headings.push_back(s.heading);
            last = s.timestamp_usec;
            return headings.size() >= 40;
        },
        10s));
    EXPECT_NEAR(heading_difference(mean_heading(headings), 75.0), 0.0, 0.5);
}

TEST(DbusPreload, AnUnpluggedChipOnTheRealBackendRecovers) {
    DaemonFixture f(on_emulated_bus());
    f.control("unplug");
    ASSERT_TRUE(f.wait_for_state("no-device", 5s));
    f.control("replug");
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
}

// The emulated bus carries a QMC5883L (MAGCALD_SIM_CHIP): Chip=auto finds it at 0x0d through
// the real backend, and a board swap to an HMC5883L is picked up and named.
TEST(DbusPreload, AutoProbeAndABoardSwapOnTheRealBackend) {
    DaemonOptions options = on_emulated_bus();
    options.env["MAGCALD_SIM_CHIP"] = "qmc5883l";
    DaemonFixture f(options);
    EXPECT_EQ(f.client().get_string("Chip"), "QMC5883L");
    EXPECT_THAT(f.daemon_log(), ::testing::HasSubstr("found a QMC5883L at address 0x0d on /dev/i2c-78"));
    f.control("chip hmc5883l");
    ASSERT_TRUE(eventually([&] { return f.client().get_string("Chip") == "HMC5883L"; }, 10s)) << f.daemon_log();
    ASSERT_TRUE(f.wait_for_state("running", 10s)) << f.daemon_log();
    EXPECT_THAT(f.daemon_log(), ::testing::HasSubstr("the chip changed: now a HMC5883L at address 0x1e"));
}

}  // namespace
}  // namespace magcald::testing

#else

// Without the preload library in this build the tests are reported as skipped, never silently
// absent (a file that compiles to zero tests looks like a green run).
namespace magcald::testing {
namespace {

constexpr const char* kNoPreload =
    "the build has no magcald_i2c_sim_preload target (tools/i2c-sim-preload): the real I2C backend is not exercised";

TEST(DbusPreload, TheRealI2cBackendServesTheCalibratedHeading) { GTEST_SKIP() << kNoPreload; }

TEST(DbusPreload, AnUnpluggedChipOnTheRealBackendRecovers) { GTEST_SKIP() << kNoPreload; }

}  // namespace
}  // namespace magcald::testing

#endif
