// The verdict at the end of `magcald calibrate`: what the quality figures mean for the
// heading, in words a maker understands (pure, no I/O).
#pragma once

#include "magcald/core/calibration.hpp"

#include <string>
#include <vector>

namespace magcald::cli {

struct Verdict {
    enum class Level { Good, Acceptable, Redo };
    Level level = Level::Redo;
    // Heading error (RMS, degrees) from the distortion the calibration leaves: the spread of
    // the corrected field strength, less the part the noise explains.
    double predicted_heading_rms_deg = 0.0;
    // Heading jitter of one reading (RMS, degrees): noise over the horizontal field.
    double jitter_deg = 0.0;
    double horizontal_field_ut = 0.0;
    std::vector<std::string> reasons;  // why, one sentence each
};

inline constexpr double kGoodHeadingDeg = 1.0;
inline constexpr double kAcceptableHeadingDeg = 3.0;

Verdict judge_calibration(const Calibration& cal);

std::string_view level_name(Verdict::Level level);  // "good" / "acceptable" / "redo"

// The matrix, offset, quality figures and the verdict, as lines for the screen.
std::string format_report(const Calibration& cal, const Verdict& verdict);

}  // namespace magcald::cli
