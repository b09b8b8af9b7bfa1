// An SVG picture of a calibration (pure: samples and a calibration in, SVG text out): the
// readings before and after correction in three projections (XY, YZ, ZX), each face's circle
// centre, and the recovered axes -- the views of the paper's figures 2, 4 and 5; free-rotation rows
// (no face) in grey on the same sphere, and their directions on an equal-area map of it.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/samples.hpp"

#include <string>

namespace magcald {

struct SvgPlotOptions {
    int points_per_face = 200;  // readings drawn per face at most (evenly thinned)
    std::string title = "magcald calibrate";
};

std::string render_calibration_svg(const Samples& samples, const Calibration& cal, const SvgPlotOptions& options = {});

}  // namespace magcald
