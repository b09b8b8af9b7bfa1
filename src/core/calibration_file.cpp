#include "magcald/core/calibration_file.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/ini.hpp"
#include "magcald/core/utc_time.hpp"
#include "magcald/core/text.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <span>
#include <vector>

namespace magcald {
namespace {

constexpr std::string_view kSection = "Calibration";

// Plausibility limits. A real correction matrix is close to a rotation times a scale near 1
// (gain errors of a few percent, a few degrees of non-orthogonality); anything far outside
// these limits is a typo, a unit mix-up or a fit gone wrong, and would make headings garbage.
constexpr double kMaxMatrixEntry = 10.0;
constexpr double kMinSingularValue = 0.05;
constexpr double kMaxConditionNumber = 20.0;
// The HMC5883L measures at most +-8 gauss (800 uT); an offset beyond that cannot be real.
constexpr double kMaxOffsetNormUt = 800.0;

// A list of exactly `count` finite numbers separated by spaces (or tabs).
std::vector<double> parse_numbers(std::string_view value, std::size_t count, std::string_view what) {
    const std::vector<std::string_view> fields = split_whitespace(value);
    if (fields.size() != count) {
        throw ParseError(fmt::format("expected {} numbers ({}), got {}", count, what, fields.size()));
    }
    std::vector<double> numbers;
    numbers.reserve(count);  // exactly: a read past the last number is past the allocation
    for (std::size_t i = 0; i < fields.size(); ++i) {
        const std::optional<double> number = parse_finite_double(fields[i]);
        if (!number) {
            throw ParseError(fmt::format("value {} '{}' is not a finite number", i + 1, fields[i]));
        }
        numbers.push_back(*number);
    }
    return numbers;
}

double parse_one_number(std::string_view value) { return parse_numbers(value, 1, "one number")[0]; }

// Named apart from the other core files' helpers: the core is compiled as unity units, where
// every file's anonymous namespace is one.
namespace cal_ranges_internal {

// The range of `key` in kCalibrationValueRanges (every numeric key has one).
const CalibrationValueRange& range_of(std::string_view key) {
    const CalibrationValueRange* range = calibration_value_range(key);
    if (range == nullptr) throw Error(fmt::format("no range for calibration key {}", key));
    return *range;
}

// Throws ParseError "[value I (]VALUE[)] is outside LOW to HIGH UNIT: not a plausible WHAT".
void check_in_range(const CalibrationValueRange& range, double number, std::string_view which = {}) {
    const bool zero = range.zero_means_unknown && number == 0.0;
    if (!zero && !(number >= range.low && number <= range.high)) {
        const std::string value = which.empty() ? fmt::format("{}", number) : fmt::format("{} ({})", which, number);
        throw ParseError(fmt::format("{} is outside {} to {} {}{}: not a plausible {}", value, range.low, range.high,
                                     range.unit, range.zero_means_unknown ? " (or 0: not measured)" : "",
                                     range.what));
    }
    if (range.whole && number != std::floor(number))
        throw ParseError(fmt::format("{} is not a whole number of {}", number, range.unit));
}

// One number within its key's range.
double parse_ranged(std::string_view key, std::string_view value) {
    const double number = parse_one_number(value);
    check_in_range(range_of(key), number);
    return number;
}

// `count` numbers, each within its key's range.
std::vector<double> parse_ranged_numbers(std::string_view key, std::string_view value, std::size_t count,
                                         std::string_view what) {
    std::vector<double> numbers = parse_numbers(value, count, what);
    for (std::size_t i = 0; i < numbers.size(); ++i)
        check_in_range(range_of(key), numbers[i], fmt::format("value {}", i + 1));
    return numbers;
}

}  // namespace cal_ranges_internal

void validate_matrix(const Eigen::Matrix3d& matrix) {
    if (!matrix.allFinite()) throw ParseError("the matrix has a non-finite entry");
    const double largest_entry = matrix.cwiseAbs().maxCoeff();
    if (largest_entry > kMaxMatrixEntry) {
        throw ParseError(fmt::format("the matrix has an entry of magnitude {}; entries beyond {} are not a "
                                     "plausible calibration", largest_entry, kMaxMatrixEntry));
    }
    const Eigen::Vector3d singular = Eigen::JacobiSVD<Eigen::Matrix3d>(matrix).singularValues();
    if (singular(2) < kMinSingularValue) {
        throw ParseError(fmt::format("the matrix is singular or nearly so (smallest singular value {}, "
                                     "minimum {}): it would flatten the field", singular(2), kMinSingularValue));
    }
    const double condition = singular(0) / singular(2);
    if (condition > kMaxConditionNumber) {
        throw ParseError(fmt::format("the matrix is implausibly distorting (condition number {:.3g}, "
                                     "at most {})", condition, kMaxConditionNumber));
    }
    // A sensor's axes are right-handed like the body's: a correction with a negative
    // determinant is a reflection, and a reflected field gives a mirrored heading.
    const double determinant = matrix.determinant();
    if (determinant < 0) {
        throw ParseError(fmt::format("the matrix is a reflection (determinant {:.4g} < 0): it would mirror the "
                                     "heading (a swapped face pair or a sign typo)", determinant));
    }
}

void validate_offset(const Eigen::Vector3d& offset_ut) {
    if (!offset_ut.allFinite()) throw ParseError("the offset has a non-finite component");
    if (offset_ut.norm() > kMaxOffsetNormUt) {
        throw ParseError(fmt::format("the offset ({} {} {} uT, magnitude {:.1f} uT) exceeds the chip's "
                                     "{} uT range: not a plausible hard-iron offset",
                                     offset_ut.x(), offset_ut.y(), offset_ut.z(), offset_ut.norm(),
                                     kMaxOffsetNormUt));
    }
}

void set_method(Calibration& cal, std::string_view value) {
    const std::optional<CalibrationMethod> method = parse_method(value);
    if (!method)
        throw ParseError(fmt::format("unknown method {} (expected one of {})", quote_for_message(value),
                                     method_names(all_methods())));
    cal.method = *method;
}

void set_matrix(Calibration& cal, std::string_view value) {
    const std::vector<double> m = parse_numbers(value, 9, "3x3 row-major");
    Eigen::Matrix3d matrix;
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) matrix(row, col) = m[static_cast<std::size_t>(row * 3 + col)];
    }
    validate_matrix(matrix);
    cal.matrix = matrix;
}

