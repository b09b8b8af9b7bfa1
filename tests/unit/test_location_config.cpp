// The daemon config's location and disturbance keys: [Location] Latitude= Longitude=
// AltitudeKm= Model=, [Compass] Declination=auto DisturbanceThreshold= InclinationThreshold=
// DisturbanceHoldSec=, and the errors for keys that only make sense together.
#include "magcald/core/error.hpp"
#include "magcald/io/files.hpp"
#include "magcald/service/config.hpp"
#include "test_errors_support.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace magcald::service {
namespace {

using test::config_error_of;
using ::testing::HasSubstr;

TEST(LocationConfig, NoLocationByDefault) {
    const DaemonConfig c = parse_config("", "test.conf");
    EXPECT_FALSE(c.location);
    EXPECT_FALSE(c.declination_auto);
    EXPECT_EQ(c.wmm_model_path, "");
    EXPECT_EQ(c.disturbance_percent, 10.0);
    EXPECT_FALSE(c.inclination_limit_deg);
    EXPECT_EQ(c.disturbance_hold_sec, 1.0);
    const DisturbanceLimits l = c.disturbance_limits();
    EXPECT_EQ(l.strength_percent, 10.0);
    EXPECT_NEAR(l.inclination_deg, 5.7106, 1e-4);
    EXPECT_EQ(l.hold_usec, 1'000'000u);
}

TEST(LocationConfig, ALocationMakesDeclinationAutoTheDefault) {
    const DaemonConfig c = parse_config("[Location]\nLatitude=52.1\nLongitude=-4.25\n", "test.conf");
    ASSERT_TRUE(c.location);
    EXPECT_EQ(c.location->latitude_deg, 52.1);
    EXPECT_EQ(c.location->longitude_deg, -4.25);
    EXPECT_EQ(c.location->altitude_km, 0.0);
    EXPECT_TRUE(c.declination_auto);
}

TEST(LocationConfig, EveryKeyIsRead) {
    const DaemonConfig c = parse_config(
        "[Compass]\nDeclination=auto\nDisturbanceThreshold=15 %\nInclinationThreshold=8\nDisturbanceHoldSec=2.5\n"
        "[Location]\nLatitude=-33.9\nLongitude=151.2\nAltitudeKm=0.058\nModel=/opt/wmm/WMM2025.COF\n",
        "test.conf");
    ASSERT_TRUE(c.location);
    EXPECT_EQ(c.location->altitude_km, 0.058);
    EXPECT_EQ(c.wmm_model_path, "/opt/wmm/WMM2025.COF");
    EXPECT_TRUE(c.declination_auto);
    EXPECT_EQ(c.disturbance_percent, 15.0);
    EXPECT_EQ(c.inclination_limit_deg, 8.0);
    EXPECT_EQ(c.disturbance_hold_sec, 2.5);
    EXPECT_EQ(c.disturbance_limits().inclination_deg, 8.0);
    EXPECT_EQ(c.disturbance_limits().hold_usec, 2'500'000u);
}

TEST(LocationConfig, ANumberOverridesTheModelsDeclination) {
    const DaemonConfig c = parse_config("[Compass]\nDeclination=3.5\n[Location]\nLatitude=52\nLongitude=4\n", "t");
    EXPECT_FALSE(c.declination_auto);
    EXPECT_EQ(c.declination_deg, 3.5);
    EXPECT_TRUE(c.location);
}

TEST(LocationConfig, ThresholdsCanBeOffAndTheInclinationOneFollowsTheStrengthOne) {
    const DaemonConfig c = parse_config("[Compass]\nDisturbanceThreshold=20\n", "t");
    EXPECT_NEAR(c.disturbance_limits().inclination_deg, 11.31, 0.01) << "atan(0.2)";
    const DaemonConfig off = parse_config("[Compass]\nDisturbanceThreshold=off\nInclinationThreshold=off\n", "t");
    EXPECT_TRUE(std::isinf(off.disturbance_limits().strength_percent));
    EXPECT_TRUE(std::isinf(off.disturbance_limits().inclination_deg));
}

TEST(LocationConfig, DeclinationAutoWithoutALocationNamesTheLine) {
    EXPECT_EQ(config_error_of("[Sensor]\nSampleRate=15\n[Compass]\nDeclination=auto\n"),
              "test.conf:4: [Compass] Declination=auto: auto needs a location: set Latitude= and Longitude= in "
              "[Location], or give the declination in degrees");
}

TEST(LocationConfig, KeysThatGoTogetherNameTheLoneOne) {
    EXPECT_EQ(config_error_of("[Location]\nLatitude=52\n"), "test.conf:2: [Location] Latitude=52: needs Longitude= too");
    EXPECT_EQ(config_error_of("[Location]\n\nLongitude=4\n"), "test.conf:3: [Location] Longitude=4: needs Latitude= too");
    EXPECT_EQ(config_error_of("[Location]\nAltitudeKm=1\n"),
              "test.conf:2: [Location] AltitudeKm=1: needs Latitude= and Longitude=");
    EXPECT_EQ(config_error_of("[Location]\nModel=/x.COF\n"),
              "test.conf:2: [Location] Model=/x.COF: needs Latitude= and Longitude=");
}

TEST(LocationConfig, BadValuesNameTheFileLineAndKey) {
    EXPECT_THAT(config_error_of("[Location]\nLatitude=91\nLongitude=0\n"),
                HasSubstr("test.conf:2: [Location] Latitude=91: must be in [-90, 90]"));
    EXPECT_THAT(config_error_of("[Location]\nLatitude=0\nLongitude=361\n"), HasSubstr("must be in [-180, 360]"));
    EXPECT_THAT(config_error_of("[Location]\nLatitude=0\nLongitude=0\nAltitudeKm=900\n"), HasSubstr("must be in [-1, 850]"));
    EXPECT_THAT(config_error_of("[Location]\nLatitude=north\nLongitude=0\n"), HasSubstr("Latitude=north: not a number"));
    EXPECT_THAT(config_error_of("[Location]\nLatitude=0\nLongitude=0\nModel=wmm.cof\n"),
                HasSubstr("Model=wmm.cof: must be an absolute path"));
    EXPECT_THAT(config_error_of("[Location]\nCity=Leiden\n"), HasSubstr("[Location] City=Leiden: unknown key in [Location]"));
    EXPECT_THAT(config_error_of("[Compass]\nDeclination=automatic\n"), HasSubstr("Declination=automatic: not a number"));
    EXPECT_THAT(config_error_of("[Compass]\nDisturbanceThreshold=0.5\n"), HasSubstr("must be in [1, 100]"));
    EXPECT_THAT(config_error_of("[Compass]\nInclinationThreshold=0\n"), HasSubstr("must be in [0.1, 90]"));
    EXPECT_THAT(config_error_of("[Compass]\nDisturbanceHoldSec=-1\n"), HasSubstr("must be in [0, 60]"));
    EXPECT_THAT(config_error_of("[Location]\nLatitude=1\nLatitude=2\nLongitude=0\n"), HasSubstr(":3: [Location] Latitude=2: set twice"));
    EXPECT_THAT(config_error_of("[Place]\nLatitude=1\n"), HasSubstr("expected [Sensor], [Compass], [Location], [Accelerometer], [Gyroscope], [Service], [Nmea] or [Compat]"));
}

TEST(LocationConfig, TheSampleConfigParsesWithAndWithoutItsLocation) {
    const std::string path = std::string(magcald::test_paths::source_dir()) + "/conf/magcald.conf";
    const std::string text = io::read_file(path);
    const DaemonConfig plain = parse_config(text, path);
    EXPECT_FALSE(plain.location);
    EXPECT_EQ(plain.disturbance_percent, 10.0);
    ASSERT_TRUE(plain.gyro_settings().has_value()) << "the sample fuses the gyroscope";
    EXPECT_EQ(plain.gyro_settings()->range_dps, 500);
    std::string located = text;
    for (const std::string key : {"[Location]", "Latitude=", "Longitude=", "AltitudeKm=", "Model="})
        located.replace(located.find("#" + key), 1, "");
    const DaemonConfig c = parse_config(located, path);
    ASSERT_TRUE(c.location);
    EXPECT_EQ(c.location->latitude_deg, 52.16);
    EXPECT_TRUE(c.declination_auto) << "the sample leaves Declination= to its default";
}

}  // namespace
}  // namespace magcald::service
