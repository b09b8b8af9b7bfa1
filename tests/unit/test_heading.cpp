#include "magcald/core/heading.hpp"
#include "magcald/core/samples.hpp"
#include "magcald/core/units.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace magcald;

namespace {
double atan2_heading(double hx, double hy) {
    double h = std::atan2(hy, hx) / kDegToRad;
    return h < 0.0 ? h + 360.0 : h;
}
}  // namespace

TEST(Heading, PositiveHyUsesNinetyMinusAtan) {
    // Field to the front-left: 90 - atan(1) = 45.
    EXPECT_NEAR(*heading_degrees(1.0, 1.0), 45.0, 1e-12);
    EXPECT_NEAR(*heading_degrees(-1.0, 1.0), 135.0, 1e-12);
    EXPECT_NEAR(*heading_degrees(0.0, 2.0), 90.0, 1e-12);
}

TEST(Heading, NegativeHyUsesTwoSeventyMinusAtan) {
    EXPECT_NEAR(*heading_degrees(-1.0, -1.0), 225.0, 1e-12);
    EXPECT_NEAR(*heading_degrees(1.0, -1.0), 315.0, 1e-12);
    EXPECT_NEAR(*heading_degrees(0.0, -3.0), 270.0, 1e-12);
}

TEST(Heading, ZeroHyIsNorthOrSouthBySignOfHx) {
    EXPECT_EQ(*heading_degrees(5.0, 0.0), 0.0);
    EXPECT_EQ(*heading_degrees(-5.0, 0.0), 180.0);
    EXPECT_EQ(*heading_degrees(5.0, -0.0), 0.0);
}

TEST(Heading, NoHorizontalFieldHasNoHeading) {
    EXPECT_FALSE(heading_degrees(0.0, 0.0).has_value());
    EXPECT_FALSE(heading_degrees(-0.0, 0.0).has_value());
}

TEST(Heading, EqualsAtan2OverManyAngles) {
    for (int i = 0; i < 3600; ++i) {
        const double angle = i * 0.1 + 0.03;
        for (double radius : {1e-3, 1.0, 20.0}) {
            const double hx = radius * std::cos(angle * kDegToRad);
            const double hy = radius * std::sin(angle * kDegToRad);
            const auto got = heading_degrees(hx, hy);
            ASSERT_TRUE(got.has_value());
            EXPECT_NEAR(*got, atan2_heading(hx, hy), 1e-9) << "angle " << angle;
            EXPECT_GE(*got, 0.0);
            EXPECT_LT(*got, 360.0);
        }
    }
}

TEST(Heading, JustBelowNorthStaysBelowThreeSixty) {
    // hy a hair negative: 270 - atan(huge) -> just under 360, never 360 itself.
    const double got = *heading_degrees(1.0, -1e-18);
    EXPECT_LT(got, 360.0);
    EXPECT_GE(got, 0.0);
}

TEST(TrueHeading, AddsDeclinationAndWraps) {
    EXPECT_NEAR(true_heading_degrees(10.0, 5.5), 15.5, 1e-12);
    EXPECT_NEAR(true_heading_degrees(358.0, 4.0), 2.0, 1e-12);
    EXPECT_NEAR(true_heading_degrees(3.0, -12.6), 350.4, 1e-12);
    EXPECT_NEAR(true_heading_degrees(0.0, -720.0), 0.0, 1e-12);
    EXPECT_NEAR(true_heading_degrees(359.0, 721.0), 0.0, 1e-12);
    const double tiny = true_heading_degrees(0.0, -1e-20);
    EXPECT_GE(tiny, 0.0);
    EXPECT_LT(tiny, 360.0);
}

// The wrap every heading goes through, the filter's too: a hair below north is north itself,
// since adding 360 to -1e-15 gives exactly 360.
TEST(WrapDegrees, WrapsIntoZeroTo360WithAHairBelowNorthAtZero) {
    EXPECT_EQ(wrap_degrees(-1e-15), 0.0);
    EXPECT_EQ(wrap_degrees(360.0), 0.0);
    EXPECT_EQ(wrap_degrees(-90.0), 270.0);
    EXPECT_EQ(wrap_degrees(725.5), 5.5);
    EXPECT_EQ(wrap_degrees(359.5), 359.5);
    // North is +0, never -0 (which a display shows as "-0.0"): from -0 and from -360 too.
    for (const double north : {0.0, -0.0, -360.0, 720.0}) {
        EXPECT_EQ(wrap_degrees(north), 0.0) << north;
        EXPECT_FALSE(std::signbit(wrap_degrees(north))) << north;
    }
}

// The one-decimal heading every display uses (NMEA, `magcald status`): rounded, then wrapped.
TEST(HeadingToTenth, RoundsToATenthAndStaysInZeroTo360) {
    EXPECT_DOUBLE_EQ(heading_to_tenth(123.44), 123.4);
    EXPECT_DOUBLE_EQ(heading_to_tenth(123.46), 123.5);
    EXPECT_DOUBLE_EQ(heading_to_tenth(359.94), 359.9);
    EXPECT_EQ(heading_to_tenth(359.96), 0.0);  // never 360.0
    EXPECT_NEAR(heading_to_tenth(360.04), 0.0, 1e-9);
    EXPECT_NEAR(heading_to_tenth(361.26), 1.3, 1e-9);  // wrapped after rounding: 1.3 to the last bits
    EXPECT_DOUBLE_EQ(heading_to_tenth(-0.1), 359.9);
    EXPECT_NEAR(heading_to_tenth(-360.2), 359.8, 1e-9);
    const double minus_zero = heading_to_tenth(-0.04);  // rounds to -0.0: shown as 0.0, unsigned
    EXPECT_EQ(minus_zero, 0.0);
    EXPECT_FALSE(std::signbit(minus_zero));
    EXPECT_TRUE(std::isnan(heading_to_tenth(std::nan(""))));
}

TEST(Samples, FaceNamesRoundTrip) {
    for (Face face : kAllFaces) {
        const auto parsed = parse_face(face_name(face));
        ASSERT_TRUE(parsed.has_value()) << face_name(face);
        EXPECT_EQ(*parsed, face);
    }
    EXPECT_EQ(parse_face("x"), Face::PlusX);
    EXPECT_EQ(parse_face("z"), Face::PlusZ);
    EXPECT_FALSE(parse_face("+w").has_value());
    EXPECT_FALSE(parse_face("").has_value());
    EXPECT_FALSE(parse_face("+X ").has_value());
}

TEST(Samples, FaceAxisAndSign) {
    EXPECT_EQ(face_axis(Face::PlusX), 0);
    EXPECT_EQ(face_axis(Face::MinusY), 1);
    EXPECT_EQ(face_axis(Face::MinusZ), 2);
    EXPECT_EQ(face_sign(Face::PlusY), 1);
    EXPECT_EQ(face_sign(Face::MinusX), -1);
    int sum = 0;
    for (Face face : kAllFaces) sum += face_sign(face) * (face_axis(face) + 1);
    EXPECT_EQ(sum, 0);
}