void set_offset(Calibration& cal, std::string_view value) {
    const std::vector<double> o = parse_numbers(value, 3, "x y z in uT");
    const Eigen::Vector3d offset(o[0], o[1], o[2]);
    validate_offset(offset);
    cal.offset_ut = offset;
}

void set_gain(Calibration& cal, std::string_view value) {
    cal.gain_lsb_per_gauss = cal_ranges_internal::parse_ranged("Gain", value);
}

void set_chip(Calibration& cal, std::string_view value) {
    const std::optional<ChipModel> chip = parse_chip_name(value);
    if (!chip)
        throw ParseError(fmt::format("unknown chip {} (known: {})", quote_for_message(value), known_chip_names()));
    cal.chip = *chip;
}

// Only the form the writers use: the daemon turns it into CalibrationTimeUSec, and free text
// could carry spaces the file trims (the value would change on the way back) or, through
// SetCalibration, a line break that writes a key of its own into the file.
void set_date(Calibration& cal, std::string_view value) {
    if (!parse_utc_timestamp(value))
        throw ParseError(fmt::format("{} is not a UTC time like 2026-12-13T16:00:00Z", quote_for_message(value)));
    cal.date = std::string(value);
}

void set_field_spread(Calibration& cal, std::string_view value) {
    cal.quality.field_spread_percent = cal_ranges_internal::parse_ranged("FieldSpreadPercent", value);
}

void set_mean_field(Calibration& cal, std::string_view value) {
    cal.quality.mean_field_ut = cal_ranges_internal::parse_ranged("MeanFieldUT", value);
}

void set_axis_angles(Calibration& cal, std::string_view value) {
    const std::vector<double> angles =
        cal_ranges_internal::parse_ranged_numbers("AxisAnglesDeg", value, 3, "X^Y Y^Z Z^X in degrees");
    std::copy(angles.begin(), angles.end(), cal.quality.axis_angles_deg.begin());  // three: checked above
}

void set_vertical_field(Calibration& cal, std::string_view value) {
    cal.quality.vertical_field_ut = cal_ranges_internal::parse_ranged("VerticalFieldUT", value);
}

void set_noise(Calibration& cal, std::string_view value) {
    cal.quality.noise_ut = cal_ranges_internal::parse_ranged("NoiseUT", value);
}

