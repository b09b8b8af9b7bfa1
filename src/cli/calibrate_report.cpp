#include "magcald/cli/calibrate_report.hpp"

#include "magcald/core/fit_quality.hpp"
#include "magcald/core/units.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace magcald::cli {
namespace {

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

namespace {

// The ellipsoid has no gravity reference: it cannot know the vertical.
bool knows_the_vertical(const Calibration& cal) { return cal.method != CalibrationMethod::Ellipsoid; }

double horizontal_field_ut(const Calibration& cal) {
    const Quality& q = cal.quality;
    if (!knows_the_vertical(cal)) return q.mean_field_ut * std::cos(kAssumedInclinationDeg / kRadToDeg);
    return std::sqrt(std::max(q.mean_field_ut * q.mean_field_ut - q.vertical_field_ut * q.vertical_field_ut, 0.0));
}

}  // namespace

Verdict judge_calibration(const Calibration& cal) {
    const Quality& q = cal.quality;
    Verdict v;
    const double field = q.mean_field_ut;
    v.horizontal_field_ut = horizontal_field_ut(cal);
    const double spread = q.field_spread_percent / 100.0;
    const double noise_part = field > 0.0 ? q.noise_ut / field : 0.0;
    const double distortion = std::sqrt(std::max(spread * spread - noise_part * noise_part, 0.0));
    v.distortion_heading_rms_deg = distortion * kRadToDeg;
    const double uncertainty = std::isfinite(q.expected_heading_error_deg) ? q.expected_heading_error_deg : 0.0;
    v.predicted_heading_rms_deg = std::hypot(v.distortion_heading_rms_deg, uncertainty);
    v.jitter_deg = v.horizontal_field_ut > 0.0 ? q.noise_ut / v.horizontal_field_ut * kRadToDeg : 0.0;

    std::vector<std::string> problems;
    if (knows_the_vertical(cal) && std::abs(q.vertical_field_ut) < kMinVerticalUt) {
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
        "The corrected field strength varies by {:.2f} % over all readings ({} degrees of heading error beyond "
        "the noise), and the fit's own uncertainty leaves {}: {} degrees RMS in all.",
        q.field_spread_percent, format_heading_error(v.distortion_heading_rms_deg),
        format_heading_error(uncertainty), about_heading_error(v.predicted_heading_rms_deg));
    if (v.predicted_heading_rms_deg <= kGoodHeadingDeg) {
        v.level = Verdict::Level::Good;
    } else if (v.predicted_heading_rms_deg <= kAcceptableHeadingDeg) {
        v.level = Verdict::Level::Acceptable;
    } else {
        v.level = Verdict::Level::Redo;
    }
    v.reasons.push_back(why);
    if (!knows_the_vertical(cal)) {
        v.reasons.push_back(fmt::format(
            "Without a gravity reference the ellipsoid cannot see how the sensor sits in the body: a tilt of e "
            "degrees costs about e tan(inclination) degrees of heading ({:.1f} e at {:.0f} degrees). Mount it level, "
            "or add the six faces of a brick (--method hybrid).",
            std::tan(kAssumedInclinationDeg / kRadToDeg), kAssumedInclinationDeg));
    }
    if (v.level != Verdict::Level::Good) {
        v.reasons.emplace_back("Keep the brick flat and still on each face, away from steel, and turn it evenly; "
                            "the six-face method with whole turns is the more forgiving one.");
    }
    return v;
}

namespace {

// Below this a figure would round to 0.00 at two decimals.
constexpr double kSmallestShownHeadingErrorDeg = 0.005;

bool shown_as_figure(double deg) { return std::isfinite(deg) && deg >= kSmallestShownHeadingErrorDeg; }

}  // namespace

std::string format_heading_error(double deg) {
    if (!std::isfinite(deg)) return "unknown";
    if (!shown_as_figure(deg)) return "under 0.01";
    return fmt::format("{:.2f}", deg);
}

std::string about_heading_error(double deg) {
    const std::string figure = format_heading_error(deg);
    return shown_as_figure(deg) ? "about " + figure : figure;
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
    if (knows_the_vertical(cal)) {
        out += fmt::format("Field:         {:.2f} uT, vertical {:.2f} uT, horizontal {:.2f} uT\n", q.mean_field_ut,
                           q.vertical_field_ut, verdict.horizontal_field_ut);
    } else {
        out += fmt::format("Field:         {:.2f} uT (no gravity reference: the vertical is unknown)\n", q.mean_field_ut);
    }
    if (cal.method == CalibrationMethod::Ellipsoid || cal.method == CalibrationMethod::Hybrid) {
        out += fmt::format("Coverage:      {:.0f} % of the direction sphere, {} readings rejected, {} deg heading "
                           "error from the fit's own uncertainty\n",
                           q.coverage_percent, q.rejected_count, format_heading_error(q.expected_heading_error_deg));
    }
    if (cal.method == CalibrationMethod::Hybrid) {
        const auto& r = q.mount_rotation_deg;
        out += fmt::format("Mounting:      the sensor is turned {:.2f} deg in the body (rotation vector {:.2f} {:.2f} "
                           "{:.2f} deg)\n",
                           std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), r[0], r[1], r[2]);
    }
    out += fmt::format("Field spread:  {:.2f} %   noise {:.3f} uT   axes at {:.2f} / {:.2f} / {:.2f} deg\n",
                       q.field_spread_percent, q.noise_ut, q.axis_angles_deg[0], q.axis_angles_deg[1],
                       q.axis_angles_deg[2]);
    out += fmt::format("Heading:       {} deg RMS error expected, {:.2f} deg jitter per reading\n",
                       about_heading_error(verdict.predicted_heading_rms_deg), verdict.jitter_deg);
    std::string verdict_word = std::string(level_name(verdict.level));
    std::transform(verdict_word.begin(), verdict_word.end(), verdict_word.begin(), ::toupper);
    out += fmt::format("Verdict:       {}\n", verdict_word);
    for (const auto& reason : verdict.reasons) out += "  " + reason + "\n";
    return out;
}

}  // namespace magcald::cli
