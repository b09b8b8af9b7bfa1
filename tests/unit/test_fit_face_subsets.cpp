// The property behind issue 26: whatever subset of the faces a person records (they may stop
// early), a fit either refuses or gives a calibration whose true heading error on level
// headings is within a stated factor of its own ExpectedHeadingErrorDeg. No subset may give a
// mirrored heading. Over every one of the 63 subsets, two positions a face and whole turns,
// both hemispheres, a steep and a shallow dip, with and without the place, a seed per subset.
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "test_fit_support.hpp"
#include "test_free_rotation_support.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

using namespace magcald;
using magcald::test::level_heading_error;
using magcald::test::random_sensor_model;
using magcald::test::record_free;

namespace {

// The true error may exceed the estimate by this factor (and by the floor, for estimates of a
// few hundredths where the heading's rounding is already as large). A mirror is 100 degrees
// and more, so a factor of 3 tells it from any honest estimate.
constexpr double kEstimateFactor = 3.0;
constexpr double kEstimateFloorDeg = 0.05;
constexpr int kAllSubsets = 63;
// Any accepted fit here is right to a degree or so; a mirrored one is off by 100 degrees or more.
constexpr double kNoMirrorDeg = 10.0;

enum class Recording { TwoPositions, WholeTurns };

struct SubsetCase {
    double inclination_deg;
    Recording recording;
};

std::string case_name(const ::testing::TestParamInfo<SubsetCase>& info) {
    const double inc = info.param.inclination_deg;
    return std::string(inc < 0.0 ? "South" : "North") + std::to_string(static_cast<int>(std::abs(inc))) +
           (info.param.recording == Recording::WholeTurns ? "WholeTurns" : "TwoPositions");
}

// The faces of subset `mask` (bit f for kAllFaces[f]), recorded as `recording` says.
Samples record_faces(sim::SensorModel& model, unsigned mask, Recording recording) {
    Samples samples;
    for (std::size_t f = 0; f < kAllFaces.size(); ++f) {
        if ((mask & (1U << f)) == 0) continue;
        const Face face = kAllFaces[f];
        auto take = [&](double turn, std::optional<double> label) {
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
            samples.push_back({model.sample_counts(), face, label});
        };
        if (recording == Recording::TwoPositions) {
            for (double turn : {0.0, 180.0})
                for (int i = 0; i < 8; ++i) take(turn + 20.0, turn);
        } else {
            for (int i = 0; i < 36; ++i) take(3.0 + 360.0 * i / 36, std::nullopt);
        }
    }
    return samples;
}

int axes_in(unsigned mask) {
    std::set<int> axes;
    for (std::size_t f = 0; f < kAllFaces.size(); ++f)
        if ((mask & (1U << f)) != 0) axes.insert(face_axis(kAllFaces[f]));
    return static_cast<int>(axes.size());
}

struct Tally {
    int accepted = 0;
    int accepted_on_two_axes = 0;
};

// Fits `samples` with `method`; a refusal is fine, an accepted fit must keep its word.
void check_fit(CalibrationMethod method, const Samples& samples, const FitOptions& options,
               const sim::SensorModel& truth, unsigned mask, Tally& tally) {
    Calibration cal;
    try {
        cal = fit(method, samples, options);
    } catch (const FitError&) {
        return;
    }
    ++tally.accepted;
    if (axes_in(mask) == 2) ++tally.accepted_on_two_axes;
    const double true_deg = level_heading_error(cal, truth).rms_deg;
    const double expected_deg = cal.quality.expected_heading_error_deg;
    // A mirror that its own estimate owns up to (the place's dip disagreeing) still is one.
    EXPECT_LT(true_deg, kNoMirrorDeg) << method_name(method) << " on faces mask " << mask << " ("
                                      << axes_in(mask) << " axes): a mirrored heading, " << true_deg << " deg RMS";
    EXPECT_LE(true_deg, kEstimateFactor * expected_deg + kEstimateFloorDeg)
        << method_name(method) << " on faces mask " << mask << " (" << axes_in(mask) << " axes), place "
        << (options.expected_inclination_deg ? "known" : "unknown") << ": true " << true_deg << " deg RMS, expected "
        << expected_deg << ", mount " << cal.quality.mount_rotation_deg[0] << " " << cal.quality.mount_rotation_deg[1]
        << " " << cal.quality.mount_rotation_deg[2];
}

FitOptions place_options(double inclination_deg, bool place_known) {
    FitOptions options;
    if (place_known) {
        options.expected_field_ut = 50.0;
        options.expected_inclination_deg = inclination_deg;
    }
    return options;
}

class FitFaceSubsets : public ::testing::TestWithParam<SubsetCase> {};

TEST_P(FitFaceSubsets, HybridNeverMirrorsAndKeepsItsEstimate) {
    const SubsetCase param = GetParam();
    Tally with_place, without_place;
    for (unsigned mask = 1; mask <= kAllSubsets; ++mask) {
        const sim::SensorModel truth = random_sensor_model(100 + mask, param.inclination_deg);
        sim::SensorModel recorder = truth;
        Samples samples = record_free(recorder, 300, 100 + mask);  // calibrate's least
        const Samples faces = record_faces(recorder, mask, param.recording);
        samples.insert(samples.end(), faces.begin(), faces.end());
        check_fit(CalibrationMethod::Hybrid, samples, place_options(param.inclination_deg, true), truth, mask,
                  with_place);
        check_fit(CalibrationMethod::Hybrid, samples, place_options(param.inclination_deg, false), truth, mask,
                  without_place);
    }
    // With the place the dip decides on two axes: the 27 two-axis subsets and the 27 on all three
    // are fitted. Without it only the 27 on three axes are; the two-axis ones are refused.
    EXPECT_EQ(with_place.accepted, 54);
    EXPECT_EQ(with_place.accepted_on_two_axes, 27);
    EXPECT_EQ(without_place.accepted, 27);
    EXPECT_EQ(without_place.accepted_on_two_axes, 0);
}

TEST_P(FitFaceSubsets, FaceMethodsAcceptOnlyAllSixAndKeepTheirEstimate) {
    const SubsetCase param = GetParam();
    const std::vector<CalibrationMethod> methods =
        param.recording == Recording::TwoPositions
            ? std::vector<CalibrationMethod>{CalibrationMethod::Seed, CalibrationMethod::SixFace}
            : std::vector<CalibrationMethod>{CalibrationMethod::SixFace};
    for (CalibrationMethod method : methods) {
        Tally tally;
        for (unsigned mask = 1; mask <= kAllSubsets; ++mask) {
            const sim::SensorModel truth = random_sensor_model(200 + mask, param.inclination_deg);
            sim::SensorModel recorder = truth;
            const Samples samples = record_faces(recorder, mask, param.recording);
            for (bool place_known : {true, false})
                check_fit(method, samples, place_options(param.inclination_deg, place_known), truth, mask, tally);
        }
        EXPECT_EQ(tally.accepted, 2) << method_name(method) << ": only all six faces, with and without the place";
    }
}

// 10 degrees of dip: a vertical field of 8.7 uT, near the magnetic equator but still signed.
INSTANTIATE_TEST_SUITE_P(Dips, FitFaceSubsets,
                         ::testing::Values(SubsetCase{65.0, Recording::WholeTurns},
                                           SubsetCase{65.0, Recording::TwoPositions},
                                           SubsetCase{-65.0, Recording::WholeTurns},
                                           SubsetCase{-65.0, Recording::TwoPositions},
                                           SubsetCase{10.0, Recording::WholeTurns},
                                           SubsetCase{-10.0, Recording::TwoPositions}),
                         case_name);

}  // namespace