void set_sample_count(Calibration& cal, std::string_view value) {
    cal.quality.sample_count = static_cast<int>(cal_ranges_internal::parse_ranged("Samples", value));
}

void set_coverage(Calibration& cal, std::string_view value) {
    cal.quality.coverage_percent = cal_ranges_internal::parse_ranged("CoveragePercent", value);
}

void set_rejected_count(Calibration& cal, std::string_view value) {
    cal.quality.rejected_count = static_cast<int>(cal_ranges_internal::parse_ranged("RejectedSamples", value));
}

void set_expected_heading_error(Calibration& cal, std::string_view value) {
    cal.quality.expected_heading_error_deg = cal_ranges_internal::parse_ranged("ExpectedHeadingErrorDeg", value);
}

void set_mount_rotation(Calibration& cal, std::string_view value) {
    const std::vector<double> v =
        cal_ranges_internal::parse_ranged_numbers("MountRotationDeg", value, 3, "rotation vector x y z in degrees");
    for (std::size_t i = 0; i < 3; ++i) cal.quality.mount_rotation_deg[i] = v[i];
}

void set_expected_field(Calibration& cal, std::string_view value) {
    cal.expected_field_ut = cal_ranges_internal::parse_ranged("ExpectedFieldUT", value);
}

GeodeticPosition& location(Calibration& cal) {
    if (!cal.location) cal.location = GeodeticPosition{};
    return *cal.location;
}

void set_latitude(Calibration& cal, std::string_view value) {
    location(cal).latitude_deg = cal_ranges_internal::parse_ranged("Latitude", value);
}

void set_longitude(Calibration& cal, std::string_view value) {
    location(cal).longitude_deg = cal_ranges_internal::parse_ranged("Longitude", value);
}

void set_altitude(Calibration& cal, std::string_view value) {
    location(cal).altitude_km = cal_ranges_internal::parse_ranged("AltitudeKm", value);
}

// An accelerometer's correction is a scale near 1 (3 % off at most on an MPU6050), a few
// percent of cross-axis and a mount rotation; its zero-g offset is under 0.1 g.
constexpr double kMaxAccelMatrixEntry = 2.0;
constexpr double kMinAccelSingularValue = 0.5;
constexpr double kMaxAccelOffsetG = 0.5;

AccelCalibration& accel(Calibration& cal) {
    if (!cal.accel) cal.accel = AccelCalibration{};
    return *cal.accel;
}

void set_accel_chip(Calibration& cal, std::string_view value) {
    const std::optional<AccelModel> model = parse_accel_name(value);
    if (!model)
        throw ParseError(fmt::format("unknown accelerometer {} (known: {})", quote_for_message(value),
                                     known_accel_names()));
    accel(cal).model = *model;
}

void set_accel_matrix(Calibration& cal, std::string_view value) {
    const std::vector<double> m = parse_numbers(value, 9, "3x3 row-major");
    const Eigen::Matrix3d matrix = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data());
    if (matrix.cwiseAbs().maxCoeff() > kMaxAccelMatrixEntry)
        throw ParseError(fmt::format("an entry beyond {} is not a plausible accelerometer correction",
                                     kMaxAccelMatrixEntry));
    const Eigen::Vector3d singular = Eigen::JacobiSVD<Eigen::Matrix3d>(matrix).singularValues();
    if (singular(2) < kMinAccelSingularValue)
        throw ParseError(fmt::format("the matrix is singular or nearly so (smallest singular value {}, minimum {})",
                                     singular(2), kMinAccelSingularValue));
    if (matrix.determinant() < 0)
        throw ParseError("the matrix is a reflection (determinant < 0): it would turn the vertical upside down "
                         "on one axis");
    accel(cal).matrix = matrix;
}

void set_accel_offset(Calibration& cal, std::string_view value) {
    const std::vector<double> o = parse_numbers(value, 3, "x y z in g");
    const Eigen::Vector3d offset(o[0], o[1], o[2]);
    if (offset.norm() > kMaxAccelOffsetG)
        throw ParseError(fmt::format("an offset of {:.3f} g is not a plausible zero-g offset (at most {} g)",
                                     offset.norm(), kMaxAccelOffsetG));
    accel(cal).offset_g = offset;
}

void set_accel_tilt_error(Calibration& cal, std::string_view value) {
    accel(cal).expected_tilt_error_deg = cal_ranges_internal::parse_ranged("AccelExpectedTiltErrorDeg", value);
}

