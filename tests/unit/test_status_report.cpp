// `magcald status`'s screen from a daemon's properties: every part a person looks for, and
// what it says when a value is missing or unknown.
#include "magcald/cli/status_report.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace magcald::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr std::uint64_t kNow = 1798097724000000;  // 2026-12-24T07:35:24Z
constexpr std::uint64_t kDay = 86400ull * 1000000ull;
const double kNaN = std::nan("");

BusProperties calibrated_daemon() {
    return {{"Heading", 123.456},
            {"TrueHeading", 126.006},
            {"Declination", 2.55},
            {"DeclinationSource", std::string("model")},
            {"State", std::string("running")},
            {"StateDetail", std::string("")},
            {"Calibrated", true},
            {"CalibrationMethod", std::string("six-face")},
            {"CalibrationTimeUSec", std::uint64_t{kNow - 3 * kDay - 5000000}},
            {"CalibrationExpectedErrorDeg", 0.314},
            {"CalibrationPath", std::string("/var/lib/magcald/calibration.conf")},
            {"Chip", std::string("HMC5883L")},
            {"Device", std::string("/dev/i2c-1")},
            {"Address", std::uint64_t{0x1e}},
            {"SampleRate", 75.0},
            {"Pitch", 1.25},
            {"Roll", -0.04},
            {"TiltState", std::string("steady")},
            {"TiltDetail", std::string("")},
            {"AccelerometerChip", std::string("MPU6050")},
            {"AccelerometerAddress", std::uint64_t{0x68}},
            {"FilterState", std::string("running")},
            {"FilterDetail", std::string("")},
            {"RateOfTurn", 0.31},
            {"Location", std::vector<double>{52.52, -13.405, 0.034}},
            {"LocationDetail", std::string("WMM2025 at 52.52 N 13.405 W for 2026-12-24")},
            {"FieldStrength", 48.31},
            {"ExpectedFieldStrength", 49.12},
            {"Disturbance", -1.65}};
}

TEST(StatusReport, ShowsEveryPartOfACalibratedDaemonWithAnAccelerometerAndAGyroscope) {
    const std::string screen = status_report(calibrated_daemon(), kNow, "the system bus (:1.42)");
    EXPECT_THAT(screen, HasSubstr("magcald on the system bus (:1.42)\n"));
    EXPECT_THAT(screen, HasSubstr("State:         running\n"));
    EXPECT_THAT(screen, HasSubstr("Heading:       123.5° magnetic\n"));
    EXPECT_THAT(screen, HasSubstr("True heading:  126.0°\n"));
    EXPECT_THAT(screen, HasSubstr("Declination:   +2.5° (from the World Magnetic Model at the location)\n"));
    EXPECT_THAT(screen, HasSubstr("Tilt:          pitch 1.2°, roll 0.0° (steady)\n")) << "no -0.0";
    EXPECT_THAT(screen, HasSubstr("Gyroscope:     attitude filter running, rate of turn 0.3°/s\n"));
    EXPECT_THAT(screen, HasSubstr("Calibration:   six-face, made 3 days ago (2026-12-21T07:35:19Z)\n"));
    EXPECT_THAT(screen, HasSubstr("               expected heading error 0.31° RMS\n"));
    EXPECT_THAT(screen, HasSubstr("               /var/lib/magcald/calibration.conf\n"));
    EXPECT_THAT(screen, HasSubstr("Chip:          HMC5883L at 0x1e on /dev/i2c-1, 75 samples/s\n"));
    EXPECT_THAT(screen, HasSubstr("Accelerometer: MPU6050 at 0x68\n"));
    EXPECT_THAT(screen, HasSubstr("Location:      52.5200° N, 13.4050° W, 0.034 km\n"));
    EXPECT_THAT(screen, HasSubstr("               WMM2025 at 52.52 N 13.405 W for 2026-12-24\n"));
    EXPECT_THAT(screen, HasSubstr("Field:         48.3 uT (expected 49.1 uT, -1.6 %)\n"));
}

TEST(StatusReport, SaysWhyThereIsNoHeadingAndWhatIsMissing) {
    BusProperties p{{"Heading", kNaN},
                    {"TrueHeading", kNaN},
                    {"Declination", 0.0},
                    {"DeclinationSource", std::string("config")},
                    {"State", std::string("no-device")},
                    {"StateDetail", std::string("no HMC5883L answers at 0x1e on /dev/i2c-1")},
                    {"Calibrated", false},
                    {"CalibrationMethod", std::string("identity")},
                    {"CalibrationTimeUSec", std::uint64_t{0}},
                    {"CalibrationPath", std::string("/var/lib/magcald/calibration.conf")},
                    {"Chip", std::string("")},
                    {"Device", std::string("/dev/i2c-1")},
                    {"Address", std::uint64_t{0}},
                    {"TiltState", std::string("none")},
                    {"AccelerometerChip", std::string("")},
                    {"FilterState", std::string("none")},
                    {"Location", std::vector<double>{kNaN, kNaN, kNaN}},
                    {"FieldStrength", kNaN}};
    const std::string screen = status_report(p, kNow, "the system bus (:1.7)");
    EXPECT_THAT(screen, HasSubstr("State:         no-device\n               no HMC5883L answers at 0x1e on /dev/i2c-1\n"));
    EXPECT_THAT(screen, HasSubstr("Heading:       none (no valid sample: see State)\n"));
    EXPECT_THAT(screen, Not(HasSubstr("True heading"))) << "NaN is not shown as a number";
    EXPECT_THAT(screen, HasSubstr("Declination:   0.0° (from the config's Declination=, 0 when unset)\n"));
    EXPECT_THAT(screen, HasSubstr("Tilt:          not measured (no accelerometer"));
    EXPECT_THAT(screen, Not(HasSubstr("Gyroscope:"))) << "no gyroscope, no filter line";
    EXPECT_THAT(screen, HasSubstr("Calibration:   none: the raw field is used (run magcald calibrate)\n"));
    EXPECT_THAT(screen, HasSubstr("Chip:          not found yet on /dev/i2c-1\n"));
    EXPECT_THAT(screen, HasSubstr("Accelerometer: none\n"));
    EXPECT_THAT(screen, HasSubstr("Location:      not set"));
    EXPECT_THAT(screen, Not(HasSubstr("Field:")));
    EXPECT_THAT(screen, Not(HasSubstr("nan")));
}

