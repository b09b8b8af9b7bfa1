// The `auto` method: the best fit the data support, and why. Pure math.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/samples.hpp"

#include <string>
#include <vector>

namespace magcald {

struct MethodChoice {
    CalibrationMethod method = CalibrationMethod::SixFace;
    std::string reason;  // one sentence for the CLI: which kinds of rows decided it
};

// The order auto tries, best first, from the kinds of rows alone: hybrid when there are both
// free-rotation and face rows, then six-face when there are face rows, then ellipsoid when there
// are free rows. Throws FitError when there are no samples.
std::vector<MethodChoice> candidate_methods(const Samples& samples);

struct AutoFit {
    Calibration calibration;  // its method is the one chosen, never "auto"
    CalibrationMethod method = CalibrationMethod::SixFace;
    std::string reason;       // why this method, and which better ones refused and why
};

// Fits the candidates in order and keeps the first that does not refuse. Throws FitError
// naming every candidate's refusal when all refuse.
AutoFit fit_auto(const Samples& samples, const FitOptions& options = {});

}  // namespace magcald