// The gyroscope's bias belongs to a chip with a gyroscope: the MPU family (the ADXL345 has none).
GyroBias& gyro_bias(Calibration& cal) {
    if (!cal.gyro_bias) cal.gyro_bias = GyroBias{};
    return *cal.gyro_bias;
}

void set_gyro_chip(Calibration& cal, std::string_view value) {
    const std::optional<AccelModel> model = parse_accel_name(value);
    if (!model)
        throw ParseError(fmt::format("unknown inertial chip {} (known: {})", quote_for_message(value),
                                     known_accel_names()));
    if (*model == AccelModel::Adxl345)
        throw ParseError(fmt::format("the {} has no gyroscope (a gyroscope bias belongs to an MPU6050, MPU6500 or "
                                     "MPU9250)",
                                     accel_name(*model)));
    gyro_bias(cal).model = *model;
}

void set_gyro_bias(Calibration& cal, std::string_view value) {
    const std::vector<double> b =
        cal_ranges_internal::parse_ranged_numbers("GyroBias", value, 3, "x y z in deg/s, the chip's axes");
    gyro_bias(cal).bias_dps = Eigen::Vector3d(b[0], b[1], b[2]);
}

void set_gyro_bias_temperature(Calibration& cal, std::string_view value) {
    gyro_bias(cal).temperature_c = cal_ranges_internal::parse_ranged("GyroBiasTemperatureC", value);
}

struct KeySpec {
    std::string_view name;
    bool required;
    void (*apply)(Calibration&, std::string_view);
};

constexpr std::array<KeySpec, 27> kKeys{{
    {"Method", true, set_method},
    {"Matrix", true, set_matrix},
    {"Offset", true, set_offset},
    {"Gain", true, set_gain},
    {"Chip", false, set_chip},
    {"Date", false, set_date},
    {"FieldSpreadPercent", false, set_field_spread},
    {"MeanFieldUT", false, set_mean_field},
    {"AxisAnglesDeg", false, set_axis_angles},
    {"VerticalFieldUT", false, set_vertical_field},
    {"NoiseUT", false, set_noise},
    {"Samples", false, set_sample_count},
    {"CoveragePercent", false, set_coverage},
    {"RejectedSamples", false, set_rejected_count},
    {"ExpectedHeadingErrorDeg", false, set_expected_heading_error},
    {"MountRotationDeg", false, set_mount_rotation},
    {"ExpectedFieldUT", false, set_expected_field},
    {"Latitude", false, set_latitude},
    {"Longitude", false, set_longitude},
    {"AltitudeKm", false, set_altitude},
    {"AccelChip", false, set_accel_chip},
    {"AccelMatrix", false, set_accel_matrix},
    {"AccelOffsetG", false, set_accel_offset},
    {"AccelExpectedTiltErrorDeg", false, set_accel_tilt_error},
    {"GyroChip", false, set_gyro_chip},
    {"GyroBias", false, set_gyro_bias},
    {"GyroBiasTemperatureC", false, set_gyro_bias_temperature},
}};

std::string known_key_list() {
    std::vector<std::string_view> names;
    names.reserve(kKeys.size());
    for (const KeySpec& key : kKeys) names.push_back(key.name);
    return fmt::format("{}", fmt::join(names, ", "));
}

const KeySpec* find_key(std::string_view name) {
    for (const KeySpec& key : kKeys) {
        if (to_lower(key.name) == to_lower(name)) return &key;
    }
    return nullptr;
}

// Applies one key of the [Calibration] section; throws ParseError without the line number.
void apply_entry(Calibration& cal, std::set<std::string_view>& seen, const IniEntry& entry) {
    if (to_lower(entry.section) != to_lower(kSection)) {
        throw ParseError(entry.section.empty()
                             ? fmt::format("key {} is outside any section (expected it under [{}])",
                                           quote_for_message(entry.key), kSection)
                             : fmt::format("key {} is in section [{}]; only [{}] is allowed",
                                           quote_for_message(entry.key), message_excerpt(entry.section), kSection));
    }
    const KeySpec* key = find_key(entry.key);
    if (key == nullptr) {
        throw ParseError(fmt::format("unknown key {} (known keys: {})", quote_for_message(entry.key), known_key_list()));
    }
    if (!seen.insert(key->name).second) throw ParseError(fmt::format("duplicate key '{}'", key->name));
    try {
        key->apply(cal, entry.value);
    } catch (const ParseError& e) {
        throw ParseError(fmt::format("{}: {}", key->name, e.what()));
    }
}

