// Calibration fits from six-face samples (see shared six-face.md). Pure: no I/O.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/samples.hpp"

#include <string_view>

namespace magcald {

enum class FitMethod { Seed, SixFace };

std::string_view method_name(FitMethod method);            // "seed" / "six-face"
std::optional<FitMethod> parse_method(std::string_view text);

struct FitOptions {
    double gain_lsb_per_gauss = kDefaultGainLsbPerGauss;
};

// The paper's algorithm exactly: centres of the 0/180 positions, axis vectors each divided
// by its most significant member, M = C^-1, offset by eqs 2.2-2.3; applied as M (raw - B).
// Throws FitError naming what is missing or unusable.
Calibration fit_seed(const Samples& samples, const FitOptions& options = {});

// The same geometry without the paper's losses: one common signed scale for the columns,
// every sample used, whole-turn faces centred by a planar ellipse fit.
Calibration fit_six_face(const Samples& samples, const FitOptions& options = {});

Calibration fit(FitMethod method, const Samples& samples, const FitOptions& options = {});

// Quality figures of a calibration over a set of samples (used by the fits and by tests).
Quality evaluate_quality(const Calibration& cal, const Samples& samples);

}  // namespace magcald
