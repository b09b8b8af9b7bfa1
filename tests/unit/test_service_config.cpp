// The daemon's config parser.
#include "magcald/core/error.hpp"
#include "magcald/io/files.hpp"
#include "magcald/service/config.hpp"
#include "test_errors_support.hpp"
#include "test_paths.hpp"

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/core.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <cmath>

namespace magcald::service {
namespace {

using test::config_error_of;
using ::testing::HasSubstr;

TEST(ServiceConfig, EmptyTextGivesTheDocumentedDefaults) {
    const DaemonConfig c = parse_config("", "test.conf");
    EXPECT_EQ(c.device, "/dev/i2c-1");
    EXPECT_EQ(c.address, std::nullopt) << "the chip's own address";
    EXPECT_EQ(c.chip, std::nullopt) << "Chip=auto";
    EXPECT_EQ(c.gain_lsb_per_gauss, std::nullopt) << "the chip's default gain";
    EXPECT_EQ(c.averaging, std::nullopt);
    EXPECT_EQ(c.oversampling, std::nullopt);
    EXPECT_EQ(c.sample_rate_hz, 15.0);
    EXPECT_EQ(c.declination_deg, 0.0);
    EXPECT_EQ(c.signal_rate_hz, 10.0);
    EXPECT_EQ(c.calibration_path, default_calibration_path());
    EXPECT_TRUE(c.mount_matrix().isIdentity(1e-12));
}

TEST(ServiceConfig, EveryKeyIsRead) {
    const DaemonConfig c = parse_config(
        "# comment\n[Sensor]\nDevice=/dev/i2c-3\nAddress=0x1f\nChip=hmc5883l\nGain=440\nAveraging=2\n"
        "SampleRate=75\nMountRotation=0 180 90\n[Compass]\nDeclination=-3.5 ; inline\n"
        "[Service]\nSignalRate=2\nCalibrationPath=/tmp/x.conf\n",
        "test.conf");
    EXPECT_EQ(c.device, "/dev/i2c-3");
    EXPECT_EQ(c.address, 0x1F);
    EXPECT_EQ(c.chip, ChipModel::Hmc5883l);
    EXPECT_EQ(c.gain_lsb_per_gauss, 440.0);
    EXPECT_EQ(c.averaging, 2);
    EXPECT_EQ(c.sample_rate_hz, 75.0);
    EXPECT_EQ(c.declination_deg, -3.5);
    EXPECT_EQ(c.signal_rate_hz, 2.0);
    EXPECT_EQ(c.calibration_path, "/tmp/x.conf");
    // Yaw 90 after pitch 180: sensor x -> body -y... checked on a vector.
    const Eigen::Vector3d x = c.mount_matrix() * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(x.x(), 0, 1e-12);
    EXPECT_NEAR(x.y(), -1, 1e-12);
    EXPECT_NEAR(x.z(), 0, 1e-12);
}

TEST(ServiceConfig, BadValuesNameTheFileLineAndKey) {
    EXPECT_EQ(config_error_of("[Sensor]\nSampleRate=0\n"),
              "test.conf:2: [Sensor] SampleRate=0: must be at least 0.1 and at most 200 (Hz; the HMC5883L stops at 75)");
    // Chip=auto: a gain no chip has names both chips' gains.
    EXPECT_EQ(config_error_of("\n[Sensor]\nGain=1000\n"),
              "test.conf:3: [Sensor] Gain=1000: the HMC5883L has no gain 1000 LSB/gauss: choose one of 1370 1090 820 660 "
              "440 390 330 230; the QMC5883L has no gain 1000 LSB/gauss: choose 12000 (2 G range) or 3000 (8 G range)");
    EXPECT_THAT(config_error_of("[Sensor]\nAddress=0x80\n"), HasSubstr(":2: [Sensor] Address=0x80: must be a 7-bit"));
    EXPECT_THAT(config_error_of("[Sensor]\nAddress=zz\n"), HasSubstr("not an address"));
    EXPECT_THAT(config_error_of("[Sensor]\nAveraging=3\n"), HasSubstr(":2: [Sensor] Averaging=3: the HMC5883L cannot average 3 measurements: choose 1, 2, 4 or 8"));
    EXPECT_THAT(config_error_of("[Sensor]\nChip=QMC5883X\n"), HasSubstr("unknown chip (supported: auto, HMC5883L, QMC5883L)"));
    EXPECT_THAT(config_error_of("[Sensor]\nMountRotation=1 2\n"), HasSubstr("three angles"));
    EXPECT_THAT(config_error_of("[Sensor]\nMountRotation=1 2 3 4\n"), HasSubstr("three angles"));
    EXPECT_THAT(config_error_of("[Sensor]\nDevice=\n"), HasSubstr("needs a device path"));
    EXPECT_THAT(config_error_of("[Compass]\nDeclination=nan\n"), HasSubstr("Declination=nan: not a finite number"));
    EXPECT_THAT(config_error_of("[Compass]\nDeclination=200\n"), HasSubstr("must be in [-180, 180]"));
    EXPECT_THAT(config_error_of("[Compass]\nDeclination=1x\n"), HasSubstr("not a number"));
    EXPECT_THAT(config_error_of("[Service]\nSignalRate=0\n"), HasSubstr("must be in [0.1, 1000]"));
    EXPECT_THAT(config_error_of("[Service]\nCalibrationPath=rel.conf\n"), HasSubstr("must be an absolute path"));
}

TEST(ServiceConfig, UnknownKeysSectionsDuplicatesAndJunkAreErrors) {
    EXPECT_EQ(config_error_of("[Sensor]\nRate=15\n"), "test.conf:2: [Sensor] Rate=15: unknown key in [Sensor] (expected Device, Address, Chip, "
              "Gain, Averaging, Oversampling, SampleRate or MountRotation)");
    EXPECT_THAT(config_error_of("[Daemon]\nX=1\n"), HasSubstr("test.conf:2: [Daemon] X=1: unknown section"));
    EXPECT_THAT(config_error_of("Device=/dev/i2c-1\n"), HasSubstr("test.conf:1: [] Device=/dev/i2c-1: unknown section"));
    EXPECT_EQ(config_error_of("[Compass]\nDeclination=1\n[Compass]\nDeclination=2\n"),
              "test.conf:4: [Compass] Declination=2: set twice");
    EXPECT_THAT(config_error_of("[Sensor]\njunk line\n"),
                HasSubstr("test.conf:2: 'junk line' is not a Key=value line, a [Section] header or a comment"));
    // An indented line is a key of its own, never a continuation of the value above it.
    const DaemonConfig indented = parse_config("[Sensor]\nSampleRate=15\n  Averaging=2\n", "test.conf");
    EXPECT_EQ(indented.sample_rate_hz, 15.0);
    EXPECT_EQ(indented.averaging, 2);
}

// inih split a line longer than its 200-byte buffer and read the rest as a line of its own: a
// long comment could carry a live key. The whole line is one comment now.
TEST(ServiceConfig, ALongCommentStaysAComment) {
    const DaemonConfig c =
        parse_config("[Sensor]\n# " + std::string(300, 'x') + "SampleRate=75\nAveraging=2\n", "test.conf");
    EXPECT_EQ(c.sample_rate_hz, 15.0) << "the SampleRate at the end of the comment is not live";
    EXPECT_EQ(c.averaging, 2);
    EXPECT_THAT(config_error_of("[Sensor]\n# " + std::string(5000, 'x') + "\n"),
                HasSubstr("test.conf:2: line is 5002 bytes long; at most 4096 are allowed"));
}

TEST(ServiceConfig, ANulByteOrCrOnlyLinesAreErrors) {
    EXPECT_THAT(config_error_of(std::string("[Sensor]\nDevice=/dev/i2c-1\0x\n", 29)),
                HasSubstr("test.conf:2: contains a NUL byte"));
    EXPECT_THAT(config_error_of("[Sensor]\rSampleRate=10\r"), HasSubstr("lines end in CR only"));
}

// A tiny rate overflowed the sample period (undefined behaviour); now it is refused.
// Each chip's own rules, naming the values that chip allows and the line at fault.
TEST(ServiceConfig, SensorKeysAreCheckedAgainstTheChipInUse) {
    EXPECT_EQ(config_error_of("[Sensor]\nChip=qmc5883l\nGain=1090\n"),
              "test.conf:3: [Sensor] Gain=1090: the QMC5883L has no gain 1090 LSB/gauss: choose 12000 (2 G range) or "
              "3000 (8 G range)");
    EXPECT_EQ(config_error_of("[Sensor]\nChip=hmc5883l\nGain=12000\n"),
              "test.conf:3: [Sensor] Gain=12000: the HMC5883L has no gain 12000 LSB/gauss: choose one of 1370 1090 "
              "820 660 440 390 330 230");
    EXPECT_THAT(config_error_of("[Sensor]\nChip=qmc5883l\nAveraging=8\n"),
                HasSubstr(":3: [Sensor] Averaging=8: the QMC5883L has no on-chip averaging (Averaging=8); its "
                          "over-sample ratio (Oversampling=) is 64, 128, 256 or 512"));
    EXPECT_THAT(config_error_of("[Sensor]\nChip=qmc5883l\nOversampling=100\n"),
                HasSubstr(":3: [Sensor] Oversampling=100: the QMC5883L has no over-sample ratio 100: choose 64, 128, "
                          "256 or 512"));
    EXPECT_THAT(config_error_of("[Sensor]\nChip=hmc5883l\nOversampling=64\n"),
                HasSubstr(":3: [Sensor] Oversampling=64: the HMC5883L has no over-sample ratio"));
    EXPECT_THAT(config_error_of("[Sensor]\nChip=hmc5883l\nSampleRate=100\n"),
                HasSubstr(":3: [Sensor] SampleRate=100: the HMC5883L measures at most 75 times a second"));
    // The QMC5883L goes to 200 Hz; with Chip=auto a rate some chip reaches waits for the chip found.
    EXPECT_EQ(parse_config("[Sensor]\nChip=qmc5883l\nSampleRate=150\nOversampling=64\nGain=3000\n", "t").oversampling, 64);
    EXPECT_EQ(parse_config("[Sensor]\nSampleRate=150\n", "t").sample_rate_hz, 150);
    // Averaging (HMC only) with Oversampling (QMC only): no chip takes both.
    EXPECT_THAT(config_error_of("[Sensor]\nAveraging=2\nOversampling=64\n"), HasSubstr("no chip takes these settings together"));
    EXPECT_EQ(parse_config("[Sensor]\nChip=auto\nAddress=0x0e\n", "t").address, 0x0e);
}

TEST(ServiceConfig, ASampleRateTooSmallForAPeriodIsRefused) {
    EXPECT_THAT(config_error_of("[Sensor]\nSampleRate=1e-300\n"), HasSubstr("must be at least 0.1 and at most 200"));
    EXPECT_EQ(parse_config("[Sensor]\nSampleRate=0.1\n", "t").sample_rate_hz, 0.1);
}

// The chip's fastest output rate is the ceiling: each chip's own when it is named (75 Hz is
// taken, anything above refused), the fastest chip's (200 Hz) for Chip=auto.
TEST(ServiceConfig, ASampleRateAboveTheChipsFastestIsRefused) {
    EXPECT_EQ(parse_config("[Sensor]\nChip=hmc5883l\nSampleRate=75\n", "t").sample_rate_hz, 75.0);
    for (const char* rate : {"75.5", "76", "100"})
        EXPECT_EQ(config_error_of(std::string("[Sensor]\nChip=hmc5883l\nSampleRate=") + rate + "\n"),
                  std::string("test.conf:3: [Sensor] SampleRate=") + rate +
                      ": the HMC5883L measures at most 75 times a second (output rates 0.75, 1.5, 3, 7.5, 15, "
                      "30, 75 Hz): a sample rate of " + rate + " Hz is out of reach")
            << rate;
    EXPECT_EQ(parse_config("[Sensor]\nSampleRate=200\n", "t").sample_rate_hz, 200.0);
    for (const char* rate : {"200.5", "1000"})
        EXPECT_EQ(config_error_of(std::string("[Sensor]\nSampleRate=") + rate + "\n"),
                  std::string("test.conf:2: [Sensor] SampleRate=") + rate +
                      ": must be at least 0.1 and at most 200 (Hz; the HMC5883L stops at 75)")
            << rate;
}

// The iio-sensor-proxy compass interface is off unless asked for.
TEST(ServiceConfig, CompatSensorProxyIsOffByDefaultAndTakesYesOrNo) {
    EXPECT_FALSE(parse_config("", "test.conf").sensor_proxy);
    EXPECT_TRUE(parse_config("[Compat]\nSensorProxy=yes\n", "test.conf").sensor_proxy);
    EXPECT_TRUE(parse_config("[Compat]\nSensorProxy=Yes\n", "test.conf").sensor_proxy);
    EXPECT_FALSE(parse_config("[Compat]\nSensorProxy=no\n", "test.conf").sensor_proxy);
    EXPECT_EQ(config_error_of("[Compat]\nSensorProxy=1\n"), "test.conf:2: [Compat] SensorProxy=1: must be yes or no");
    EXPECT_EQ(config_error_of("[Compat]\nGpsd=yes\n"), "test.conf:2: [Compat] Gpsd=yes: unknown key in [Compat] (expected SensorProxy)");
}
// The refusals of an unknown key or section list what the parser takes (a mistyped key is
// answered with what it could have been; the man-page check reads its lists from them). Every
// quoted capitalised word in config.cpp, where every key and section name is a literal, is
// tried as a key of every section and as a section: the parser takes it exactly where the
// refusal lists it, so the lists cannot drift from the parser.
std::vector<std::string> listed_in_refusal(const std::string& error) {
    const auto open = error.rfind("(expected ");
    if (open == std::string::npos || !error.ends_with(')')) return {};
    std::string list = error.substr(open + 10, error.size() - open - 11);
    for (const std::string separator : {", ", " or "})
        for (auto at = list.find(separator); at != std::string::npos; at = list.find(separator))
            list.replace(at, separator.size(), " ");
    std::vector<std::string> items;
    std::istringstream words(list);
    for (std::string word; words >> word;) items.push_back(word);
    return items;
}

// What parsing "[section]\nkey=magcald-probe" says: "" when taken, else the refusal.
std::string probe(const std::string& section, const std::string& key) {
    try {
        parse_config(fmt::format("[{}]\n{}=magcald-probe\n", section, key), "probe.conf");
        return "";
    } catch (const ParseError& e) {
        return e.what();
    }
}

TEST(ServiceConfigKeys, TheRefusalsListExactlyTheSectionsAndKeysTheParserTakes) {
    const std::string text = io::read_file(std::string(magcald::test_paths::source_dir()) + "/src/service/config.cpp");
    std::set<std::string> words{"ZzzNoSuchName"};
    const std::regex quoted(R"re("([A-Z][A-Za-z0-9]+)")re");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), quoted); it != std::sregex_iterator(); ++it)
        words.insert((*it)[1]);
    ASSERT_GT(words.size(), 30U);

    std::vector<std::string> sections;
    for (const std::string& item : listed_in_refusal(probe("ZzzNoSuchName", "Device")))
        sections.push_back(item.substr(1, item.size() - 2));  // "[Sensor]" -> "Sensor"
    EXPECT_EQ(sections, (std::vector<std::string>{"Sensor", "Compass", "Location", "Accelerometer", "Gyroscope",
                                                  "Service", "Nmea", "Compat"}));
    for (const std::string& word : words) {
        const bool listed = std::find(sections.begin(), sections.end(), word) != sections.end();
        EXPECT_EQ(probe(word, "ZzzNoSuchName").find("unknown section") == std::string::npos, listed) << "[" << word << "]";
    }
    std::size_t keys = 0;
    for (const std::string& section : sections) {
        const std::vector<std::string> listed = listed_in_refusal(probe(section, "ZzzNoSuchName"));
        EXPECT_FALSE(listed.empty()) << "[" << section << "]";
        keys += listed.size();
        for (const std::string& word : words) {
            const bool is_listed = std::find(listed.begin(), listed.end(), word) != listed.end();
            const std::string said = probe(section, word);
            EXPECT_EQ(said.find("unknown key") == std::string::npos, is_listed)
                << "[" << section << "] " << word << "=: " << said;
        }
    }
    EXPECT_GE(keys, 30U);  // 34 today: the test cannot pass having tried nothing
}