// A place is a latitude and a longitude (the altitude is optional).
void check_location_keys(const std::set<std::string_view>& seen) {
    if (seen.contains("Latitude") != seen.contains("Longitude") ||
        (seen.contains("AltitudeKm") && !seen.contains("Latitude"))) {
        throw ParseError(fmt::format("a location needs both Latitude and Longitude (AltitudeKm is optional) in "
                                     "section [{}]",
                                     kSection));
    }
}

// Three keys that make one thing only together (`companion`, optional, needs them too), else
// an error naming them.
void require_together(const std::set<std::string_view>& seen, std::string_view thing,
                      const std::array<std::string_view, 3>& keys, std::string_view companion = {}) {
    const auto given = [&seen](std::string_view key) { return seen.contains(key); };
    const bool any = std::any_of(keys.begin(), keys.end(), given) || (!companion.empty() && given(companion));
    if (any && !std::all_of(keys.begin(), keys.end(), given))
        throw ParseError(fmt::format("{} needs {}, {} and {} together in section [{}]", thing, keys[0], keys[1],
                                     keys[2], kSection));
}

// An accelerometer's calibration is its chip, matrix and offset together.
void check_accel_keys(const std::set<std::string_view>& seen) {
    require_together(seen, "an accelerometer calibration", {"AccelChip", "AccelMatrix", "AccelOffsetG"},
                     "AccelExpectedTiltErrorDeg");
}

// A gyroscope's bias is its chip, the bias and the temperature it was measured at together (a
// bias without its temperature cannot be compared with the chip's later one).
void check_gyro_keys(const std::set<std::string_view>& seen) {
    require_together(seen, "a gyroscope bias", {"GyroChip", "GyroBias", "GyroBiasTemperatureC"});
}

// What a calibration says as a whole, beyond each key: identity means no correction at all.
void check_consistency(const Calibration& cal) {
    if (cal.method == CalibrationMethod::Identity &&
        (cal.matrix != Eigen::Matrix3d::Identity() || cal.offset_ut != Eigen::Vector3d::Zero())) {
        throw ParseError("Method is identity but the matrix or offset is not: an identity calibration has the "
                         "identity matrix and a zero offset (name the method that made it)");
    }
}

std::string format_numbers(std::span<const double> numbers) {
    return fmt::format("{}", fmt::join(numbers, " "));
}

// After the first line, which names the writer.
constexpr std::string_view kFileHeader =
    R"(# Read by `magcald apply`, `magcald read` and the daemon. Lines starting with '#' or ';' are
# comments.
#
# A raw reading (counts, X Y Z) is corrected as
#     raw_uT    = counts * 100 / Gain              (1 gauss = 100 uT)
#     corrected = Matrix * (raw_uT - Offset)       (uT, body frame: x forward, y left, z up)
#     heading   = atan2(corrected_y, corrected_x), degrees mapped to [0, 360)
#
# Keys (Method, Matrix, Offset and Gain are required, the others optional):
#   Method              how it was made: seed (the paper's method), six-face, ellipsoid, hybrid,
#                       or identity
#   Matrix              3x3 correction matrix, 9 numbers row-major: m11 m12 m13 m21 ... m33
#   Offset              hard-iron offset, 3 numbers in uT, in the raw (uncorrected) space
#   Gain                gain (LSB per gauss) the raw counts are converted with; 1090 = default
#   Chip                the magnetometer the calibration belongs to
#   Date                when the fit was made (ISO 8601, UTC)
#   FieldSpreadPercent  std dev of |corrected| over the fit's samples, in % of its mean
#   MeanFieldUT         mean |corrected| over the fit's samples (uT)
#   AxisAnglesDeg       angles X^Y Y^Z Z^X between the recovered sensor axes (degrees; ideal 90)
#   VerticalFieldUT     vertical field component the axes were scaled by (uT, signed)
#   NoiseUT             noise estimated from the data (uT per axis)
#   Samples             number of samples the fit used
#   CoveragePercent     share of the direction sphere's 100 equal-area cells holding a reading
#   RejectedSamples     readings the fit rejected as outliers
#   ExpectedHeadingErrorDeg  RMS heading error the fit's own uncertainty leaves (estimate, degrees)
#   MountRotationDeg    the sensor's rotation against the body (rotation vector, degrees; 0 = unknown)
#   ExpectedFieldUT     the Earth's field strength at the place (uT, World Magnetic Model) the
#                       corrected field was scaled to; absent when the place was not given
#   Latitude Longitude  the place (degrees, geodetic, east positive) and its height above the
#   AltitudeKm          WGS-84 ellipsoid (km); Latitude and Longitude come together
#   AccelChip           the accelerometer calibrated in the same run (MPU6050, MPU6500, MPU9250,
#                       ADXL345); with AccelMatrix and AccelOffsetG:
#                           specific force (g, body frame) = AccelMatrix * (raw_g - AccelOffsetG)
#                       raw_g being the chip's counts over its nominal LSB per g
#   AccelExpectedTiltErrorDeg  the tilt error the accelerometer's fit expects to leave (degrees)
#   GyroChip            the inertial chip whose gyroscope bias `magcald calibrate` measured (MPU6050,
#                       MPU6500, MPU9250); with GyroBias and GyroBiasTemperatureC:
#   GyroBias            the gyroscope's mean reading while the board was held still, x y z in deg/s
#                       in the chip's own raw axes, as measured (not turned into the body frame);
#                       the daemon's attitude filter starts from it
#   GyroBiasTemperatureC  the chip temperature it was measured at (degrees C)
)";

}  // namespace