TEST(StatusReport, AnUnknownTiltGivesItsReasonAsTheMissingHeadings) {
    BusProperties p = calibrated_daemon();
    for (NamedBusValue& v : p) {
        if (v.name == "Heading" || v.name == "Pitch" || v.name == "Roll") v.value = kNaN;
        if (v.name == "TiltState") v.value = std::string("unknown");
        if (v.name == "TiltDetail") v.value = std::string("accelerating at 0.4 g for 3 s");
    }
    const std::string screen = status_report(p, kNow, "x");
    EXPECT_THAT(screen, HasSubstr("Heading:       none: accelerating at 0.4 g for 3 s\n"));
    EXPECT_THAT(screen, HasSubstr("Tilt:          unknown\n               accelerating at 0.4 g for 3 s\n"));
}

TEST(StatusReport, AHeadingJustUnder360ShowsAsZero) {
    BusProperties p = calibrated_daemon();
    p[0].value = 359.96;
    EXPECT_THAT(status_report(p, kNow, "x"), HasSubstr("Heading:       0.0° magnetic\n"));
}

TEST(StatusReport, ACalibrationOfUnknownDateAndErrorSaysSo) {
    BusProperties p = calibrated_daemon();
    for (NamedBusValue& v : p) {
        if (v.name == "CalibrationTimeUSec") v.value = std::uint64_t{0};
        if (v.name == "CalibrationExpectedErrorDeg") v.value = kNaN;
    }
    const std::string screen = status_report(p, kNow, "x");
    EXPECT_THAT(screen, HasSubstr("Calibration:   six-face, made at an unknown time\n"));
    EXPECT_THAT(screen, HasSubstr("expected heading error unknown\n"));
}

TEST(StatusReport, AnOlderDaemonWithoutTheNewerPropertiesStillGetsAScreen) {
    const BusProperties p{{"Heading", 10.0}, {"State", std::string("running")}};
    const std::string screen = status_report(p, kNow, "x");
    EXPECT_THAT(screen, HasSubstr("Heading:       10.0° magnetic\n"));
    EXPECT_THAT(screen, Not(HasSubstr("Tilt:")));
    EXPECT_THAT(screen, Not(HasSubstr("Accelerometer:")));
}

TEST(DescribeAge, CountsInTheUnitAPersonWouldUse) {
    const std::uint64_t s = 1000000;
    EXPECT_EQ(describe_age(kNow, kNow), "just now");
    EXPECT_EQ(describe_age(kNow - 9 * s, kNow), "just now");
    EXPECT_EQ(describe_age(kNow - 45 * s, kNow), "45 seconds ago");
    EXPECT_EQ(describe_age(kNow - 119 * s, kNow), "119 seconds ago");
    EXPECT_EQ(describe_age(kNow - 120 * s, kNow), "2 minutes ago");
    EXPECT_EQ(describe_age(kNow - 61 * 60 * s, kNow), "61 minutes ago");
    EXPECT_EQ(describe_age(kNow - 2 * 3600 * s, kNow), "2 hours ago");
    EXPECT_EQ(describe_age(kNow - 47 * 3600 * s, kNow), "47 hours ago");
    EXPECT_EQ(describe_age(kNow - 2 * kDay, kNow), "2 days ago");
    EXPECT_EQ(describe_age(kNow - 400 * kDay, kNow), "400 days ago");
    EXPECT_EQ(describe_age(kNow + 30 * s, kNow), "just now") << "a little clock skew";
    EXPECT_EQ(describe_age(kNow + kDay, kNow), "in the future (is the clock right?)");
}

TEST(NotRunningMessage, NamesTheBusTheNameAndHowToStartIt) {
    EXPECT_EQ(not_running_message("system"),
              "magcald is not running on the system bus (no owner of org.magcald.Magnetometer1): start it with "
              "systemctl start magcald");
    EXPECT_THAT(not_running_message("session"), HasSubstr("magcald run --bus session"));
    EXPECT_THAT(not_running_message("unix:path=/run/x"),
                HasSubstr("not running on the bus unix:path=/run/x (no owner of org.magcald.Magnetometer1)"));
}

}  // namespace
}  // namespace magcald::cli
