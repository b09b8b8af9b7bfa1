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
#pragma once

#include "magcald/core/calibration.hpp"

#include <span>
#include <string>
#include <string_view>

namespace magcald {

// Method, Matrix, Offset and Gain are required; the others are optional (defaults of Calibration).
// Keys and the section name are case-insensitive; '#' and ';' start comment lines.
//
// Throws ParseError "SOURCE:LINE: Key: what" for the first bad line: an unknown or duplicate
// key, a key outside [Calibration], a line that is not Key=Value, a non-finite or non-numeric
// number, a wrong count, a singular or implausible matrix, an implausible offset, a gain that
// is not positive, an unknown method, a negative noise/spread, a non-whole sample count, a Date
// that is not a UTC time "YYYY-MM-DDTHH:MM:SSZ"; and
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

// Validation shared by the file parser and the D-Bus SetCalibration method: throws
// ParseError saying what is wrong with the matrix/offset. The matrix must be finite, every
// entry within +-10, smallest singular value >= 0.05, condition number <= 20 and determinant
// positive (a reflection mirrors the heading); the offset finite with |offset| <= 800 uT (the
// chip's +-8 gauss range). A whole calibration is also refused when its Method is identity and
// its matrix or offset are not, and when its Gain is outside 10..100000 LSB/gauss.
void validate_calibration_values(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset_ut);

}  // namespace magcald
