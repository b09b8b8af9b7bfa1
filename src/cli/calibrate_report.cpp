#include "magcald/cli/calibrate_report.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/text.hpp"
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

double horizontal_field_ut(const Calibration& cal) {
    const Quality& q = cal.quality;
    if (!knows_the_vertical(cal)) return q.mean_field_ut * std::cos(kAssumedInclinationDeg / kRadToDeg);
    return std::sqrt(std::max(q.mean_field_ut * q.mean_field_ut - q.vertical_field_ut * q.vertical_field_ut, 0.0));
}

constexpr double kMostOfIt = 0.4;  // of the faces part's square

// The face (with its opposite, when both were off) whose circle is most of the faces'
// disagreement, if one is.
std::optional<Quality::EstimateParts::FaceFinding> face_to_blame(const Calibration& cal) {
    const Quality::EstimateParts& parts = cal.quality.estimate_parts;
    if (!parts.worst_face || parts.worst_face->share < kMostOfIt) return std::nullopt;
    return parts.worst_face;
}

// Whether the faces' disagreement is what the estimate's words are about (estimate_reason).
bool faces_dominate(const Calibration& cal) {
    const Quality::EstimateParts& parts = cal.quality.estimate_parts;
    return parts.known && parts.faces_deg > std::max(parts.uncertainty_deg, parts.distortion_deg) &&
           parts.faces_deg > kGoodHeadingDeg / 2;
}

// Which face to redo, and why, when one face's circle is most of the faces' disagreement.
std::string faces_finding(const Calibration& cal) {
    if (!face_to_blame(cal)) {
        return "The faces' readings do not lie on one circle: a half-turn short of 180 degrees, the brick tipped "
               "during a turn, or steel or a magnet near the brick for some faces.";
    }
    const auto worst = *face_to_blame(cal);
    const auto axis = static_cast<std::size_t>(face_axis(worst.face));
    const std::string face = worst.with_opposite ? fmt::format("faces {} and {}", face_name(kAllFaces[2 * axis]),
                                                               face_name(kAllFaces[2 * axis + 1]))
                                                 : fmt::format("face {}", face_name(worst.face));
    const char* its = worst.with_opposite ? "their" : "its";
    const char* circle_is = worst.with_opposite ? "circles are" : "circle is";
    const double horizontal = horizontal_field_ut(cal);
    // Each as the share of the horizontal field it moves a reading by.
    const double centre = horizontal > 0.0 ? worst.centre_off_ut / horizontal : 0.0;
    const double radius = std::abs(worst.radius_off_percent) / 100.0;
    const double tip = worst.tip_deg / kRadToDeg;
    if (tip >= centre && tip >= radius) {
        return fmt::format("Most of it is {}: the brick tipped by about {:.0f} degrees during {} turn. Redo {}, keeping "
                           "the brick flat.",
                           face, std::max(worst.tip_deg, 1.0), its, face);
    }
    if (radius >= centre) {
        return fmt::format("Most of it is {}: {} {} {:.0f} % {} than the other faces' (steel or a magnet near the "
                           "brick while on {}?). Redo {} away from steel.",
                           face, its, circle_is, std::max(std::abs(worst.radius_off_percent), 1.0),
                           worst.radius_off_percent > 0.0 ? "larger" : "smaller", worst.with_opposite ? "them" : "it",
                           face);
    }
    if (cal.method == CalibrationMethod::Seed) {
        return fmt::format("Most of it is {}: {} {} {:.1f} uT off centre, as when two positions are not 180 "
                           "degrees apart. Redo {}, turning exactly half a turn.",
                           face, its, circle_is, worst.centre_off_ut, face);
    }
    return fmt::format("Most of it is {}: {} {} {:.1f} uT off centre (the brick moved, or steel or a magnet was "
                       "near, while on {}). Redo {}.",
                       face, its, circle_is, worst.centre_off_ut, worst.with_opposite ? "them" : "it", face);
}

