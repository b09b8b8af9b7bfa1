// The fits given the place's field (FitOptions::expected_field_ut): they scale the corrected
// field to it, change no heading, and refuse a field the place cannot have, naming both figures.
#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "test_fit_support.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

namespace magcald {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using test::level_heading_error;
using test::record_seed;
using test::record_whole_turns;

sim::SensorModel random_model_in_field(std::uint64_t seed, double field_ut = 50.0) {
    std::mt19937_64 rng(seed);
    return sim::SensorModel(sim::WorldField{field_ut, 67.0}, sim::random_sensor(sim::RandomSensorSpec{}, rng), 1090.0,
                            seed);
}

FitOptions expecting(double field_ut) {
    FitOptions options;
    options.expected_field_ut = field_ut;
    return options;
}

TEST(FitExpectedField, WithoutItTheFitsKeepTheDatasOwnScale) {
    sim::SensorModel recorder = random_model_in_field(3);
    const Samples samples = record_whole_turns(recorder, 72);
    const Calibration cal = fit_six_face(samples);
    EXPECT_FALSE(cal.expected_field_ut);
    EXPECT_EQ(scale_to_expected_field(cal, FitOptions{}).matrix, cal.matrix);
}

TEST(FitExpectedField, SixFaceScalesTheFieldToItAndKeepsTheHeadings) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        const sim::SensorModel model = random_model_in_field(seed);
        sim::SensorModel recorder = model;
        const Samples samples = record_whole_turns(recorder, 72);
        const Calibration own = fit_six_face(samples);
        const Calibration scaled = fit_six_face(samples, expecting(50.0));
        // The data's own scale carries the chip's gain error (the mean column length, a few %).
        EXPECT_GT(std::abs(own.quality.mean_field_ut - 50.0), 0.01) << "seed " << seed;
        EXPECT_NEAR(scaled.quality.mean_field_ut, 50.0, 1e-9);
        EXPECT_NEAR(evaluate_quality(scaled, samples).mean_field_ut, 50.0, 1e-9) << "the corrected readings themselves";
        EXPECT_EQ(scaled.expected_field_ut, 50.0);
        const double k = 50.0 / own.quality.mean_field_ut;
        EXPECT_TRUE(scaled.matrix.isApprox(own.matrix * k, 1e-12));
        EXPECT_NEAR(scaled.quality.vertical_field_ut, own.quality.vertical_field_ut * k, 1e-9);
        EXPECT_EQ(scaled.quality.field_spread_percent, own.quality.field_spread_percent);
        EXPECT_EQ(scaled.quality.axis_angles_deg, own.quality.axis_angles_deg);
        EXPECT_NEAR(level_heading_error(scaled, model).rms_deg, level_heading_error(own, model).rms_deg, 1e-9);
        // The true field is now what the calibrated sensor reports, to the fit's precision.
        EXPECT_NEAR(std::abs(scaled.quality.vertical_field_ut), 50.0 * std::sin(67.0 * M_PI / 180.0), 0.5);
    }
}

TEST(FitExpectedField, SeedScalesToo) {
    const sim::SensorModel model = random_model_in_field(5);
    sim::SensorModel recorder = model;
    const Samples samples = record_seed(recorder, 20);
    const Calibration own = fit_seed(samples);
    const Calibration scaled = fit_seed(samples, expecting(47.0));
    EXPECT_NEAR(evaluate_quality(scaled, samples).mean_field_ut, 47.0, 1e-9);
    EXPECT_EQ(scaled.expected_field_ut, 47.0);
    EXPECT_NEAR(level_heading_error(scaled, model).rms_deg, level_heading_error(own, model).rms_deg, 1e-9);
}

TEST(FitExpectedField, RefusesAFieldThePlaceCannotHaveNamingBothFigures) {
    // The brick next to a magnet: 50 uT recorded where the model says 23 uT (Sao Paulo).
    sim::SensorModel recorder = random_model_in_field(6);
    const Samples samples = record_whole_turns(recorder, 72);
    const double own = fit_six_face(samples).quality.mean_field_ut;
    EXPECT_THAT([&] { fit_six_face(samples, expecting(23.0)); },
                ::testing::ThrowsMessage<FitError>(AllOf(
                    HasSubstr(fmt::format("the field in these readings is {:.1f} uT, but 23.0 uT is expected", own)),
                    HasSubstr(fmt::format("({:.0f} % more;", 100.0 * (own / 23.0 - 1.0))),
                    HasSubstr("more than 25 % is not the Earth's field there"), HasSubstr("a magnet"))));
    EXPECT_THAT([&] { fit_seed(record_seed(recorder, 5), expecting(80.0)); },
                ::testing::ThrowsMessage<FitError>(HasSubstr("% less;")));
    // Within 25 % either way is accepted (the gain tolerance and a real place's field).
    EXPECT_NO_THROW(fit_six_face(samples, expecting(own / 1.249)));
    EXPECT_NO_THROW(fit_six_face(samples, expecting(own / 0.751)));
    EXPECT_THROW(fit_six_face(samples, expecting(own / 1.251)), FitError);
    EXPECT_THROW(fit_six_face(samples, expecting(own / 0.749)), FitError);
}