void validate_calibration_values(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset_ut) {
    validate_matrix(matrix);
    validate_offset(offset_ut);
}

const CalibrationValueRange* calibration_value_range(std::string_view key) {
    for (const CalibrationValueRange& range : kCalibrationValueRanges)
        if (range.key == key) return &range;
    return nullptr;
}

Calibration parse_calibration(std::string_view text, std::string_view source_name) {
    // A Matrix line with full precision is about 200 characters; no real line comes near 4 kB.
    const std::vector<IniEntry> entries = parse_ini(text, source_name, IniOptions{.inline_comments = false});
    Calibration cal;
    std::set<std::string_view> seen;  // canonical key names from kKeys
    for (const IniEntry& entry : entries) {
        try {
            apply_entry(cal, seen, entry);
        } catch (const ParseError& e) {
            throw ParseError(fmt::format("{}:{}: {}", source_name, entry.line, e.what()));
        }
    }

    std::vector<std::string_view> missing;
    for (const KeySpec& key : kKeys) {
        if (key.required && !seen.contains(key.name)) missing.push_back(key.name);
    }
    if (!missing.empty()) {
        throw ParseError(fmt::format("{}: missing required key{} {} in section [{}]", source_name,
                                     missing.size() > 1 ? "s" : "", fmt::join(missing, ", "), kSection));
    }
    try {
        check_location_keys(seen);
        check_accel_keys(seen);
        check_gyro_keys(seen);
        check_consistency(cal);
    } catch (const ParseError& e) {
        throw ParseError(fmt::format("{}: {}", source_name, e.what()));
    }
    return cal;
}

std::vector<CalibrationKey> calibration_detail_keys(const Calibration& cal) {
    const std::string text = format_calibration(cal);
    std::vector<CalibrationKey> keys;
    for (const IniEntry& entry : parse_ini(text, "formatted calibration", IniOptions{.inline_comments = false})) {
        const KeySpec* key = find_key(entry.key);
        if (key && key->name != "Method" && key->name != "Matrix" && key->name != "Offset" && key->name != "Gain" &&
            key->name != "Chip")
            keys.push_back({std::string(key->name), std::string(entry.value)});
    }
    return keys;
}

Calibration calibration_from_parts(std::span<const double> matrix, std::span<const double> offset_ut,
                                   std::string_view method, std::span<const CalibrationKey> keys) {
    if (matrix.size() != 9)
        throw ParseError(fmt::format("the matrix needs 9 numbers (row-major), got {}", matrix.size()));
    if (offset_ut.size() != 3) throw ParseError(fmt::format("the offset needs 3 numbers (uT), got {}", offset_ut.size()));
    Calibration cal;
    set_method(cal, method);
    cal.matrix = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(matrix.data());
    cal.offset_ut = Eigen::Vector3d(offset_ut[0], offset_ut[1], offset_ut[2]);
    validate_matrix(cal.matrix);
    validate_offset(cal.offset_ut);
    std::set<std::string_view> seen{"Method", "Matrix", "Offset"};
    for (const CalibrationKey& key : keys) {
        const KeySpec* spec = find_key(key.name);
        if (spec && (spec->name == "Gain" || spec->name == "Chip"))
            throw ParseError(fmt::format("{} is not the caller's to set: the daemon records the gain and the chip "
                                         "the readings were taken with", spec->name));
        apply_entry(cal, seen, IniEntry{kSection, key.name, key.value, 0});
    }
    check_location_keys(seen);
    check_accel_keys(seen);
    check_gyro_keys(seen);
    check_consistency(cal);
    return cal;
}