// What the expected heading error is made of, when the fit that made it is at hand.
std::string estimate_reason(const Calibration& cal) {
    const Quality& q = cal.quality;
    const Quality::EstimateParts& parts = q.estimate_parts;
    const std::string total = about_heading_error(q.expected_heading_error_deg);
    if (!parts.known)
        return fmt::format("The calibration expects {} degrees of heading error (RMS over level headings).", total);
    // The free rotation has no faces to disagree.
    const std::string faces = cal.method == CalibrationMethod::Ellipsoid || cal.method == CalibrationMethod::Gravity
                                  ? std::string()
                                  : fmt::format(", {} from the faces' circles disagreeing",
                                                format_heading_error(parts.faces_deg));
    std::string why = fmt::format(
        "Expected heading error {} degrees RMS: {} from the fit's own uncertainty, {} from the corrected field "
        "strength varying by {:.2f} %{}.",
        total, format_heading_error(parts.uncertainty_deg), format_heading_error(parts.distortion_deg),
        q.field_spread_percent, faces);
    if (faces_dominate(cal)) why += " " + faces_finding(cal);
    return why;
}

// Beyond this the fitted mounting is a half turn (a mirror, two opposite faces swapped), not a
// tilted board: mounting errors are degrees, an upside-down board exactly 180.
constexpr double kTurnedOverMountDeg = 150.0;

// Turned over and with a vertical field that points up, where the place is not known to say
// whether up is right: the signature of a mirrored calibration north of the magnetic equator.
bool looks_turned_over(const Calibration& cal) {
    const Quality& q = cal.quality;
    return knows_the_vertical(cal) &&
           q.estimate_parts.vertical_sign == Quality::EstimateParts::VerticalSign::Unknown &&
           q.vertical_field_ut > 0.0 && mount_angle_deg(q) > kTurnedOverMountDeg;
}

}  // namespace

double mount_angle_deg(const Quality& quality) {
    const auto& r = quality.mount_rotation_deg;
    return std::hypot(r[0], r[1], r[2]);
}

Verdict judge_calibration(const Calibration& cal) {
    const Quality& q = cal.quality;
    Verdict v;
    const double field = q.mean_field_ut;
    v.horizontal_field_ut = horizontal_field_ut(cal);
    v.distortion_heading_rms_deg = q.estimate_parts.distortion_deg;
    v.predicted_heading_rms_deg = q.expected_heading_error_deg;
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
    const Quality::EstimateParts& parts = q.estimate_parts;
    if (parts.vertical_sign == Quality::EstimateParts::VerticalSign::Mirrored) {
        problems.push_back(fmt::format(
            "The vertical field points {} in the corrected readings, but {} at this place: two opposite faces were "
            "put down under each other's names (+x for -x, say), which mirrors every heading. Redo the faces, "
            "checking each label.",
            q.vertical_field_ut > 0.0 ? "up" : "down", q.vertical_field_ut > 0.0 ? "down" : "up"));
    }
    if (looks_turned_over(cal)) {
        problems.push_back(fmt::format(
            "The sensor comes out turned {:.0f} degrees in the body and the vertical field points up, as it does only "
            "south of the magnetic equator. North of it this is a mirrored calibration (two opposite faces put down "
            "under each other's names, or faces on two axes only), wrong on every heading. Give the place "
            "(--latitude and --longitude, or [Location] in the configuration) to have it checked; if it is right "
            "(south of the equator, the board mounted upside down), save it anyway.",
            mount_angle_deg(q)));
    }
    if (!problems.empty()) {
        v.level = Verdict::Level::Redo;
        v.reasons = std::move(problems);
        return v;
    }
    v.reasons.push_back(estimate_reason(cal));
    if (const auto worst = face_to_blame(cal); worst && faces_dominate(cal)) {
        const auto axis = static_cast<std::size_t>(face_axis(worst->face));
        if (worst->with_opposite) v.faces_to_redo = {kAllFaces[2 * axis], kAllFaces[2 * axis + 1]};
        else v.faces_to_redo = {worst->face};
    }
    if (v.predicted_heading_rms_deg <= kGoodHeadingDeg) {
        v.level = Verdict::Level::Good;
    } else if (v.predicted_heading_rms_deg <= kAcceptableHeadingDeg) {
        v.level = Verdict::Level::Acceptable;
    } else {
        v.level = Verdict::Level::Redo;
    }
    if (knows_the_vertical(cal) && parts.vertical_sign == Quality::EstimateParts::VerticalSign::Unknown &&
        q.vertical_field_ut > 0.0) {
        v.reasons.emplace_back(
            "The vertical field points up in the corrected readings, as it does only south of the magnetic equator. "
            "North of it, two opposite faces were put down under each other's names, which mirrors every heading: "
            "give the place (--latitude and --longitude, or [Location] in the configuration) to have it checked.");
    }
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
    if (cal.method == CalibrationMethod::Ellipsoid || cal.method == CalibrationMethod::Hybrid ||
        cal.method == CalibrationMethod::Gravity) {
        // The parts are known only to the fit that made the calibration, not to its file.
        const Quality::EstimateParts& parts = q.estimate_parts;
        out += fmt::format("Coverage:      {:.0f} % of the direction sphere, {} readings rejected{}\n",
                           q.coverage_percent, q.rejected_count,
                           parts.known ? fmt::format(", {} deg heading error from the fit's own uncertainty",
                                                     format_heading_error(parts.uncertainty_deg))
                                       : std::string());
    }
    if (cal.method == CalibrationMethod::Hybrid) {
        const auto& r = q.mount_rotation_deg;
        out += fmt::format("Mounting:      the sensor is turned {:.2f} deg in the body (rotation vector {:.2f} {:.2f} "
                           "{:.2f} deg)\n",
                           mount_angle_deg(q), r[0], r[1], r[2]);
    }
    if (cal.method == CalibrationMethod::Gravity) {
        const auto& r = q.mount_rotation_deg;
        out += fmt::format("Mounting:      the magnetometer is turned {:.2f} deg against the accelerometer, whose axes "
                           "are the body's (rotation vector {:.2f} {:.2f} {:.2f} deg)\n",
                           mount_angle_deg(q), r[0], r[1], r[2]);
    }
    out += fmt::format("Field spread:  {:.2f} %   noise {:.3f} uT   axes at {:.2f} / {:.2f} / {:.2f} deg\n",
                       q.field_spread_percent, q.noise_ut, q.axis_angles_deg[0], q.axis_angles_deg[1],
                       q.axis_angles_deg[2]);
    out += fmt::format("Heading:       {} deg RMS error expected, {:.2f} deg jitter per reading\n",
                       about_heading_error(verdict.predicted_heading_rms_deg), verdict.jitter_deg);
    out += fmt::format("Verdict:       {}\n", to_upper(level_name(verdict.level)));
    for (const auto& reason : verdict.reasons) out += "  " + reason + "\n";
    return out;
}

