// `magcald field`: the real binary, NOAA's test points through the command, dates, refusals,
// and where it finds the model file.
#include "cli_fixture.hpp"
#include "cli_process.hpp"

#include "magcald/io/files.hpp"
#include "magcald/io/wmm_file.hpp"

#include <gmock/gmock.h>

#include <ctime>
#include <sstream>

namespace magcald::test {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

constexpr const char* kHeader = "declination,inclination,horizontal,north,east,down,total";

// The one data row of field's output, as numbers (NaN for an empty field).
std::vector<double> row_of(const ProcessResult& r) {
    const std::vector<std::string> lines = lines_of(r.out);
    EXPECT_EQ(lines.size(), 2u) << r.out << r.err;
    if (lines.size() != 2u) return {};
    EXPECT_EQ(lines[0], kHeader);
    std::vector<double> values;
    std::stringstream fields(lines[1]);
    for (std::string field; std::getline(fields, field, ',');) {
        values.push_back(field.empty() ? std::nan("") : std::stod(field));
    }
    if (lines[1].ends_with(',')) values.push_back(std::nan(""));
    EXPECT_EQ(values.size(), 7u) << lines[1];
    return values;
}

ProcessResult field(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
    std::vector<std::string> all{"field"};
    all.insert(all.end(), args.begin(), args.end());
    return run_magcald(all, env);
}

struct NoaaRow {
    std::string year, altitude, latitude, longitude;
    std::vector<double> expected;  // D I (2 decimals) H X Y Z F
};

// Rows of tests/data/wmm/WMM2025_TestValues.txt: the north pole region, the far south, an
// integer-date row, the end of the validity.
const std::vector<NoaaRow> kNoaaRows{
    {"2025.0", "28", "89", "-121",
     {-99.77, 88.47, 1504.298146, -255.388723, -1482.460628, 56194.288771, 56214.419888}},
    {"2026.5", "12", "-79", "115",
     {-137.58, -77.37, 13023.480845, -9613.650418, -8785.714482, -58104.306533, 59545.961164}},
    {"2027.0", "44", "22", "174", {6.46, 31.89, 28867.487799, 28683.972510, 3249.857362, 17961.198575, 33999.066253}},
    {"2029.5", "77", "-18", "138",
     {4.45, -47.55, 31847.600506, 31751.497580, 2472.257962, -34817.395113, 47186.021876}},
};

TEST(CliField, ReproducesNoaaTestPointsToThePrintedPrecision) {
    for (const NoaaRow& p : kNoaaRows) {
        const ProcessResult r = field({"--latitude", p.latitude, "--longitude", p.longitude, "--altitude-km",
                                       p.altitude, "--date", p.year});
        ASSERT_EQ(r.exit_code, 0) << r.err;
        EXPECT_THAT(r.err, IsEmpty());
        const std::vector<double> got = row_of(r);
        ASSERT_EQ(got.size(), 7u);
        // D and I: NOAA prints 2 decimals, field 4; the intensities: field prints 1 decimal.
        for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(got[i], p.expected[i], 0.005 + 0.00005) << p.year << " " << i;
        for (std::size_t i = 2; i < 7; ++i) EXPECT_NEAR(got[i], p.expected[i], 0.05 + 1e-6) << p.year << " " << i;
    }
}

TEST(CliField, AcceptsACalendarDateAndAltitudeDefaultsToZero) {
    // In the leap year 2028, July 2 starts day 184: 183 / 366 = 2028.5. Altitude 0 when not given.
    const ProcessResult by_date = field({"--latitude", "45", "--longitude", "7", "--date", "2028-07-02"});
    const ProcessResult by_year =
        field({"--latitude", "45", "--longitude", "7", "--altitude-km", "0", "--date", "2028.5"});
    ASSERT_EQ(by_date.exit_code, 0) << by_date.err;
    EXPECT_EQ(by_date.out, by_year.out);
}

std::string today_utc() {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char text[16];
    std::strftime(text, sizeof text, "%Y-%m-%d", &utc);
    return text;
}

TEST(CliField, DateDefaultsToTodayUtc) {
    const std::string before = today_utc();
    const ProcessResult implicit =
        field({"--latitude", "52", "--longitude", "0", "--allow-outside-validity"});  // still right after 2030
    const std::string after = today_utc();
    ASSERT_EQ(implicit.exit_code, 0) << implicit.err;
    const auto with_date = [](const std::string& date) {
        return field({"--latitude", "52", "--longitude", "0", "--date", date, "--allow-outside-validity"}).out;
    };
    EXPECT_TRUE(implicit.out == with_date(before) || implicit.out == with_date(after)) << implicit.out;
    EXPECT_NE(implicit.out, with_date("2025.0"));  // the date matters (the field changes by nT a year)
}

TEST(CliField, RefusesADateOutsideTheModelNamingTheRangeAndTheOverride) {
    const ProcessResult r = field({"--latitude", "45", "--longitude", "7", "--date", "2031-01-01"});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.out, IsEmpty());
    EXPECT_THAT(r.err, AllOf(HasSubstr("magcald: --date 2031-01-01: date 2031 is outside"), HasSubstr("WMM-2025, 2025.0 to 2030.0"),
                             HasSubstr("--allow-outside-validity")));