std::string format_calibration(const Calibration& cal, std::string_view writer) {
    const Quality& q = cal.quality;
    const std::array<double, 9> matrix{cal.matrix(0, 0), cal.matrix(0, 1), cal.matrix(0, 2),
                                       cal.matrix(1, 0), cal.matrix(1, 1), cal.matrix(1, 2),
                                       cal.matrix(2, 0), cal.matrix(2, 1), cal.matrix(2, 2)};
    const std::array<double, 3> offset{cal.offset_ut.x(), cal.offset_ut.y(), cal.offset_ut.z()};
    std::string out = fmt::format("# magcald calibration file, written by {}.\n", writer);
    out += kFileHeader;
    // "{}" prints the shortest text that reads back to the same double: exact round trip.
    out += fmt::format("\n[{}]\n", kSection);
    out += fmt::format("Method={}\n", method_name(cal.method));
    out += fmt::format("Matrix={}\n", format_numbers(matrix));
    out += fmt::format("Offset={}\n", format_numbers(offset));
    out += fmt::format("Gain={}\n", cal.gain_lsb_per_gauss);
    out += fmt::format("Chip={}\n", chip_name(cal.chip));
    if (!cal.date.empty()) out += fmt::format("Date={}\n", cal.date);
    out += fmt::format("FieldSpreadPercent={}\n", q.field_spread_percent);
    out += fmt::format("MeanFieldUT={}\n", q.mean_field_ut);
    out += fmt::format("AxisAnglesDeg={}\n", format_numbers(q.axis_angles_deg));
    out += fmt::format("VerticalFieldUT={}\n", q.vertical_field_ut);
    out += fmt::format("NoiseUT={}\n", q.noise_ut);
    out += fmt::format("Samples={}\n", q.sample_count);
    out += fmt::format("CoveragePercent={}\n", q.coverage_percent);
    out += fmt::format("RejectedSamples={}\n", q.rejected_count);
    out += fmt::format("ExpectedHeadingErrorDeg={}\n", q.expected_heading_error_deg);
    out += fmt::format("MountRotationDeg={}\n", format_numbers(q.mount_rotation_deg));
    if (cal.expected_field_ut) out += fmt::format("ExpectedFieldUT={}\n", *cal.expected_field_ut);
    if (cal.location) {
        out += fmt::format("Latitude={}\n", cal.location->latitude_deg);
        out += fmt::format("Longitude={}\n", cal.location->longitude_deg);
        out += fmt::format("AltitudeKm={}\n", cal.location->altitude_km);
    }
    if (cal.accel && cal.accel->model) {
        const Eigen::Matrix3d& m = cal.accel->matrix;
        const std::array<double, 9> accel_matrix{m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1),
                                                 m(1, 2), m(2, 0), m(2, 1), m(2, 2)};
        const std::array<double, 3> accel_offset{cal.accel->offset_g.x(), cal.accel->offset_g.y(),
                                                 cal.accel->offset_g.z()};
        out += fmt::format("AccelChip={}\n", accel_name(*cal.accel->model));
        out += fmt::format("AccelMatrix={}\n", format_numbers(accel_matrix));
        out += fmt::format("AccelOffsetG={}\n", format_numbers(accel_offset));
        out += fmt::format("AccelExpectedTiltErrorDeg={}\n", cal.accel->expected_tilt_error_deg);
    }
    if (cal.gyro_bias) {
        const Eigen::Vector3d& b = cal.gyro_bias->bias_dps;
        out += fmt::format("GyroChip={}\n", accel_name(cal.gyro_bias->model));
        out += fmt::format("GyroBias={}\n", format_numbers(std::array<double, 3>{b.x(), b.y(), b.z()}));
        out += fmt::format("GyroBiasTemperatureC={}\n", cal.gyro_bias->temperature_c);
    }
    return out;
}

}  // namespace magcald
