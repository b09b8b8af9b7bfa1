#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_auto.hpp"
#include "test_fit_support.hpp"
#include "test_free_rotation_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace magcald;
using magcald::test::joined;
using magcald::test::random_sensor_model;
using magcald::test::record_free;
using magcald::test::record_seed;
using magcald::test::record_whole_turns;
using ::testing::HasSubstr;

TEST(FitAuto, FaceRowsOnlyChooseSixFace) {
    sim::SensorModel recorder = random_sensor_model(1);
    const AutoFit a = fit_auto(record_whole_turns(recorder, 36));
    EXPECT_EQ(a.method, CalibrationMethod::SixFace);
    EXPECT_EQ(a.calibration.method, CalibrationMethod::SixFace);
    EXPECT_THAT(a.reason, HasSubstr("216 face rows on 6 faces and no free-rotation rows"));
    // Six-face alone is offered: the hybrid needs free rows too, and is not tried to fail.
    const std::vector<MethodChoice> choices = candidate_methods(record_whole_turns(recorder, 36));
    ASSERT_EQ(choices.size(), 1u);
    EXPECT_EQ(choices[0].method, CalibrationMethod::SixFace);
}

// A single row of either kind counts: with one free row beside the faces no reason says there
// are none.
TEST(FitAutoCandidates, OneFreeRowIsCountedInEveryReason) {
    sim::SensorModel recorder = random_sensor_model(1);
    const std::vector<MethodChoice> choices = candidate_methods(joined(record_whole_turns(recorder, 36), record_free(recorder, 1, 1)));
    ASSERT_EQ(choices.size(), 3u);
    EXPECT_EQ(choices[0].method, CalibrationMethod::Hybrid);
    EXPECT_EQ(choices[1].method, CalibrationMethod::SixFace);
    EXPECT_THAT(choices[1].reason, HasSubstr("216 face rows on 6 faces: the faces give"));
    EXPECT_EQ(choices[2].method, CalibrationMethod::Ellipsoid);
    EXPECT_THAT(choices[2].reason, HasSubstr("1 free-rotation rows: offset"));
    // As many free rows as face rows are rows all the same (216 of each).
    EXPECT_EQ(candidate_methods(joined(record_whole_turns(recorder, 36), record_free(recorder, 216, 1))).size(), 3u);
}

TEST(FitAuto, FreeRowsOnlyChooseEllipsoidAndSayWhatItCannotSee) {
    sim::SensorModel recorder = random_sensor_model(2);
    const AutoFit a = fit_auto(record_free(recorder, 300, 2));
    EXPECT_EQ(a.method, CalibrationMethod::Ellipsoid);
    EXPECT_EQ(a.calibration.method, CalibrationMethod::Ellipsoid);
    EXPECT_THAT(a.reason, HasSubstr("300 free-rotation rows and no face rows"));
    EXPECT_THAT(a.reason, HasSubstr("tan(inclination)"));
    const std::vector<MethodChoice> choices = candidate_methods(record_free(recorder, 300, 2));
    ASSERT_EQ(choices.size(), 1u);
    EXPECT_EQ(choices[0].method, CalibrationMethod::Ellipsoid);
}

TEST(FitAuto, BothKindsChooseHybrid) {
    sim::SensorModel recorder = random_sensor_model(3);
    const Samples samples = joined(record_free(recorder, 300, 3), record_seed(recorder, 5));
    const AutoFit a = fit_auto(samples);
    EXPECT_EQ(a.method, CalibrationMethod::Hybrid);
    EXPECT_EQ(a.calibration.method, CalibrationMethod::Hybrid);
    EXPECT_THAT(a.reason, HasSubstr("300 free-rotation rows and 60 face rows on 6 faces"));
    EXPECT_EQ(fit_auto(samples).calibration.method, CalibrationMethod::Hybrid);
}

TEST(FitAuto, FallsBackAndSaysWhyWhenTheBetterMethodRefuses) {
    // The free rows are a turn on the table (one axis), so the hybrid's ellipsoid refuses;
    // the six faces still support six-face.
    sim::SensorModel recorder = random_sensor_model(4);
    Samples samples = record_seed(recorder, 5);
    for (int i = 0; i < 100; ++i) {
        recorder.set_orientation(sim::level_orientation(3.6 * i));
        samples.push_back({recorder.sample_counts(), std::nullopt, std::nullopt});
    }
    const AutoFit a = fit_auto(samples);
    EXPECT_EQ(a.method, CalibrationMethod::SixFace);
    EXPECT_THAT(a.reason, HasSubstr("hybrid refused: hybrid, ellipsoid stage"));
}

TEST(FitAuto, RefusesWhenNothingFitsAndNamesEveryRefusal) {
    sim::SensorModel recorder = random_sensor_model(5);
    try {
        fit_auto(record_free(recorder, 20, 5));
        ADD_FAILURE() << "expected a FitError";
    } catch (const FitError& e) {
        EXPECT_THAT(e.what(), HasSubstr("ellipsoid refused: 20 free-rotation readings are too few"));
    }
    EXPECT_THROW(fit_auto(Samples{}), FitError);
}

TEST(FitAuto, CandidatesAreOrderedBestFirst) {
    sim::SensorModel recorder = random_sensor_model(6);
    const auto choices = candidate_methods(joined(record_free(recorder, 10, 6), record_seed(recorder, 1)));
    ASSERT_EQ(choices.size(), 3u);
    EXPECT_EQ(choices[0].method, CalibrationMethod::Hybrid);
    EXPECT_EQ(choices[1].method, CalibrationMethod::SixFace);
    EXPECT_EQ(choices[2].method, CalibrationMethod::Ellipsoid);
}

TEST(FitDispatch, NewMethodNamesRoundTrip) {
    for (CalibrationMethod m : {CalibrationMethod::Ellipsoid, CalibrationMethod::Hybrid}) EXPECT_EQ(parse_method(method_name(m)), m);
    EXPECT_EQ(method_name(CalibrationMethod::Ellipsoid), "ellipsoid");
    EXPECT_EQ(method_name(CalibrationMethod::Hybrid), "hybrid");
    EXPECT_EQ(parse_method("auto"), std::nullopt) << "auto is a choice among the methods, not a method";
}

// Limits at their edge: one face row is already a brick's data, which six-face is offered
// (and refuses, saying why) rather than left out of the tale without a word.
TEST(FitAuto, ASingleFaceRowIsOfferedToSixFaceWhichSaysWhyItRefuses) {
    sim::SensorModel recorder = random_sensor_model(7);
    const Samples one_row{record_seed(recorder, 1).front()};
    const auto choices = candidate_methods(joined(record_free(recorder, 10, 7), one_row));
    ASSERT_EQ(choices.size(), 3u);
    EXPECT_EQ(choices[1].method, CalibrationMethod::SixFace);
    try {
        fit_auto(one_row);
        ADD_FAILURE() << "expected a FitError";
    } catch (const FitError& e) {
        EXPECT_THAT(e.what(), HasSubstr("six-face refused: "));
    }
}
