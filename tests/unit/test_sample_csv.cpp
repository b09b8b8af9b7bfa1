#include "magcald/core/error.hpp"
#include "magcald/core/sample_csv.hpp"
#include "test_paths.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace magcald {
namespace {

using ::testing::HasSubstr;

// Runs the parser and returns the ParseError's message (fails the test if none is thrown).
std::string csv_error_of(const std::string& text) {
    try {
        parse_sample_csv(text, "samples.csv");
    } catch (const ParseError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no ParseError for:\n" << text;
    return {};
}

TEST(SampleCsv, ParsesColumnsCommentsAndOptionalFaceAndTurn) {
    const SampleCsv csv = parse_sample_csv(
        "# recorded by hand\n"
        "x,y,z,face,turn\n"
        "100,-50,-470,+z,0\n"
        "-100.5,-50,-470,+z,180\n"
        "# a comment between rows\n"
        "\n"
        "1,2,3,-x,\n",
        "samples.csv");
    ASSERT_EQ(csv.samples.size(), 3u);
    EXPECT_EQ(csv.saturated_rows_skipped, 0);
    EXPECT_EQ(csv.samples[0].raw, Eigen::Vector3d(100, -50, -470));
    EXPECT_EQ(csv.samples[0].face, Face::PlusZ);
    EXPECT_EQ(csv.samples[0].turn_deg, 0.0);
    EXPECT_DOUBLE_EQ(csv.samples[1].raw.x(), -100.5);
    EXPECT_EQ(csv.samples[1].turn_deg, 180.0);
    EXPECT_EQ(csv.samples[2].face, Face::MinusX);
    EXPECT_FALSE(csv.samples[2].turn_deg.has_value());  // empty turn = a whole turn
}

TEST(SampleCsv, HeaderIsCaseInsensitiveTrimmedInAnyOrderAndIgnoresOtherColumns) {
    const SampleCsv csv = parse_sample_csv(" Time , Z ,FACE, X,y\r\n12.5, 3 , -Y ,1,2\r\n", "s.csv");
    ASSERT_EQ(csv.samples.size(), 1u);
    EXPECT_EQ(csv.samples[0].raw, Eigen::Vector3d(1, 2, 3));
    EXPECT_EQ(csv.samples[0].face, Face::MinusY);
}

TEST(SampleCsv, FaceAndTurnColumnsAreOptional) {
    const SampleCsv csv = parse_sample_csv("x,y,z\n1,2,3\n4,5,6", "s.csv");  // no final newline
    ASSERT_EQ(csv.samples.size(), 2u);
    EXPECT_FALSE(csv.samples[1].face.has_value());
    EXPECT_EQ(csv.samples[1].raw, Eigen::Vector3d(4, 5, 6));
}

TEST(SampleCsv, SkipsAndCountsSaturatedRows) {
    const SampleCsv csv = parse_sample_csv("x,y,z\n1,2,3\n-4096,2,3\n1,-4096,3\n1,2,-4096.0\n7,8,9\n", "s.csv");
    ASSERT_EQ(csv.samples.size(), 2u);
    EXPECT_EQ(csv.saturated_rows_skipped, 3);
    EXPECT_EQ(csv.samples[1].raw, Eigen::Vector3d(7, 8, 9));
}

TEST(SampleCsv, AUtf8ByteOrderMarkIsNotPartOfTheFirstColumn) {
    const SampleCsv csv = parse_sample_csv("\xEF\xBB\xBFx,y,z\n1,2,3\n", "bom.csv");
    ASSERT_EQ(csv.samples.size(), 1u);
    EXPECT_EQ(csv.samples[0].raw, Eigen::Vector3d(1, 2, 3));
}

TEST(SampleCsv, CrOnlyLineEndsAreNamed) {
    try {
        parse_sample_csv("x,y,z\r1,2,3\r", "mac.csv");
        FAIL();
    } catch (const ParseError& e) {
        EXPECT_STREQ(e.what(), "mac.csv: lines end in CR only (old Mac style); save it with LF or CRLF line ends");
    }
}

TEST(SampleCsv, CountsBeyond16BitsAreNotReadings) {
    try {
        parse_sample_csv("x,y,z\n1,2,3\n1e300,0,0\n", "big.csv");
        FAIL();
    } catch (const ParseError& e) {
        EXPECT_STREQ(e.what(), "big.csv:3: column x: 1e+300 is not a raw count (counts are -32768..32767)");
    }
    EXPECT_EQ(parse_sample_csv("x,y,z\n-32768,32767,0\n", "edge.csv").samples.size(), 1u);
}

TEST(SampleCsv, ALongBadValueIsShownShort) {
    try {
        parse_sample_csv("x,y,z\n" + std::string(5000, 'q') + ",1,2\n", "long.csv");
        FAIL();
    } catch (const ParseError& e) {
        EXPECT_LT(std::string(e.what()).size(), 200u);
        EXPECT_THAT(e.what(), HasSubstr("..."));
    }
}

TEST(SampleCsv, HeaderOnlyGivesNoSamples) {
    EXPECT_TRUE(parse_sample_csv("x,y,z\n", "s.csv").samples.empty());
}

TEST(SampleCsv, TruncatedRowNamesLineAndFieldCounts) {
    const std::string message = csv_error_of("x,y,z,face\n1,2,3,+x\n1,2\n");
    EXPECT_THAT(message, HasSubstr("samples.csv:3:"));
    EXPECT_THAT(message, HasSubstr("row has 2 fields, the header names 4"));
    EXPECT_THAT(message, HasSubstr("truncated"));
}

TEST(SampleCsv, TooManyFieldsIsAnError) {
    EXPECT_THAT(csv_error_of("x,y,z\n1,2,3,4\n"), HasSubstr("samples.csv:2: row has 4 fields, the header names 3"));
}

TEST(SampleCsv, NonNumericValueNamesLineColumnAndValue) {
    const std::string message = csv_error_of("# c\nx,y,z\n1,2,3\n1,abc,3\n");
    EXPECT_THAT(message, HasSubstr("samples.csv:4:"));
    EXPECT_THAT(message, HasSubstr("column y"));
    EXPECT_THAT(message, HasSubstr("'abc'"));
}

TEST(SampleCsv, TrailingGarbageInANumberIsAnError) {
    EXPECT_THAT(csv_error_of("x,y,z\n1,2,3x\n"), HasSubstr("samples.csv:2: column z: '3x' is not a finite number"));
}

TEST(SampleCsv, NanAndInfinityAreRefused) {
    EXPECT_THAT(csv_error_of("x,y,z\nnan,2,3\n"), HasSubstr("samples.csv:2: column x: 'nan'"));
    EXPECT_THAT(csv_error_of("x,y,z\n1,-inf,3\n"), HasSubstr("column y: '-inf'"));
    EXPECT_THAT(csv_error_of("x,y,z\n1,2,1e999\n"), HasSubstr("column z: '1e999'"));
}

TEST(SampleCsv, EmptyAxisValueIsAnError) {
    EXPECT_THAT(csv_error_of("x,y,z\n1,,3\n"), HasSubstr("samples.csv:2: column y: empty value"));
}

TEST(SampleCsv, MissingAxisColumnsAreNamed) {
    const std::string message = csv_error_of("x,face,turn\n1,+x,0\n");
    EXPECT_THAT(message, HasSubstr("samples.csv:1:"));
    EXPECT_THAT(message, HasSubstr("no y, z columns"));
}

TEST(SampleCsv, DuplicateColumnIsNamed) {
    EXPECT_THAT(csv_error_of("x,y,z,X\n1,2,3,4\n"),
                HasSubstr("samples.csv:1: duplicate column 'X' in the header (columns 1 and 4)"));
}

TEST(SampleCsv, UnknownFaceNamesTheValue) {
    EXPECT_THAT(csv_error_of("x,y,z,face\n1,2,3,+w\n"), HasSubstr("samples.csv:2: column face: unknown face '+w'"));
}

TEST(SampleCsv, TurnWithoutFaceIsAnError) {
    EXPECT_THAT(csv_error_of("x,y,z,face,turn\n1,2,3,,90\n"), HasSubstr("samples.csv:2: column turn"));
    EXPECT_THAT(csv_error_of("x,y,z,turn\n1,2,3,90\n"), HasSubstr("no face"));
}

TEST(SampleCsv, NonNumericTurnIsAnError) {
    EXPECT_THAT(csv_error_of("x,y,z,face,turn\n1,2,3,+x,half\n"), HasSubstr("column turn: 'half'"));
}

TEST(SampleCsv, MalformedSaturatedRowIsStillReported) {
    EXPECT_THAT(csv_error_of("x,y,z\n-4096,oops,3\n"), HasSubstr("samples.csv:2: column y"));
}

TEST(SampleCsv, EmptyFileOrOnlyCommentsHasNoHeader) {
    EXPECT_THAT(csv_error_of(""), HasSubstr("samples.csv: no header row"));
    EXPECT_THAT(csv_error_of("# only a comment\n\n  \n"), HasSubstr("no header row"));
}

TEST(SampleCsv, FormatRoundTripsExactly) {
    Samples samples{{Eigen::Vector3d(1, -2, 3), Face::PlusX, 0.0},
                    {Eigen::Vector3d(0.1, 1.0 / 3.0, -4095), Face::MinusZ, std::nullopt},
                    {Eigen::Vector3d(5, 6, 7), std::nullopt, std::nullopt}};
    const std::string text = format_sample_csv(samples);
    EXPECT_EQ(text.substr(0, text.find('\n')), "x,y,z,face,turn");
    EXPECT_THAT(text, HasSubstr("\n5,6,7,,\n"));
    const SampleCsv back = parse_sample_csv(text, "formatted");
    ASSERT_EQ(back.samples.size(), samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
        EXPECT_EQ(back.samples[i].raw, samples[i].raw) << i;
        EXPECT_EQ(back.samples[i].face, samples[i].face) << i;
        EXPECT_EQ(back.samples[i].turn_deg, samples[i].turn_deg) << i;
    }
}

// The accelerometer's columns (issue 19): the reading of each row, raw g.
TEST(SampleCsv, AccelColumnsAreReadAnywhereInTheHeaderAndEmptyCellsAreNoReading) {
    const SampleCsv csv = parse_sample_csv("AZ,x,y,z,face, ax ,Ay\n"
                                           "1.0125,1,2,3,+z,-0.0031,0.25\n"
                                           " , 4,5,6,+z,,\n",
                                           "s.csv");
    EXPECT_TRUE(csv.has_accel_columns);
    ASSERT_EQ(csv.samples.size(), 2u);
    ASSERT_TRUE(csv.samples[0].accel_g.has_value());
    EXPECT_EQ(*csv.samples[0].accel_g, Eigen::Vector3d(-0.0031, 0.25, 1.0125));
    EXPECT_EQ(csv.samples[0].raw, Eigen::Vector3d(1, 2, 3));
    EXPECT_FALSE(csv.samples[1].accel_g.has_value());
    EXPECT_EQ(csv.samples[1].raw, Eigen::Vector3d(4, 5, 6));
}

TEST(SampleCsv, WithoutAccelColumnsNoSampleHasAReading) {
    const SampleCsv csv = parse_sample_csv("x,y,z,face\n1,2,3,+z\n", "s.csv");
    EXPECT_FALSE(csv.has_accel_columns);
    ASSERT_EQ(csv.samples.size(), 1u);
    EXPECT_FALSE(csv.samples[0].accel_g.has_value());
}

TEST(SampleCsv, APartialSetOfAccelColumnsNamesTheMissingOnes) {
    EXPECT_THAT(csv_error_of("x,y,z,ax,az\n1,2,3,0,1\n"),
                HasSubstr("samples.csv:1: the header 'x,y,z,ax,az' has ax, az but no ay column ("))
        << "one column missing: 'column', not 'columns'";
    EXPECT_THAT(csv_error_of("# c\nx,y,z,ay\n1,2,3,0\n"), HasSubstr("samples.csv:2: the header 'x,y,z,ay' has ay but "
                                                                    "no ax, az columns"));
}

TEST(SampleCsv, APartlyFilledAccelReadingNamesTheEmptyCell) {
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az\n1,2,3,0,0,1\n1,2,3,0.1,,1\n"),
                HasSubstr("samples.csv:3: column ay: empty value while ax is given"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az\n1,2,3,,,1\n"),
                HasSubstr("samples.csv:2: column ax: empty value while az is given"));
}

TEST(SampleCsv, BadAccelValuesNameLineAndColumn) {
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az\n1,2,3,nan,0,1\n"),
                HasSubstr("samples.csv:2: column ax: 'nan' is not a finite number"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az\n1,2,3,0,inf,1\n"), HasSubstr("samples.csv:2: column ay: 'inf'"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az\n1,2,3\n1,2,3,0,0,1g\n"),
                HasSubstr("samples.csv:2: row has 3 fields"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az\n1,2,3,0,0,1g\n"),
                HasSubstr("samples.csv:2: column az: '1g' is not a finite number"));
    // A saturated row is still checked, its reading too.
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az\n-4096,2,3,0,0,-1e999\n"), HasSubstr("samples.csv:2: column az"));
}

TEST(SampleCsv, FormatWritesAccelColumnsOnlyWhenASampleHasAReading) {
    const Samples without{{Eigen::Vector3d(1, 2, 3), Face::PlusZ, std::nullopt}};
    EXPECT_EQ(format_sample_csv(without), "x,y,z,face,turn\n1,2,3,+z,\n");
    Samples with = without;
    with.push_back({Eigen::Vector3d(4, 5, 6), std::nullopt, std::nullopt, Eigen::Vector3d(0.5, -0.25, 1)});
    EXPECT_EQ(format_sample_csv(with), "x,y,z,face,turn,ax,ay,az\n1,2,3,+z,,,,\n4,5,6,,,0.5,-0.25,1\n");
}

TEST(SampleCsv, AccelReadingsRoundTripBitForBit) {
    // Values whose shortest decimal text has many digits: the means a refit takes must not move.
    Samples samples{{Eigen::Vector3d(1, -2, 3), Face::PlusX, 90.0, Eigen::Vector3d(1.0 / 3.0, -2.0 / 7.0, 1e-17)},
                    {Eigen::Vector3d(7, 8, 9), Face::MinusY, std::nullopt, std::nullopt},
                    {Eigen::Vector3d(-4, 0, 12), std::nullopt, std::nullopt, Eigen::Vector3d(0.98765432101234, 0, -1)}};
    const SampleCsv back = parse_sample_csv(format_sample_csv(samples), "formatted");
    EXPECT_TRUE(back.has_accel_columns);
    ASSERT_EQ(back.samples.size(), samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
        EXPECT_EQ(back.samples[i].raw, samples[i].raw) << i;
        EXPECT_EQ(back.samples[i].face, samples[i].face) << i;
        EXPECT_EQ(back.samples[i].turn_deg, samples[i].turn_deg) << i;
        EXPECT_EQ(back.samples[i].accel_g, samples[i].accel_g) << i;
    }
}

TEST(SampleCsv, FixtureFileParses) {
    std::ifstream file(std::string(magcald::test_paths::data_dir()) + "/six_face_seed.csv");
    ASSERT_TRUE(file) << "missing fixture";
    std::stringstream text;
    text << file.rdbuf();
    const SampleCsv csv = parse_sample_csv(text.str(), "six_face_seed.csv");
    EXPECT_EQ(csv.samples.size(), 12u);
    EXPECT_EQ(csv.saturated_rows_skipped, 1);
}


// The gravity method's still poses: a pose number on rows with no face and an accelerometer
// reading; written back only when some row has one.
TEST(SampleCsv, PoseColumnNumbersStillPosesAndRoundTrips) {
    const SampleCsv csv = parse_sample_csv("x,y,z,face,ax,ay,az,pose\n1,2,3,,0,0,1,1\n4,5,6,,0,0,1,\n7,8,9,,1,0,0,12\n",
                                           "samples.csv");
    ASSERT_EQ(csv.samples.size(), 3u);
    EXPECT_EQ(csv.samples[0].pose, 1);
    EXPECT_FALSE(csv.samples[1].pose.has_value());
    EXPECT_EQ(csv.samples[2].pose, 12);
    const std::string text = format_sample_csv(csv.samples);
    EXPECT_THAT(text, HasSubstr("x,y,z,face,turn,ax,ay,az,pose\n1,2,3,,,0,0,1,1\n4,5,6,,,0,0,1,\n"));
    EXPECT_EQ(parse_sample_csv(text, "again.csv").samples[2].pose, 12);
    Samples no_pose = csv.samples;
    for (auto& sample : no_pose) sample.pose.reset();
    EXPECT_THAT(format_sample_csv(no_pose), ::testing::Not(HasSubstr("pose")));
}

TEST(SampleCsv, PoseColumnRefusesWhatIsNotAPose) {
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,pose\n1,2,3,0,0,1,1.5\n"),
                HasSubstr("samples.csv:2: column pose: '1.5' is not a pose number (a whole number 1..10000)"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,pose\n1,2,3,0,0,1,0\n"), HasSubstr("'0' is not a pose number"));
    // Both ends of 1..10000 are poses; one past the last is not.
    EXPECT_EQ(parse_sample_csv("x,y,z,ax,ay,az,pose\n1,2,3,0,0,1,1\n", "s.csv").samples.at(0).pose, 1);
    EXPECT_EQ(parse_sample_csv("x,y,z,ax,ay,az,pose\n1,2,3,0,0,1,10000\n", "s.csv").samples.at(0).pose, 10000);
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,pose\n1,2,3,0,0,1,10001\n"), HasSubstr("'10001' is not a pose number"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,pose\n1,2,3,0,0,1,two\n"), HasSubstr("column pose: 'two'"));
    EXPECT_THAT(csv_error_of("x,y,z,face,ax,ay,az,pose\n1,2,3,+z,0,0,1,1\n"),
                HasSubstr("column pose: a pose is given on a face row"));
    EXPECT_THAT(csv_error_of("x,y,z,pose\n1,2,3,1\n"),
                HasSubstr("column pose: a pose is given without an accelerometer reading"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,pose\n1,2,3,,,,1\n"),
                HasSubstr("column pose: a pose is given without an accelerometer reading"));
}

// A recording (read --record): a time column and the gyroscope's gx, gy, gz beside the
// accelerometer's, for a replay through the attitude filter; written back only when present.
TEST(SampleCsv, RecordingTimeAndGyroColumnsParseAndRoundTrip) {
    const SampleCsv csv = parse_sample_csv("t,x,y,z,ax,ay,az,gx,gy,gz\n"
                                           "0,1,2,3,0,0,1,0.5,-0.25,10\n"
                                           "0.01,4,5,6,0,0,1,,,\n"
                                           "0.01,7,8,9,,,,,,\n",
                                           "recording.csv");
    EXPECT_TRUE(csv.has_gyro_columns);
    ASSERT_EQ(csv.samples.size(), 3u);
    EXPECT_EQ(csv.samples[0].time_s, 0.0);
    EXPECT_EQ(csv.samples[0].gyro_dps, Eigen::Vector3d(0.5, -0.25, 10));
    EXPECT_FALSE(csv.samples[1].gyro_dps.has_value());
    EXPECT_EQ(csv.samples[2].time_s, 0.01);
    Samples samples = csv.samples;
    samples[1].gyro_dps = Eigen::Vector3d(1.0 / 3.0, -2.0 / 7.0, 1e-17);  // many digits: bit for bit
    const std::string text = format_sample_csv(samples);
    EXPECT_THAT(text, ::testing::StartsWith("t,x,y,z,face,turn,ax,ay,az,gx,gy,gz\n0,1,2,3,,,0,0,1,0.5,-0.25,10\n"));
    const SampleCsv back = parse_sample_csv(text, "again.csv");
    ASSERT_EQ(back.samples.size(), 3u);
    for (std::size_t i = 0; i < samples.size(); ++i) {
        EXPECT_EQ(back.samples[i].time_s, samples[i].time_s) << i;
        EXPECT_EQ(back.samples[i].gyro_dps, samples[i].gyro_dps) << i;
    }
    EXPECT_FALSE(parse_sample_csv("x,y,z\n1,2,3\n", "plain.csv").has_gyro_columns);
    EXPECT_THAT(format_sample_csv(parse_sample_csv("x,y,z\n1,2,3\n", "plain.csv").samples),
                ::testing::Not(HasSubstr("gx")));
}

TEST(SampleCsv, RecordingColumnsRefuseWhatCannotBeReplayed) {
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,gx,gy\n1,2,3,0,0,1,0,0\n"),
                HasSubstr("samples.csv:1: the header 'x,y,z,ax,ay,az,gx,gy' has gx, gy but no gz column"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,gx,gy,gz\n1,2,3,0,0,1,0,,0\n"),
                HasSubstr("samples.csv:2: column gy: empty value while gx is given"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,gx,gy,gz\n1,2,3,,,,0,0,0\n"),
                HasSubstr("columns gx, gy, gz: a gyroscope reading without the accelerometer's"));
    EXPECT_THAT(csv_error_of("x,y,z,ax,ay,az,gx,gy,gz\n1,2,3,0,0,1,0,nan,0\n"),
                HasSubstr("column gy: 'nan' is not a finite number"));
    EXPECT_THAT(csv_error_of("t,x,y,z\n0.5,1,2,3\n0.25,1,2,3\n"),
                HasSubstr("samples.csv:3: column t: 0.25 is before the previous row's 0.5"));
    EXPECT_THAT(csv_error_of("t,x,y,z\n-1,1,2,3\n"), HasSubstr("column t: -1 is negative"));
    EXPECT_THAT(csv_error_of("t,x,y,z\ninf,1,2,3\n"), HasSubstr("column t: 'inf' is not a finite number"));
}

}  // namespace
}  // namespace magcald

namespace magcald {
namespace {

TEST(SampleCsvHeader, NamesEachMissingAxisColumnInTheSingularOrThePlural) {
    EXPECT_THAT(csv_error_of("x,y,face\n1,2,+z\n"), HasSubstr("has no z column (x, y and z are required)"));
    EXPECT_THAT(csv_error_of("x,face\n1,+z\n"), HasSubstr("has no y, z columns (x, y and z are required)"));
}

}  // namespace
}  // namespace magcald