std::string calibrate_accelerometer(std::span<const AccelPose> poses, AccelModel model, Calibration& cal) {
    if (cal.method == CalibrationMethod::Gravity && cal.accel) {
        // The fit made it from the still poses: the body frame is the accelerometer's.
        cal.accel->model = model;
        std::string words = fmt::format("Accelerometer: {} calibrated from the still poses: expected tilt error "
                                        "{:.2f} deg; its axes are the body's (x forward).\n",
                                        accel_name(model), cal.accel->expected_tilt_error_deg);
        // cal.matrix turns the magnetometer's readings into the accelerometer's frame.
        if (const std::string mount = accel_mount_in_words(cal.matrix.transpose()); !mount.empty())
            words += fmt::format("Accelerometer mount: {}; measured here, and corrected by this calibration.\n", mount);
        return words;
    }
    try {
        AccelFit fit = fit_six_position(poses);
        fit.calibration.model = model;
        cal.accel = fit.calibration;
        std::string words = fmt::format("Accelerometer: {} calibrated on the six faces: residual {:.1f} mg, expected "
                                        "tilt error {:.2f} deg.\n",
                                        accel_name(model), 1000.0 * fit.rms_residual_g,
                                        fit.calibration.expected_tilt_error_deg);
        if (const std::string mount = accel_mount_in_words(fit.calibration.matrix); !mount.empty())
            words += fmt::format("Accelerometer mount: {}; measured here, and corrected by this calibration.\n", mount);
        return words;
    } catch (const FitError& e) {
        cal.accel.reset();
        return fmt::format("Accelerometer: not calibrated ({}); the magnetometer's calibration stands.\n", e.what());
    }
}

std::string describe_gyro_bias(const GyroBias& bias, const GyroBiasMeasurement& measured) {
    const Eigen::Vector3d& b = bias.bias_dps;
    return fmt::format("Gyroscope bias {:.3f} {:.3f} {:.3f} deg/s at {:.1f} C ({}'s own axes; held still {:.1f} s, "
                       "spread {:.3f} deg/s): the daemon's attitude filter starts from it.\n",
                       b.x(), b.y(), b.z(), bias.temperature_c, accel_name(bias.model), measured.seconds,
                       measured.spread_dps.maxCoeff());
}

}  // namespace magcald::cli
