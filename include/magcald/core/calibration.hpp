// A calibration: corrected = Matrix * (raw_uT - Offset), with raw_uT = counts * 100 / gain.
#pragma once

#include "magcald/core/accel_calibration.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/core/samples.hpp"
#include "magcald/core/wmm.hpp"

#include <Eigen/Core>
#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace magcald {

// Default HMC5883L gain setting (GN=1), LSB per gauss.
inline constexpr double kDefaultGainLsbPerGauss = 1090.0;

// Converts raw counts to microtesla at a gain in LSB/gauss (1 G = 100 uT).
inline Eigen::Vector3d counts_to_microtesla(const Eigen::Vector3d& counts, double gain_lsb_per_gauss) {
    return counts * (100.0 / gain_lsb_per_gauss);
}

// How a calibration was made. Text only at the edges (files, D-Bus, the command line).
enum class CalibrationMethod {
    Identity,  // no calibration: the raw field
    Seed,      // the founding paper's six-face recipe, exactly
    SixFace,   // the same geometry without the recipe's losses
    Ellipsoid, // free rotation: offset and soft iron, no reference to the body
    Hybrid,    // the ellipsoid's shape, the faces' gravity reference, one joint refinement
    Gravity,   // the ellipsoid's shape, the accelerometer's vertical in still poses: no brick
};

// "identity", "seed", "six-face", "ellipsoid", "hybrid", "gravity".
std::string_view method_name(CalibrationMethod method);
// The inverse; nullopt for an unknown name.
std::optional<CalibrationMethod> parse_method(std::string_view text);
// The methods a fit can make (all but identity), in the order the command line lists them.
std::span<const CalibrationMethod> fit_methods();
// Every method, identity first: what a calibration file or SetCalibration may name.
std::span<const CalibrationMethod> all_methods();
// "seed, six-face, ellipsoid, hybrid" and the like, for messages.
std::string method_names(std::span<const CalibrationMethod> methods);

// Figures that tell how far a fit can be trusted; written to the calibration file.
struct Quality {
    double field_spread_percent = 0.0;    // std dev of |corrected| over all samples, % of its mean
    double mean_field_ut = 0.0;           // mean |corrected| (uT)
    std::array<double, 3> axis_angles_deg{90.0, 90.0, 90.0};  // angles X^Y, Y^Z, Z^X of recovered axes
    double vertical_field_ut = 0.0;       // vertical component V the axes were scaled by (signed)
    double noise_ut = 0.0;                // noise estimated from the data (uT, per axis)
    int sample_count = 0;                 // samples the fit used
    // Share (%) of the direction sphere's equal-area cells (sphere_coverage.hpp) that hold a
    // corrected reading: how much of the sphere the data show.
    double coverage_percent = 0.0;
    int rejected_count = 0;               // readings the fit rejected as outliers (not in sample_count)
    // The RMS heading error over level headings this calibration is expected to leave, in
    // degrees: its estimate from the data (finish_heading_error_estimate, fit_quality.hpp).
    double expected_heading_error_deg = 0.0;
    // What that estimate is made of, known only to the fit that made it (not in the file).
    struct EstimateParts {
        bool known = false;            // set by the fit; a calibration read from its file has only the total
        double uncertainty_deg = 0.0;  // the fit's own uncertainty (residuals, noise, geometry)
        double distortion_deg = 0.0;   // the corrected field strength's spread beyond the noise
        double faces_deg = 0.0;        // the faces' circles disagreeing (half-turns, tips, steel)
        // The vertical field's sign against the place's (when the place is known): a pair of
        // faces swapped, which mirrors every heading.
        enum class VerticalSign { Unknown, Agrees, Mirrored } vertical_sign = VerticalSign::Unknown;
        // The face whose circle disagrees most with the others, when one adds to the faces part;
        // with its opposite face when that adds at least half as much (both were near steel).
        struct FaceFinding {
            Face face = Face::PlusZ;
            bool with_opposite = false;
            double centre_off_ut = 0.0;       // its circle's centre off the up axis
            double radius_off_percent = 0.0;  // its radius against the others' mean, signed
            double tip_deg = 0.0;             // how far the tipped readings tilted, roughly
            double share = 0.0;               // of the faces part's square (0..1), with the opposite's
        };
        std::optional<FaceFinding> worst_face;
    } estimate_parts{};
    // How the sensor package is turned against the body (rotation vector, degrees); zero where
    // the method cannot see it (ellipsoid: no gravity reference).
    std::array<double, 3> mount_rotation_deg{0.0, 0.0, 0.0};
};

// The gyroscope's zero-rate output as `magcald calibrate` measured it, the board held still: the
// mean of its readings. The daemon starts its attitude filter from it (the rest detector then
// refines it). In the chip's own raw axes, as read (chip::ImuFrame::gyro_dps: deg/s, right hand),
// not turned into the body frame: the daemon turns it with the calibration in use
// (body_angular_rate, core/compass.hpp), so a later accelerometer calibration or mount applies
// to it too.
struct GyroBias {
    AccelModel model = AccelModel::Mpu6050;              // the inertial chip it was measured on
    Eigen::Vector3d bias_dps = Eigen::Vector3d::Zero();  // deg/s, the chip's x y z
    // The chip temperature it was measured at (degrees C): an MPU6050's bias drifts with it, by
    // up to 0.16 deg/s per degree (fusion.md section 1).
    double temperature_c = 25.0;
};

struct Calibration {
    CalibrationMethod method = CalibrationMethod::Identity;
    Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
    Eigen::Vector3d offset_ut = Eigen::Vector3d::Zero();  // hard-iron offset, raw space, uT
    double gain_lsb_per_gauss = kDefaultGainLsbPerGauss;
    ChipModel chip = ChipModel::Hmc5883l;
    std::string date;                     // ISO 8601 UTC, set when the fit is made
    Quality quality;
    // The field strength the fit scaled the corrected field to (uT), when the place's field was
    // known (FitOptions::expected_field_ut), and the place it came from.
    std::optional<double> expected_field_ut;
    std::optional<GeodeticPosition> location;
    // The accelerometer's calibration, made in the same run (its model is the chip it belongs to).
    std::optional<AccelCalibration> accel;
    // The gyroscope's bias, measured in the same run (a chip with a gyroscope, read directly).
    std::optional<GyroBias> gyro_bias;
};

// Applies a calibration to a raw reading in microtesla.
inline Eigen::Vector3d apply_calibration(const Calibration& cal, const Eigen::Vector3d& raw_ut) {
    return cal.matrix * (raw_ut - cal.offset_ut);
}

}  // namespace magcald
