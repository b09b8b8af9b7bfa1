#include "magcald/core/error.hpp"
#include "magcald/core/sample_csv.hpp"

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

TEST(SampleCsv, FixtureFileParses) {
    std::ifstream file(std::string(MAGCALD_TEST_DATA_DIR) + "/six_face_seed.csv");
    ASSERT_TRUE(file) << "missing fixture";
    std::stringstream text;
    text << file.rdbuf();
    const SampleCsv csv = parse_sample_csv(text.str(), "six_face_seed.csv");
    EXPECT_EQ(csv.samples.size(), 12u);
    EXPECT_EQ(csv.saturated_rows_skipped, 1);
}

}  // namespace
}  // namespace magcald
