// `magcald fit` and `magcald calibrate` given the place (--latitude/--longitude, or the daemon
// config's [Location]): the fit scales to the World Magnetic Model's field there, refuses a
// field the place cannot have, and the calibration file records the field and the place.
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/io/calibration_store.hpp"
#include "magcald/io/wmm_file.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>

#include <ctime>

namespace magcald::test {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// The model's total field today (UTC) at a place, uT: what the tools expect there.
double model_total_ut(double latitude, double longitude) {
    const WmmModel model = io::load_wmm_model(magcald::io::source_tree_wmm_file());
    const UtcDate today = utc_date(static_cast<std::uint64_t>(std::time(nullptr)) * 1'000'000u);
    return evaluate(model, GeodeticPosition{latitude, longitude, 0.0},
                    decimal_year_of_date(today.year, static_cast<int>(today.month), static_cast<int>(today.day)))
               .field.total_nt /
           1000.0;
}

const std::vector<std::string> kModelEnv = {std::string("MAGCALD_WMM_FILE=") + magcald::io::source_tree_wmm_file()};
// calibrate --yes on a simulated chip whose time runs ten times faster (MAGCALD_SIM_SPEED): the
// same readings, a tenth of the wait (the real-time runs are in test_cli_calibrate.cpp).
const std::vector<std::string> kFastSimModelEnv = {kModelEnv[0], "MAGCALD_SIM_SPEED=10"};

class FitLocation : public CliTest {
protected:
    std::string samples() {
        sim::SensorModel model = random_sensor_model(2);  // 50 uT at 65 deg: a place like Leiden (~49.6 uT)
        return write("samples.csv", format_sample_csv(record_six_faces(model, /*whole_turn=*/true)));
    }
};

TEST_F(FitLocation, ThePlacesFieldScalesTheFitAndIsRecorded) {
    const std::string input = samples();
    const ProcessResult plain = run_magcald({"fit", "--method", "six-face", "--input", input, "--output", path("a.conf")});
    ASSERT_EQ(plain.exit_code, 0) << plain.err;
    const ProcessResult placed = run_magcald({"fit", "--method", "six-face", "--input", input, "--output",
                                              path("b.conf"), "--latitude", "52.16", "--longitude", "4.49"},
                                             kModelEnv);
    ASSERT_EQ(placed.exit_code, 0) << placed.err;
    EXPECT_THAT(placed.out, HasSubstr("expected   "));
    EXPECT_THAT(placed.out, HasSubstr("(WMM-2025 at latitude 52.16 deg, longitude 4.49 deg, altitude 0 km on "));

    const Calibration a = io::load_calibration(path("a.conf"));
    const Calibration b = io::load_calibration(path("b.conf"));
    const double expected = model_total_ut(52.16, 4.49);
    EXPECT_FALSE(a.expected_field_ut);
    EXPECT_FALSE(a.location);
    ASSERT_TRUE(b.expected_field_ut);
    EXPECT_NEAR(*b.expected_field_ut, expected, 1e-9);
    EXPECT_NEAR(b.quality.mean_field_ut, expected, 1e-6);
    ASSERT_TRUE(b.location);
    EXPECT_EQ(b.location->latitude_deg, 52.16);
    EXPECT_EQ(b.location->longitude_deg, 4.49);
    EXPECT_TRUE(b.matrix.isApprox(a.matrix * (expected / a.quality.mean_field_ut), 1e-6)) << "only the scale differs";
}

TEST_F(FitLocation, AFieldImplausibleForThePlaceIsRefusedNamingBothFigures) {
    // 50 uT recorded, but Sao Paulo has about 23 uT: as if a magnet lay next to the brick.
    const ProcessResult r = run_magcald({"fit", "--method", "six-face", "--input", samples(), "--output",
                                         path("cal.conf"), "--latitude", "-23.55", "--longitude", "-46.63"},
                                        kModelEnv);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, AllOf(HasSubstr("the six-face fit refused"), HasSubstr("the field in these readings is"),
                             HasSubstr(fmt::format("but {:.1f} uT is expected at this place", model_total_ut(-23.55, -46.63))),
                             HasSubstr("(expected: ")));
    EXPECT_FALSE(std::filesystem::exists(path("cal.conf")));
}