TEST(FitExpectedField, AnImplausibleExpectedFieldIsRefused) {
    sim::SensorModel recorder = random_model_in_field(7);
    const Samples samples = record_whole_turns(recorder, 36);
    for (double bad : {0.0, -50.0, 5000.0, 1000.001, std::nan("")})
        EXPECT_THAT([&] { fit_six_face(samples, expecting(bad)); },
                    ::testing::ThrowsMessage<FitError>(HasSubstr("not a plausible field strength")));
    // Any strength above 0 up to 1000 uT is one (a lab's shielded room, a test coil's field).
    for (double field : {0.001, 0.5, 1000.0}) {
        Calibration cal;
        cal.quality.mean_field_ut = field;
        EXPECT_EQ(scale_to_expected_field(cal, expecting(field)).expected_field_ut, field);
    }
}

// Readings of no field strength (zero, negative or not a number: a fit gone wrong) have nothing
// to scale: told so, not as a departure from the expected field.
TEST(FitExpectedField, ReadingsOfNoFieldStrengthAreRefusedAsSuch) {
    for (const double measured : {0.0, -1.0, std::nan("")}) {
        Calibration cal;
        cal.quality.mean_field_ut = measured;
        EXPECT_THAT([&] { scale_to_expected_field(cal, expecting(50.0)); },
                    ::testing::ThrowsMessage<FitError>(HasSubstr("the readings have no field strength")))
            << measured;
    }
}

// The departure allowed includes its limit: a field exactly 25 % over (62.5 uT for 50) or under
// (37.5) is taken, a hair more is refused.
TEST(FitExpectedField, ADepartureOfExactlyAQuarterIsTaken) {
    for (const double measured : {62.5, 37.5}) {
        Calibration cal;
        cal.quality.mean_field_ut = measured;
        EXPECT_EQ(scale_to_expected_field(cal, expecting(50.0)).expected_field_ut, 50.0) << measured;
    }
    Calibration over;
    over.quality.mean_field_ut = 62.51;
    EXPECT_THAT([&] { scale_to_expected_field(over, expecting(50.0)); },
                ::testing::ThrowsMessage<FitError>(HasSubstr("62.5 uT, but 50.0 uT is expected")));
}

// --- the calibration file records the place ------------------------------------------------

TEST(CalibrationFileLocation, ExpectedFieldAndPlaceRoundTripExactly) {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    cal.expected_field_ut = 49.123456789012345;
    cal.location = GeodeticPosition{52.161234567, -4.4987654321, 0.0123};
    const Calibration back = parse_calibration(format_calibration(cal), "cal.conf");
    EXPECT_EQ(back.expected_field_ut, cal.expected_field_ut);
    ASSERT_TRUE(back.location);
    EXPECT_EQ(back.location->latitude_deg, cal.location->latitude_deg);
    EXPECT_EQ(back.location->longitude_deg, cal.location->longitude_deg);
    EXPECT_EQ(back.location->altitude_km, cal.location->altitude_km);
    const std::string text = format_calibration(cal);
    EXPECT_THAT(text, HasSubstr(fmt::format("\nExpectedFieldUT={}\n", *cal.expected_field_ut)));
    EXPECT_THAT(text, HasSubstr("\nLatitude=52.161234567\nLongitude=-4.4987654321\nAltitudeKm=0.0123\n"));
    EXPECT_THAT(text, HasSubstr("#   ExpectedFieldUT "));
}

TEST(CalibrationFileLocation, FilesWithoutThemLoadAsBeforeAndWriteNone) {
    const Calibration old = parse_calibration("[Calibration]\nMethod=seed\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\n"
                                              "Gain=1090\nMeanFieldUT=48\n",
                                              "old.conf");
    EXPECT_FALSE(old.expected_field_ut);
    EXPECT_FALSE(old.location);
    const std::string text = format_calibration(old);
    EXPECT_THAT(text, ::testing::Not(HasSubstr("\nExpectedFieldUT=")));
    EXPECT_THAT(text, ::testing::Not(HasSubstr("\nLatitude=")));
}

std::string calibration_error_with(const std::string& extra) {
    try {
        parse_calibration("[Calibration]\nMethod=seed\nMatrix=1 0 0 0 1 0 0 0 1\nOffset=0 0 0\nGain=1090\n" + extra,
                          "cal.conf");
    } catch (const ParseError& e) {
        return e.what();
    }
    return "no error";
}

TEST(CalibrationFileLocation, BadOrLonelyValuesAreRefused) {
    EXPECT_THAT(calibration_error_with("Latitude=52\n"), HasSubstr("a location needs both Latitude and Longitude"));
    EXPECT_THAT(calibration_error_with("Longitude=4\n"), HasSubstr("a location needs both Latitude and Longitude"));
    EXPECT_THAT(calibration_error_with("AltitudeKm=1\n"), HasSubstr("a location needs both"));
    EXPECT_THAT(calibration_error_with("Latitude=95\nLongitude=4\n"), HasSubstr("cal.conf:6: Latitude: 95 is outside -90 to 90"));
    EXPECT_THAT(calibration_error_with("Latitude=5\nLongitude=400\n"), HasSubstr("Longitude: 400 is outside -180 to 360"));
    EXPECT_THAT(calibration_error_with("ExpectedFieldUT=0\n"), HasSubstr("ExpectedFieldUT: 0 is outside 1 to 1000 uT: not a plausible field strength"));
    EXPECT_THAT(calibration_error_with("ExpectedFieldUT=nan\n"), HasSubstr("not a finite number"));
    EXPECT_EQ(calibration_error_with("Latitude=-33.9\nLongitude=151.2\nAltitudeKm=0.05\nExpectedFieldUT=57.1\n"), "no error");
}

}  // namespace
}  // namespace magcald
