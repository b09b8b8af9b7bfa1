// Calibration fits from six-face samples (see shared six-face.md). Pure: no I/O.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/samples.hpp"

#include <optional>
#include <string_view>

namespace magcald {

// How fit_six_face places the hard-iron offset among the six face centres c_f.
enum class SixFaceOffset {
    // The point nearest (least squares) to the three lines through c(+k) and c(-k): the fit of
    // c_f = o + s_f a_k with a free scale s_f per face. Immune to unequal vertical magnitudes on
    // opposite faces (a tilted surface), which shift the midpoints along their lines.
    AxisLines,
    // The paper's eq. 2.3: the mean of the three midpoints (c(+k) + c(-k)) / 2.
    Midpoints,
};

struct FitOptions {
    double gain_lsb_per_gauss = kDefaultGainLsbPerGauss;
    // Noise of one reading assumed when the data cannot show it (one reading per position).
    double assumed_noise_counts = 2.0;
    // A whole-turn face must cover at least this much of the turn for its ellipse fit.
    double min_turn_coverage_deg = 270.0;
    SixFaceOffset six_face_offset = SixFaceOffset::AxisLines;
    // Six-face: rescale the three columns so the corrected field strength is the same in every
    // sample (removes the column-length errors that tilted surfaces cause; directions are kept).
    bool refine_axis_scales = true;
    // The Earth's field strength where the data was taken (uT, e.g. from the World Magnetic
    // Model at the place). The face fits scale the corrected field to it (instead of the data's
    // own scale, which carries the chip's gain error) and refuse data whose own field departs
    // from it by more than kMaxExpectedFieldDeparture (see scale_to_expected_field); the
    // ellipsoid and hybrid fits scale to it too. Without it, the data's own scale. (The braces
    // keep -Wmissing-field-initializers quiet for positional FitOptions{gain}.)
    std::optional<double> expected_field_ut{};
    // Ellipsoid: the local inclination (degrees, positive down) its expected heading error is
    // computed at; without it kAssumedInclinationDeg (fit_quality.hpp).
    std::optional<double> expected_inclination_deg{};
};

// Limits the fits refuse beyond (FitError), here so tests and documentation can name them.
inline constexpr double kMinAxisToNoiseRatio = 100.0;  // |d_k| against its own uncertainty
inline constexpr double kMinVerticalFieldUt = 2.0;     // |V| below this: too near the magnetic equator
inline constexpr double kMaxConditionNumber = 10.0;    // of C, the recovered axes in raw space
// |data's field / expected field - 1| beyond this: not the Earth's field at that place (a magnet
// or steel near the brick, or the wrong place). The chip's own gain tolerance is 5 %.
inline constexpr double kMaxExpectedFieldDeparture = 0.25;

// The paper's algorithm exactly: centres of the 0/180 positions, axis vectors each divided
// by its most significant member, M = C^-1, offset by eqs 2.2-2.3; applied as M (raw - B).
// Throws FitError naming what is missing or unusable.
Calibration fit_seed(const Samples& samples, const FitOptions& options = {});

// The same geometry without the paper's losses: one common signed scale for the columns,
// every sample used, whole-turn faces centred by a planar ellipse fit, the offset by
// options.six_face_offset.
Calibration fit_six_face(const Samples& samples, const FitOptions& options = {});

// Dispatches to the fit for `method` (one of fit_methods()); FitError for identity.
Calibration fit(CalibrationMethod method, const Samples& samples, const FitOptions& options = {});

// When options.expected_field_ut is set: refuses (FitError naming both figures) a calibration
// whose mean corrected field departs from it by more than kMaxExpectedFieldDeparture, else
// scales its matrix so the mean corrected field is the expected one (mean_field_ut and
// vertical_field_ut scale with it; the spread and the axis angles do not change, nor does any
// heading) and records expected_field_ut. Without it, returns `cal` as it is. Every fit ends
// with it.
Calibration scale_to_expected_field(Calibration cal, const FitOptions& options);

// Quality figures of a calibration over a set of samples (used by the fits and by tests):
// field spread, mean field, axis angles, direction coverage and sample count over every finite,
// unsaturated sample. The other figures are left 0: only a fit knows them.
Quality evaluate_quality(const Calibration& cal, const Samples& samples);

}  // namespace magcald