TEST_F(FitLocation, UsageAndModelErrors) {
    const std::string input = samples();
    const ProcessResult alone = run_magcald({"fit", "--method", "seed", "--input", input, "--output", path("c.conf"),
                                             "--latitude", "52"});
    EXPECT_EQ(alone.exit_code, 2);
    EXPECT_THAT(alone.err, HasSubstr("--longitude"));
    const ProcessResult range = run_magcald({"fit", "--method", "seed", "--input", input, "--output", path("c.conf"),
                                             "--latitude", "95", "--longitude", "4"});
    EXPECT_EQ(range.exit_code, 2);
    const ProcessResult no_model = run_magcald({"fit", "--method", "six-face", "--input", input, "--output",
                                                path("c.conf"), "--latitude", "52", "--longitude", "4", "--model",
                                                path("none.COF")});
    EXPECT_EQ(no_model.exit_code, 1);
    EXPECT_THAT(no_model.err, HasSubstr("no World Magnetic Model file found: tried " + path("none.COF")));
    EXPECT_FALSE(std::filesystem::exists(path("c.conf")));
}

TEST_F(CliTest, CalibrateTakesThePlaceFromTheDaemonConfigOrTheCommandLine) {
    // The daemon config's [Location]: the simulated brick (50 uT) in Leiden.
    write("magcald.conf", "[Location]\nLatitude=52.16\nLongitude=4.49\n");
    const auto from_config = run_magcald({"calibrate", "--yes", "--device", "sim", "--method", "seed", "--samples",
                                          "20", "--config", path("magcald.conf"), "--output", path("cal.conf"),
                                          "--bus", "unix:path=" + path("no-bus")},
                                         kFastSimModelEnv, std::chrono::seconds(90));
    ASSERT_EQ(from_config.exit_code, 0) << from_config.out << from_config.err;
    EXPECT_THAT(from_config.out, HasSubstr("Expected:      "));
    const Calibration cal = io::load_calibration(path("cal.conf"));
    ASSERT_TRUE(cal.location);
    EXPECT_EQ(cal.location->latitude_deg, 52.16);
    EXPECT_NEAR(*cal.expected_field_ut, model_total_ut(52.16, 4.49), 1e-9);

    // --latitude/--longitude win over the config: Sao Paulo's 23 uT refuses the 50 uT brick.
    const auto refused = run_magcald({"calibrate", "--yes", "--device", "sim", "--method", "seed", "--samples", "20",
                                      "--config", path("magcald.conf"), "--output", path("sp.conf"), "--latitude",
                                      "-23.55", "--longitude", "-46.63", "--bus", "unix:path=" + path("no-bus")},
                                     kFastSimModelEnv, std::chrono::seconds(90));
    EXPECT_EQ(refused.exit_code, 1);
    EXPECT_THAT(refused.err, AllOf(HasSubstr("the field in these readings is"), HasSubstr("uT is expected at this place"),
                                   HasSubstr("latitude -23.55 deg")));
    EXPECT_FALSE(std::filesystem::exists(path("sp.conf")));
}

TEST_F(CliTest, CalibrateGoesOnWithoutTheConfigsPlaceWhenTheModelIsMissing) {
    write("magcald.conf", "[Location]\nLatitude=52.16\nLongitude=4.49\nModel=" + path("none.COF") + "\n");
    const auto r = run_magcald({"calibrate", "--yes", "--device", "sim", "--method", "seed", "--samples", "20",
                                "--config", path("magcald.conf"), "--output", path("cal.conf"), "--bus",
                                "unix:path=" + path("no-bus")},
                               {"MAGCALD_SIM_SPEED=10"}, std::chrono::seconds(90));
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_THAT(r.out, HasSubstr("Warning: the daemon config's location gives no expected field"));
    EXPECT_FALSE(io::load_calibration(path("cal.conf")).expected_field_ut);
}

}  // namespace
}  // namespace magcald::test
