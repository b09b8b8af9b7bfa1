// The daemon's location estimate (service/location.hpp): how the declination is chosen, the
// fallbacks when the model cannot give it, and what the disturbance check compares with.
#include "magcald/io/wmm_file.hpp"
#include "magcald/service/location.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace magcald::service {
namespace {

using ::testing::HasSubstr;

const UtcDate kDay{2026, 3, 2};

WmmSource source_tree_model() {
    WmmSource source;
    source.path = magcald::io::source_tree_wmm_file();
    source.model = io::load_wmm_model(source.path);
    return source;
}

DaemonConfig located(const std::string& extra = "") {
    return parse_config("[Location]\nLatitude=52.16\nLongitude=4.49\nAltitudeKm=0\n" + extra, "test.conf");
}

WmmResult truth(const WmmSource& source, const UtcDate& day) {
    return evaluate(*source.model, GeodeticPosition{52.16, 4.49, 0.0},
                    decimal_year_of_date(day.year, static_cast<int>(day.month), static_cast<int>(day.day)));
}

TEST(Location, WithoutALocationTheDeclinationIsTheConfigsAndNothingIsExpected) {
    const DaemonConfig config = parse_config("[Compass]\nDeclination=-2.5\n", "t");
    const LocationEstimate e = estimate_location(config, WmmSource{}, kDay);
    EXPECT_EQ(e.declination_deg, -2.5);
    EXPECT_EQ(e.declination_source, DeclinationSource::Config);
    EXPECT_FALSE(e.expected_field_ut);
    EXPECT_FALSE(e.expected_inclination_deg);
    EXPECT_EQ(e.detail, "");
    EXPECT_EQ(e.warning, "");
}

TEST(Location, AutoTakesTheModelsValuesForTheDate) {
    const WmmSource wmm = source_tree_model();
    const LocationEstimate e = estimate_location(located(), wmm, kDay);
    const WmmResult t = truth(wmm, kDay);
    EXPECT_EQ(e.declination_source, DeclinationSource::Model);
    EXPECT_EQ(e.declination_deg, t.field.declination_deg);
    EXPECT_EQ(*e.expected_field_ut, t.field.total_nt / 1000.0);
    EXPECT_EQ(*e.expected_inclination_deg, t.field.inclination_deg);
    EXPECT_EQ(e.warning, "");
    EXPECT_THAT(e.detail, HasSubstr("WMM-2025 (" + wmm.path + ") at latitude 52.16 deg, longitude 4.49 deg, altitude "
                                    "0 km on 2026-03-02: declination "));
    // A day later the model moves a little: the daemon's daily refresh follows it.
    const LocationEstimate later = estimate_location(located(), wmm, UtcDate{2029, 3, 2});
    EXPECT_NE(later.declination_deg, e.declination_deg);
    EXPECT_NEAR(later.declination_deg, e.declination_deg, 1.0);
}

TEST(Location, ANumberInTheConfigWinsButTheFieldIsStillExpected) {
    const WmmSource wmm = source_tree_model();
    const LocationEstimate e = estimate_location(located("[Compass]\nDeclination=7\n"), wmm, kDay);
    EXPECT_EQ(e.declination_source, DeclinationSource::Config);
    EXPECT_EQ(e.declination_deg, 7.0);
    EXPECT_TRUE(e.expected_field_ut);
    EXPECT_THAT(e.detail, HasSubstr("Declination 7 deg from the config; WMM-2025"));
    EXPECT_EQ(e.warning, "");
}

TEST(Location, AMissingModelFallsBackToZeroWithAWarning) {
    WmmSource missing;
    missing.problem = "no World Magnetic Model file found: tried /x.COF (Model=)";
    const LocationEstimate e = estimate_location(located(), missing, kDay);
    EXPECT_EQ(e.declination_source, DeclinationSource::Fallback);
    EXPECT_EQ(e.declination_deg, 0.0);
    EXPECT_FALSE(e.expected_field_ut);
    EXPECT_THAT(e.warning, HasSubstr("TrueHeading uses declination 0"));
    EXPECT_THAT(e.warning, HasSubstr(missing.problem));
    EXPECT_THAT(e.detail, HasSubstr("disturbances are judged against the calibration's field"));

    // With a number in the config nothing rests on a fallback: no warning, only the detail.
    const LocationEstimate number = estimate_location(located("[Compass]\nDeclination=1.5\n"), missing, kDay);
    EXPECT_EQ(number.declination_source, DeclinationSource::Config);
    EXPECT_EQ(number.declination_deg, 1.5);
    EXPECT_EQ(number.warning, "");
    EXPECT_THAT(number.detail, HasSubstr(missing.problem));
}

TEST(Location, ADateOutsideTheModelsValidityFallsBack) {
    const WmmSource wmm = source_tree_model();
    for (const UtcDate day : {UtcDate{2031, 1, 1}, UtcDate{1970, 1, 1}}) {  // years on, or a Pi before NTP
        const LocationEstimate e = estimate_location(located(), wmm, day);
        EXPECT_EQ(e.declination_source, DeclinationSource::Fallback);
        EXPECT_EQ(e.declination_deg, 0.0);
        EXPECT_FALSE(e.expected_field_ut);
        EXPECT_THAT(e.warning, HasSubstr("outside the validity of WMM-2025, 2025.0 to 2030.0"));
        EXPECT_THAT(e.warning, HasSubstr("cannot be used on " + format_utc_date(day)));
    }
}

TEST(Location, AtAGeographicPoleThereIsNoDeclinationButAField) {
    const LocationEstimate e =
        estimate_location(parse_config("[Location]\nLatitude=90\nLongitude=0\n", "t"), source_tree_model(), kDay);
    EXPECT_EQ(e.declination_source, DeclinationSource::Fallback);
    EXPECT_EQ(e.declination_deg, 0.0);
    EXPECT_TRUE(e.expected_field_ut);
    EXPECT_THAT(e.warning, HasSubstr("no declination at a geographic pole"));
}

TEST(Location, TheDisturbanceReferenceIsTheModelElseTheCalibrationNeverTheRawField) {
    const LocationEstimate with_model = estimate_location(located(), source_tree_model(), kDay);
    LocationEstimate without_model;
    Calibration uncalibrated;
    Calibration calibrated;
    calibrated.method = CalibrationMethod::SixFace;
    calibrated.quality.mean_field_ut = 48.7;

    EXPECT_FALSE(disturbance_reference(with_model, uncalibrated).strength_ut) << "identity: nothing judged";
    EXPECT_FALSE(disturbance_reference(with_model, uncalibrated).inclination_deg);

    const FieldReference model = disturbance_reference(with_model, calibrated);
    EXPECT_EQ(model.strength_ut, with_model.expected_field_ut);
    EXPECT_EQ(model.inclination_deg, with_model.expected_inclination_deg);
    EXPECT_EQ(model.strength_origin, "the World Magnetic Model");

    const FieldReference cal = disturbance_reference(without_model, calibrated);
    EXPECT_EQ(cal.strength_ut, 48.7);
    EXPECT_FALSE(cal.inclination_deg) << "no location: the inclination is not judged";
    EXPECT_EQ(cal.strength_origin, "the calibration");

    calibrated.quality.mean_field_ut = 0;  // SetCalibration over D-Bus carries no quality figures
    EXPECT_FALSE(disturbance_reference(without_model, calibrated).strength_ut);
}

TEST(Location, PublishFillsTheProperties) {
    PublishedState state;
    const DaemonConfig config = located();
    const LocationEstimate e = estimate_location(config, source_tree_model(), kDay);
    publish_location(e, config, state);
    EXPECT_EQ(state.declination_deg, e.declination_deg);
    EXPECT_EQ(state.declination_source, DeclinationSource::Model);
    EXPECT_EQ(state.location, Eigen::Vector3d(52.16, 4.49, 0.0));
    EXPECT_EQ(state.expected_field_ut, *e.expected_field_ut);
    EXPECT_EQ(state.location_detail, e.detail);

    publish_location(LocationEstimate{}, parse_config("", "t"), state);
    EXPECT_TRUE(std::isnan(state.location.x()));
    EXPECT_TRUE(std::isnan(state.expected_field_ut));
    EXPECT_TRUE(std::isnan(state.expected_inclination_deg));
    EXPECT_EQ(state.location_detail, "");
}

TEST(Location, UtcDatesAndMidnights) {
    EXPECT_EQ(utc_date(0), (UtcDate{1970, 1, 1}));
    const std::uint64_t t = *parse_utc_timestamp("2028-02-29T23:59:59Z") + 999'999;
    EXPECT_EQ(utc_date(t), (UtcDate{2028, 2, 29}));
    EXPECT_EQ(format_utc_date(utc_date(t)), "2028-02-29");
    EXPECT_EQ(next_utc_midnight_usec(t), *parse_utc_timestamp("2028-03-01T00:00:00Z"));
    EXPECT_EQ(next_utc_midnight_usec(t + 1), *parse_utc_timestamp("2028-03-02T00:00:00Z"));
}

}  // namespace
}  // namespace magcald::service
