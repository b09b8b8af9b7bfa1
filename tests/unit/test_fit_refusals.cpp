#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "test_errors_support.hpp"
#include "test_fit_support.hpp"
#include "test_free_rotation_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <regex>
#include <string>

using namespace magcald;
using magcald::test::fit_error_of;
using magcald::test::random_model;
using magcald::test::record_seed;
using magcald::test::record_whole_turns;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

Samples seed_samples(std::uint64_t seed = 1) {
    sim::SensorModel model = random_model(seed);
    return record_seed(model, 5);
}

Samples whole_turn_samples(std::uint64_t seed = 1) {
    sim::SensorModel model = random_model(seed);
    return record_whole_turns(model, 72);
}

void erase_face(Samples& samples, Face face) {
    std::erase_if(samples, [face](const Sample& s) { return s.face == face; });
}

}  // namespace

TEST(FitRefusals, MissingFaceIsNamed) {
    for (CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace}) {
        Samples samples = seed_samples();
        erase_face(samples, Face::MinusY);
        EXPECT_THAT(fit_error_of([&] { fit(method, samples); }), AllOf(HasSubstr("face -y"), HasSubstr("missing")));
    }
}

TEST(FitRefusals, SeedMissingPositionNamesFaceAndTurn) {
    Samples samples = seed_samples();
    std::erase_if(samples, [](const Sample& s) { return s.face == Face::PlusZ && *s.turn_deg == 180.0; });
    EXPECT_THAT(fit_error_of([&] { fit_seed(samples); }), AllOf(HasSubstr("face +z"), HasSubstr("turn 180")));
}

TEST(FitRefusals, SeedOnWholeTurnDataPointsToSixFace) {
    const Samples samples = whole_turn_samples();
    EXPECT_THAT(fit_error_of([&] { fit_seed(samples); }),
                AllOf(HasSubstr("face +x"), HasSubstr("turn 0"), HasSubstr("six-face")));
}

TEST(FitRefusals, SixFacePositionsWithoutOppositeAreNamed) {
    Samples samples = seed_samples();
    for (Sample& s : samples)
        if (s.face == Face::MinusX && *s.turn_deg == 180.0) s.turn_deg = 90.0;
    EXPECT_THAT(fit_error_of([&] { fit_six_face(samples); }),
                AllOf(HasSubstr("face -x"), HasSubstr("180 degrees apart"), HasSubstr("(turns: 0, 90)")));
    // Turns are named within [0, 360): -90 is 270, and 0 stays 0.
    for (Sample& s : samples)
        if (s.face == Face::MinusX && *s.turn_deg == 90.0) s.turn_deg = -90.0;
    EXPECT_THAT(fit_error_of([&] { fit_six_face(samples); }), HasSubstr("(turns: 0, 270)"));
}

TEST(FitRefusals, SaturatedSampleIsNamed) {
    for (CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace}) {
        Samples samples = seed_samples();
        samples[7].raw.y() = kSaturatedCount;
        EXPECT_THAT(fit_error_of([&] { fit(method, samples); }),
                    AllOf(HasSubstr("sample 8"), HasSubstr("saturated"), HasSubstr("-4096 on y")));
    }
}

// The saturation mark is the chip's, told by the gain: -4096 is the HMC5883L's overflow but an
// ordinary QMC5883L count (12000 or 3000 LSB/G), whose axes rail at -32768 / +32767.
TEST(FitRefusals, SaturationIsTheChipsMarkToldByTheGain) {
    EXPECT_TRUE(is_saturated_count(-4096, 1090));
    EXPECT_FALSE(is_saturated_count(-4095, 1090));
    EXPECT_FALSE(is_saturated_count(-4096, 12000));
    EXPECT_TRUE(is_saturated_count(-32768, 12000));
    EXPECT_TRUE(is_saturated_count(32767, 3000));
    EXPECT_FALSE(is_saturated_count(32766, 3000));
    Samples samples = seed_samples();
    samples[7].raw.y() = 32767;
    FitOptions qmc;
    qmc.gain_lsb_per_gauss = 12000;
    EXPECT_THAT(fit_error_of([&] { fit(CalibrationMethod::Seed, samples, qmc); }),
                AllOf(HasSubstr("sample 8"), HasSubstr("saturated (32767 on y)")));
}

TEST(FitRefusals, NonFiniteSampleIsNamed) {
    Samples samples = seed_samples();
    samples[2].raw.z() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THAT(fit_error_of([&] { fit_six_face(samples); }), AllOf(HasSubstr("sample 3"), HasSubstr("non-finite z")));
}

// Every axis is checked, the first (x) too.
TEST(FitRefusals, EachAxisOfASampleIsChecked) {
    for (int axis = 0; axis < 3; ++axis) {
        const std::string name(1, "xyz"[axis]);
        Samples samples = seed_samples();
        samples[4].raw[axis] = std::numeric_limits<double>::infinity();
        EXPECT_THAT(fit_error_of([&] { fit_six_face(samples); }), HasSubstr("sample 5 (")) << name;
        EXPECT_THAT(fit_error_of([&] { fit_six_face(samples); }), HasSubstr("has a non-finite " + name + " value"));
        samples = seed_samples();
        samples[4].raw[axis] = -4096;
        EXPECT_THAT(fit_error_of([&] { fit_six_face(samples); }), HasSubstr("saturated (-4096 on " + name + ")"));
    }
}

