// The calibration file: documented INI-style text (pure text in, values out).
//   [Calibration]
//   Method=six-face
//   Matrix=m11 m12 m13 m21 m22 m23 m31 m32 m33     (row-major; corrected = M (raw_uT - Offset))
//   Offset=ox oy oz                                 (uT, raw space)
//   Gain=1090                                        (LSB per gauss the raw counts were taken at)
//   Chip=HMC5883L
//   Date=2026-12-13T16:00:00Z
//   FieldSpreadPercent=... MeanFieldUT=... AxisAnglesDeg=... VerticalFieldUT=... NoiseUT=... Samples=...
#pragma once

#include "magcald/core/calibration.hpp"

#include <string>
#include <string_view>

namespace magcald {

// Throws ParseError naming the source, the key and the line that is wrong: unknown or
// duplicate keys, missing required keys, non-finite numbers, wrong counts, a singular or
// implausible matrix, an implausible offset or gain.
Calibration parse_calibration(std::string_view text, std::string_view source_name);

std::string format_calibration(const Calibration& cal);

// Validation shared by the file parser and the D-Bus SetCalibration method: throws
// ParseError saying what is wrong with the matrix/offset (finite, invertible, plausible).
void validate_calibration_values(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset_ut);

}  // namespace magcald
