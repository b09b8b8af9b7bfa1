#include "magcald/cli/calibrate_report.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace magcald::cli {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kMinVerticalUt = 10.0;    // below this the axis vectors drown in noise
constexpr double kMinFieldUt = 20.0;       // Earth's field is 22..67 uT everywhere
constexpr double kMaxFieldUt = 75.0;
constexpr double kMaxAxisSkewDeg = 10.0;   // real sensors are within a few degrees of square

}  // namespace

std::string_view level_name(Verdict::Level level) {
    switch (level) {
        case Verdict::Level::Good: return "good";
        case Verdict::Level::Acceptable: return "acceptable";
        case Verdict::Level::Redo: return "redo";
    }
    return "redo";
}

Verdict judge_calibration(const Calibration& cal) {
    const Quality& q = cal.quality;
    Verdict v;
    const double field = q.mean_field_ut;
    v.horizontal_field_ut = std::sqrt(std::max(field * field - q.vertical_field_ut * q.vertical_field_ut, 0.0));
    const double spread = q.field_spread_percent / 100.0;
    const double noise_part = field > 0.0 ? q.noise_ut / field : 0.0;
    const double distortion = std::sqrt(std::max(spread * spread - noise_part * noise_part, 0.0));
    v.predicted_heading_rms_deg = distortion * kRadToDeg;
    v.jitter_deg = v.horizontal_field_ut > 0.0 ? q.noise_ut / v.horizontal_field_ut * kRadToDeg : 0.0;

    std::vector<std::string> problems;
    if (std::abs(q.vertical_field_ut) < kMinVerticalUt) {
        problems.push_back(fmt::format(
            "The vertical field is only {:.1f} uT; the six faces need a clearly vertical field to find the axes.",
            q.vertical_field_ut));
    }
    if (field < kMinFieldUt || field > kMaxFieldUt) {
        problems.push_back(fmt::format(
            "The corrected field is {:.1f} uT, not the Earth's 22..67 uT: steel or a magnet near the brick?",
            field));
    }
    for (double angle : q.axis_angles_deg) {
        if (std::abs(angle - 90.0) > kMaxAxisSkewDeg) {
            problems.push_back(fmt::format(
                "The recovered axes are {:.1f} degrees apart instead of about 90: a face was probably "
                "put down with the wrong side up.",
                angle));
            break;
        }
    }
    if (!problems.empty()) {
        v.level = Verdict::Level::Redo;
        v.reasons = std::move(problems);
        return v;
    }
    const std::string why = fmt::format(
        "The corrected field strength varies by {:.2f} % over all readings, which leaves about {:.2f} "
        "degrees of heading error.",
        q.field_spread_percent, v.predicted_heading_rms_deg);
    if (v.predicted_heading_rms_deg <= kGoodHeadingDeg) {
        v.level = Verdict::Level::Good;
    } else if (v.predicted_heading_rms_deg <= kAcceptableHeadingDeg) {
        v.level = Verdict::Level::Acceptable;
    } else {
        v.level = Verdict::Level::Redo;
    }
    v.reasons.push_back(why);
    if (v.level != Verdict::Level::Good) {
        v.reasons.push_back("Keep the brick flat and still on each face, away from steel, and turn it evenly; "
                            "the six-face method with whole turns is the more forgiving one.");
    }
    return v;
}

std::string format_report(const Calibration& cal, const Verdict& verdict) {
    const Quality& q = cal.quality;
    std::string out;
    out += fmt::format("Method {}, {} readings, gain {} LSB/gauss.\n", method_name(cal.method), q.sample_count,
                       cal.gain_lsb_per_gauss);
    out += "Matrix (corrected = M (raw_uT - offset)):\n";
    for (int r = 0; r < 3; ++r) {
        out += fmt::format("  [{:9.5f} {:9.5f} {:9.5f}]\n", cal.matrix(r, 0), cal.matrix(r, 1), cal.matrix(r, 2));
    }
    out += fmt::format("Offset (uT):   {:.3f} {:.3f} {:.3f}\n", cal.offset_ut.x(), cal.offset_ut.y(),
                       cal.offset_ut.z());
    out += fmt::format("Field:         {:.2f} uT, vertical {:.2f} uT, horizontal {:.2f} uT\n", q.mean_field_ut,
                       q.vertical_field_ut, verdict.horizontal_field_ut);
    out += fmt::format("Field spread:  {:.2f} %   noise {:.3f} uT   axes at {:.2f} / {:.2f} / {:.2f} deg\n",
                       q.field_spread_percent, q.noise_ut, q.axis_angles_deg[0], q.axis_angles_deg[1],
                       q.axis_angles_deg[2]);
    out += fmt::format("Heading:       about {:.2f} deg RMS error expected, {:.2f} deg jitter per reading\n",
                       verdict.predicted_heading_rms_deg, verdict.jitter_deg);
    std::string verdict_word = std::string(level_name(verdict.level));
    std::transform(verdict_word.begin(), verdict_word.end(), verdict_word.begin(), ::toupper);
    out += fmt::format("Verdict:       {}\n", verdict_word);
    for (const auto& reason : verdict.reasons) out += "  " + reason + "\n";
    return out;
}

}  // namespace magcald::cli