TEST(ServiceConfig, LoadConfigMissingFileIsDefaultsOnlyWhenAllowed) {
    EXPECT_EQ(load_config("/nonexistent/magcald.conf", true).sample_rate_hz, 15.0);
    EXPECT_THROW(load_config("/nonexistent/magcald.conf", false), Error);
}

}  // namespace
}  // namespace magcald::service

namespace magcald::service {
namespace {

// The unit's StateDirectory= is where systemd lets the daemon write, under /var/lib whatever the
// install prefix; calibrate and the daemon default to the same file there (a /usr/local build
// once defaulted to /usr/local/var/lib/..., which the daemon could not write).
TEST(ServiceConfigPaths, TheDefaultCalibrationIsInTheUnitsStateDirectory) {
    std::ifstream unit(std::string(magcald::test_paths::source_dir()) + "/systemd/magcald.service");
    ASSERT_TRUE(unit) << "systemd/magcald.service";
    std::string line;
    std::string state_directory;
    while (std::getline(unit, line)) {
        if (line.starts_with("StateDirectory=")) state_directory = line.substr(std::string("StateDirectory=").size());
    }
    ASSERT_FALSE(state_directory.empty());
    EXPECT_EQ(default_calibration_path(), "/var/lib/" + state_directory + "/calibration.conf");
}

}  // namespace
}  // namespace magcald::service
