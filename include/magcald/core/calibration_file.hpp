// The calibration file: documented INI-style text (pure text in, values out).
//   [Calibration]
//   Method=six-face
//   Matrix=m11 m12 m13 m21 m22 m23 m31 m32 m33     (row-major; corrected = M (raw_uT - Offset))
//   Offset=ox oy oz                                 (uT, raw space)
//   Gain=1090                                        (LSB per gauss the raw counts were taken at)
//   Chip=HMC5883L
//   Date=2026-12-13T16:00:00Z
//   FieldSpreadPercent=... MeanFieldUT=... AxisAnglesDeg=... VerticalFieldUT=... NoiseUT=... Samples=...
//   AccelChip=MPU6050 AccelMatrix=... AccelOffsetG=... AccelExpectedTiltErrorDeg=...  (together, optional)
//   GyroChip=MPU6050 GyroBias=x y z GyroBiasTemperatureC=T   (together, optional: deg/s in the chip's
//                                                              raw axes, as measured; degrees C)
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/wmm.hpp"

#include <array>
#include <span>
#include <string>
#include <string_view>

namespace magcald {

// Method, Matrix, Offset and Gain are required; the others are optional (defaults of Calibration).
// Keys and the section name are case-insensitive; '#' and ';' start comment lines.
//
// Throws ParseError "SOURCE:LINE: Key: what" for the first bad line: an unknown or duplicate
// key, a key outside [Calibration], a line that is not Key=Value, a non-finite or non-numeric
// number, a wrong count, a singular or implausible matrix, an implausible offset, a number
// outside its key's range (kCalibrationValueRanges, below), an unknown method, a non-whole
// sample count, a Date that is not a UTC time "YYYY-MM-DDTHH:MM:SSZ"; and
// "SOURCE: missing required key(s) ..." after the last line.
// The text is read by parse_ini (core/ini.hpp): lines over 4096 bytes, NUL bytes and texts
// over 1 MiB are refused with the line's number; no inline comments (a value is all numbers).
Calibration parse_calibration(std::string_view text, std::string_view source_name);

// The documented file (a header comment explaining every key and the formula, then the
// section). Numbers are written in the shortest form that reads back to the same double,
// so parse_calibration(format_calibration(c)) == c exactly. `writer` names what wrote it in the
// header's first line (`magcald fit`, `magcald calibrate --method six-face`, the daemon).
std::string format_calibration(const Calibration& cal, std::string_view writer = "`magcald fit`");

// A calibration from its parts, with the file's rules (SetCalibration): a 9-number row-major
// matrix, a 3-number offset, a method name, and optional further keys of the file by name
// and text value (the quality figures, Date, ...). Gain and Chip are refused: whoever takes
// the readings records those. Throws ParseError saying what is wrong; never partly applies.
struct CalibrationKey {
    std::string name;
    std::string value;
};
Calibration calibration_from_parts(std::span<const double> matrix, std::span<const double> offset_ut,
                                   std::string_view method, std::span<const CalibrationKey> keys);
// The further keys of a calibration as its file would hold them (everything but Method,
// Matrix, Offset, Gain and Chip): what calibration_from_parts takes back.
std::vector<CalibrationKey> calibration_detail_keys(const Calibration& cal);

// The plausible range of every numeric key of the calibration file, in one place: the file
// parser and SetCalibration's details (which go through the same keys) check each value
// against it, and refuse one outside with "KEY: VALUE is outside LOW to HIGH UNIT: not a
// plausible WHAT". A value far outside is a typo, a unit mix-up or a hostile caller (a
// MeanFieldUT of 1e-300 made the disturbance 5e303 and the state disturbed forever). For
// keys of several numbers (AxisAnglesDeg, MountRotationDeg, GyroBias) the range is each number's.
// Matrix, Offset and the accelerometer's matrix and offset have checks of their own
// (validate_calibration_values).
struct CalibrationValueRange {
    std::string_view key;
    double low;
    double high;
    std::string_view unit;
    std::string_view what;          // "a plausible ..." in the refusal
    bool zero_means_unknown;        // 0 is taken too: the figure was not measured
    bool whole;                     // a count: whole numbers only
};
inline constexpr std::array<CalibrationValueRange, 18> kCalibrationValueRanges{{
    // The chips' gains span 230 (HMC5883L at 8.1 G) to 12000 LSB/G (QMC5883L at 2 G).
    {"Gain", 10.0, 100000.0, "LSB per gauss", "gain (HMC5883L: 1370 1090 820 660 440 390 330 230)", false, false},
    {"FieldSpreadPercent", 0.0, 100.0, "%", "spread of the field strength", false, false},
    // The Earth's field is 22 to 67 uT; the chips measure at most 800 uT.
    {"MeanFieldUT", 1.0, 1000.0, "uT", "mean field strength", true, false},
    {"AxisAnglesDeg", 0.0, 180.0, "degrees", "angle between two axes", false, false},
    {"VerticalFieldUT", -1000.0, 1000.0, "uT", "vertical field", false, false},
    {"NoiseUT", 0.0, 100.0, "uT", "noise (the chips resolve 0.1 to 1 uT)", false, false},
    {"Samples", 0.0, 2147483647.0, "samples", "sample count", false, true},
    {"CoveragePercent", 0.0, 100.0, "%", "coverage", false, false},
    {"RejectedSamples", 0.0, 2147483647.0, "samples", "count of rejected samples", false, true},
    {"ExpectedHeadingErrorDeg", 0.0, 180.0, "degrees", "heading error", false, false},
    // A rotation vector's length is its angle, 0 to 180 degrees.
    {"MountRotationDeg", -180.0, 180.0, "degrees", "rotation vector component", false, false},
    {"ExpectedFieldUT", 1.0, 1000.0, "uT", "field strength", false, false},
    {"Latitude", kWmmMinLatitudeDeg, kWmmMaxLatitudeDeg, "degrees", "latitude (the WMM's range)", false, false},
    {"Longitude", kWmmMinLongitudeDeg, kWmmMaxLongitudeDeg, "degrees", "longitude (the WMM's range)", false, false},
    {"AltitudeKm", kWmmMinAltitudeKm, kWmmMaxAltitudeKm, "km", "altitude (the WMM's range)", false, false},
    {"AccelExpectedTiltErrorDeg", 0.0, 90.0, "degrees", "tilt error", false, false},
    // The MPU6050's zero-rate output is within +-20 deg/s and +-20 more over -40..85 C, the
    // MPU6500's +-5 and +-30 more (fusion.md section 1): beyond 50 is a unit mix-up or a board
    // that turned while it was measured.
    {"GyroBias", -50.0, 50.0, "deg/s", "gyroscope bias (an MPU6050's is within +-20 deg/s, +-20 more over its "
                                       "temperature range)", false, false},
    // The range the MPU6050 family's figures are given over (fusion.md section 1).
    {"GyroBiasTemperatureC", -40.0, 85.0, "C", "chip temperature (the MPU6050 works at -40 to 85 C)", false, false},
}};

// The range of a numeric key by its canonical name; nullptr for a key without one.
const CalibrationValueRange* calibration_value_range(std::string_view key);

// Validation shared by the file parser and the D-Bus SetCalibration method: throws
// ParseError saying what is wrong with the matrix/offset. The matrix must be finite, every
// entry within +-10, smallest singular value >= 0.05, condition number <= 20 and determinant
// positive (a reflection mirrors the heading); the offset finite with |offset| <= 800 uT (the
// chip's +-8 gauss range). A whole calibration is also refused when its Method is identity and
// its matrix or offset are not, and when its Gain is outside 10..100000 LSB/gauss.
void validate_calibration_values(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset_ut);

}  // namespace magcald