    const ProcessResult allowed =
        field({"--latitude", "45", "--longitude", "7", "--date", "2031-01-01", "--allow-outside-validity"});
    EXPECT_EQ(allowed.exit_code, 0) << allowed.err;
    EXPECT_THAT(allowed.err, AllOf(HasSubstr("magcald: warning:"), HasSubstr("extrapolated")));
    EXPECT_EQ(row_of(allowed).size(), 7u);
}

TEST(CliField, BadOptionValuesAreUsageErrorsNamingTheOptionAndRange) {
    const std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> cases{
        {{"--latitude", "91", "--longitude", "0"}, {"--latitude", "91 is out of range (a number from -90 to 90 deg)"}},
        {{"--latitude", "north", "--longitude", "0"}, {"--latitude", "north is not a number (a number from -90 to 90 deg)"}},
        {{"--latitude", "nan", "--longitude", "0"}, {"--latitude", "nan is not a number"}},
        {{"--latitude", "0", "--longitude", "-181"}, {"--longitude", "-181 is out of range (a number from -180 to 360 deg)"}},
        {{"--latitude", "0", "--longitude", "0", "--altitude-km", "900"}, {"--altitude-km", "900 is out of range (a number from -1 to 850 km)"}},
        {{"--latitude", "0", "--longitude", "0", "--date", "2026-13-01"}, {"--date", "month 13 is outside 1..12"}},
        {{"--latitude", "0", "--longitude", "0", "--date", "soon"}, {"--date", "YYYY-MM-DD"}},
        {{"--longitude", "0"}, {"--latitude is required"}},
    };
    for (const auto& [args, words] : cases) {
        const ProcessResult r = field(args);
        EXPECT_EQ(r.exit_code, kUsageError) << args[1];
        for (const std::string& word : words) EXPECT_THAT(r.err, HasSubstr(word));
        EXPECT_THAT(r.out, IsEmpty());
    }
}

TEST(CliField, AtAGeographicPoleTheDeclinationIsLeftEmpty) {
    const ProcessResult r = field({"--latitude", "90", "--longitude", "0", "--date", "2026.0"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<double> got = row_of(r);
    ASSERT_EQ(got.size(), 7u);
    EXPECT_TRUE(std::isnan(got[0]));
    EXPECT_GT(got[1], 80.0);  // steep inclination, positive (down) in the north
    EXPECT_THAT(r.err, HasSubstr("no declination at a geographic pole"));
}

class CliFieldModelFile : public CliTest {
protected:
    // The shipped coefficients with the dipole term g(1,0) halved: a model that gives a
    // visibly different field, to tell which file was read.
    std::string altered_model() {
        std::string text = io::read_file(magcald::io::source_tree_wmm_file());
        const std::string dipole = "-29351.8";
        text.replace(text.find(dipole), dipole.size(), "-14675.9");
        return write("altered.COF", text);
    }
    static std::vector<std::string> place() { return {"--latitude", "0", "--longitude", "0", "--date", "2026.0"}; }
    ProcessResult with_model(const std::vector<std::string>& extra, const std::vector<std::string>& env = {}) {
        std::vector<std::string> args = place();
        args.insert(args.end(), extra.begin(), extra.end());
        return field(args, env);
    }
};

TEST_F(CliFieldModelFile, ModelOptionComesFirstThenTheEnvironmentThenTheDefault) {
    const std::string altered = altered_model();
    const std::string shipped = with_model({}).out;
    const std::string from_env = with_model({}, {"MAGCALD_WMM_FILE=" + altered}).out;
    const std::string from_option = with_model({"--model", altered}).out;
    const std::string option_over_env =
        with_model({"--model", magcald::io::source_tree_wmm_file()}, {"MAGCALD_WMM_FILE=" + altered}).out;
    EXPECT_NE(shipped, from_env);
    EXPECT_EQ(from_env, from_option);
    EXPECT_EQ(option_over_env, shipped);
    EXPECT_EQ(with_model({}, {"MAGCALD_WMM_FILE="}).out, shipped);  // empty: not set
}

TEST_F(CliFieldModelFile, AMissingModelFileNamesThePathTriedAndHowToNameOne) {
    const ProcessResult r = with_model({"--model", path("nowhere.COF")});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, AllOf(HasSubstr("no World Magnetic Model file found: tried " + path("nowhere.COF") +
                                       " (--model)"),
                             HasSubstr("--model FILE or MAGCALD_WMM_FILE")));
    const ProcessResult env = with_model({}, {"MAGCALD_WMM_FILE=" + path("gone.COF")});
    EXPECT_EQ(env.exit_code, 1);
    EXPECT_THAT(env.err, HasSubstr("tried " + path("gone.COF") + " (MAGCALD_WMM_FILE)"));
}

TEST_F(CliFieldModelFile, ABrokenModelFileIsRefusedNamingFileAndLine) {
    const std::string broken = write("broken.COF", "    2025.0            WMM-2025     11/13/2024\n  1  0  x\n");
    const ProcessResult r = with_model({"--model", broken});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, AllOf(HasSubstr(broken + ":2:"), HasSubstr("6 fields")));
}

}  // namespace
}  // namespace magcald::test