// The first sample is checked like any other: a NaN or a saturated count in it is named as
// sample 1, by every fit method.
TEST(FitRefusals, TheFirstSampleIsCheckedToo) {
    for (const CalibrationMethod method : fit_methods()) {
        Samples samples = seed_samples();
        samples[0].raw.x() = std::numeric_limits<double>::quiet_NaN();
        EXPECT_THAT(fit_error_of([&] { fit(method, samples); }), AllOf(HasSubstr("sample 1 ("), HasSubstr("non-finite x")))
            << method_name(method);
        samples = seed_samples();
        samples[0].raw.y() = -4096;
        EXPECT_THAT(fit_error_of([&] { fit(method, samples); }),
                    AllOf(HasSubstr("sample 1 ("), HasSubstr("saturated (-4096 on y)")))
            << method_name(method);
    }
}

TEST(FitRefusals, WeakVerticalFieldNearTheMagneticEquator) {
    for (double inclination : {0.0, 0.5, 2.0}) {
        sim::SensorModel model = random_model(3, inclination);
        const Samples turns = record_whole_turns(model, 72);
        const Samples positions = record_seed(model, 20);
        for (auto call : std::vector<std::function<void()>>{[&] { fit_six_face(turns); }, [&] { fit_seed(positions); }})
            EXPECT_THAT(fit_error_of(call), AllOf(HasSubstr("vertical field is too weak"), HasSubstr("equator")))
                << "inclination " << inclination;
    }
}

// With one reading a position the noise cannot be measured; assumed to be none (a setting of 0
// counts) the axis is no number of noise widths long: the refusal says 0 times its noise of 0 uT.
TEST(FitRefusals, AWeakVerticalFieldWithNoNoiseAssumedSaysSo) {
    sim::SensorModel model = random_model(3, 0.5);
    FitOptions no_noise;
    no_noise.assumed_noise_counts = 0.0;
    EXPECT_THAT(fit_error_of([&] { fit_seed(record_seed(model, 1), no_noise); }),
                AllOf(HasSubstr("vertical field is too weak"), HasSubstr(" uT), 0 times its noise of 0 uT")));
}

TEST(FitRefusals, ModerateInclinationIsAccepted) {
    sim::SensorModel model = random_model(3, 20.0);  // about Nairobi's, V = 17 uT
    EXPECT_NO_THROW(fit_six_face(record_whole_turns(model, 72)));
}

namespace {

// The seed samples with the y faces' recordings replaced by the x faces' times `scale`: +y from
// +x and -y from -x, or, swapped, +y from -x and -y from +x.
Samples y_faces_copied_from_x(double scale, bool swapped = false) {
    Samples samples = seed_samples();
    erase_face(samples, Face::PlusY);
    erase_face(samples, Face::MinusY);
    const Samples copy = samples;
    for (const Sample& s : copy) {
        if (s.face != Face::PlusX && s.face != Face::MinusX) continue;
        const bool plus = (s.face == Face::PlusX) != swapped;
        samples.push_back({s.raw * scale, plus ? Face::PlusY : Face::MinusY, s.turn_deg});
    }
    return samples;
}

// The x^y angle a refusal names ("angles x^y 0, y^z ..."), as a number (NaN if not named).
double named_xy_angle_deg(const std::string& refusal) {
    std::smatch m;
    if (!std::regex_search(refusal, m, std::regex(R"(angles x\^y ([^,]+),)"))) return std::nan("");
    return std::stod(m[1].str());
}

}  // namespace

// A chip stuck at one reading (every face, every position, every free row the same counts) is
// named as one, not taken for a weak vertical field (what the seed method's two positions a
// face then showed) or a turn never made. One reading that differs is data again.
TEST(FitRefusals, ASensorStuckAtOneReadingIsNamed) {
    sim::SensorModel model = random_model(3);
    const Samples free_rows = magcald::test::record_free(model, 300, 3);
    for (CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace, CalibrationMethod::Ellipsoid,
                                     CalibrationMethod::Hybrid}) {
        Samples samples = method == CalibrationMethod::Seed        ? seed_samples()
                          : method == CalibrationMethod::SixFace   ? whole_turn_samples()
                          : method == CalibrationMethod::Ellipsoid ? free_rows
                                                                   : magcald::test::joined(free_rows, whole_turn_samples());
        for (Sample& s : samples) s.raw = Eigen::Vector3d(120.0, -35.0, 410.0);
        EXPECT_EQ(fit_error_of([&] { fit(method, samples); }),
                  fmt::format("all {} samples read the same (120 -35 410 counts): the chip is not measuring (stuck, or "
                              "left in standby); check it with `magcald read` while turning the sensor",
                              samples.size()))
            << method_name(method);
        samples.back().raw.x() += 1.0;
        try {
            (void)fit(method, samples);
        } catch (const FitError& e) {
            EXPECT_THAT(e.what(), Not(HasSubstr("read the same"))) << method_name(method);
        }
    }
}

TEST(FitRefusals, IllConditionedAxesFromMislabelledFaces) {
    // The +y/-y recordings are really +x/-x again: the y axis vector repeats the x one.
    const Samples samples = y_faces_copied_from_x(1.001);
    for (CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace})
        EXPECT_THAT(fit_error_of([&] { fit(method, samples); }),
                    AllOf(HasSubstr("ill-conditioned"), HasSubstr("condition number"), HasSubstr("labelled")));
}

// The angles the refusal names are real angles even for axes exactly parallel or opposite: the
// y faces here are the x faces read at twice the gain, so the y axis is the x one to the last
// bit or two, where rounding can put the cosine of their angle a hair beyond 1 or -1 (and
// leaves the angle itself a few 1e-7 degrees off, or none, as the platform rounds).
TEST(FitRefusals, ParallelAxesAreNamedAtZeroDegreesOppositeOnesAt180) {
    const Samples parallel = y_faces_copied_from_x(2.0);
    for (CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace})
        EXPECT_NEAR(named_xy_angle_deg(fit_error_of([&] { fit(method, parallel); })), 0.0, 1e-3) << method_name(method);
    // The x faces swapped as the y faces: the y axis points against the x one, 180 degrees (the
    // seed method scales each axis by its largest member, sign and all, so its two are parallel).
    const Samples opposite = y_faces_copied_from_x(2.0, true);
    EXPECT_NEAR(named_xy_angle_deg(fit_error_of([&] { fit_six_face(opposite); })), 180.0, 1e-3);
    EXPECT_NEAR(named_xy_angle_deg(fit_error_of([&] { fit_seed(opposite); })), 0.0, 1e-3);
}

TEST(FitRefusals, SeedRefusesAMirrorImageMatrix) {
    // Sensor turned by 90 degrees in the brick: one column's largest member is negative.
    sim::ErrorBudget budget;
    budget.mount_rotation_deg = Eigen::Vector3d(0.0, 0.0, 90.0);
    sim::SensorErrors errors;
    errors.distortion = sim::make_distortion(budget);
    sim::SensorModel model(sim::WorldField{50.0, 65.0}, errors, 1090.0, 3);
    const Samples samples = record_seed(model, 3);
    EXPECT_THAT(fit_error_of([&] { fit_seed(samples); }), AllOf(HasSubstr("mirror"), HasSubstr("six-face")));
}

TEST(FitRefusals, WholeTurnCoveringTooLittleIsNamed) {
    sim::SensorModel model = random_model(4);
    Samples samples = record_whole_turns(model, 72);
    erase_face(samples, Face::PlusY);
    model.set_orientation(sim::face_orientation(1, 1, 0.0));
    const Samples partial = record_whole_turns(model, 40, magcald::test::no_tilts(), 120.0);
    for (const Sample& s : partial)
        if (s.face == Face::PlusY) samples.push_back(s);
    EXPECT_THAT(fit_error_of([&] { fit_six_face(samples); }),
                AllOf(HasSubstr("face +y"), HasSubstr("cover only"), HasSubstr("need at least 270")));
}

TEST(FitRefusals, BadGainIsNamed) {
    FitOptions options;
    options.gain_lsb_per_gauss = 0.0;
    const Samples samples = seed_samples();
    EXPECT_THAT(fit_error_of([&] { fit_seed(samples, options); }), HasSubstr("gain 0"));
    // Every method refuses a gain that is not a positive number, infinity too, before it reads a sample.
    for (const CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace,
                                           CalibrationMethod::Ellipsoid, CalibrationMethod::Hybrid})
        for (const double bad : {0.0, -1090.0, std::numeric_limits<double>::infinity(), std::nan("")}) {
            options.gain_lsb_per_gauss = bad;
            EXPECT_THAT(fit_error_of([&] { fit(method, samples, options); }),
                        HasSubstr(fmt::format("gain {} LSB/gauss is not a positive number", bad)))
                << method_name(method) << " " << bad;
        }
    // Any positive gain is one, under 1 LSB/gauss too: readings in counts of half a count per
    // gauss may be refused for what such coarse counts make of them (a count is 200 uT: their
    // rounding alone is 58 uT of noise), never for the gain.
    Samples in_half_counts = samples;
    for (Sample& s : in_half_counts) s.raw *= 0.5 / 1090.0;
    options.gain_lsb_per_gauss = 0.5;
    for (const CalibrationMethod method : {CalibrationMethod::Seed, CalibrationMethod::SixFace}) {
        const std::string said = fit_error_of([&] { fit(method, in_half_counts, options); });
        EXPECT_THAT(said, HasSubstr("the vertical field is too weak")) << method_name(method);
        EXPECT_THAT(said, Not(HasSubstr("LSB/gauss"))) << method_name(method);
    }
}
