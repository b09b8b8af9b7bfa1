// Raw calibration samples: what the six-face procedure records.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string_view>
#include <vector>

namespace magcald {

// The body axis pointing up while a sample was taken (body frame: x forward, y left, z up).
enum class Face { PlusX, MinusX, PlusY, MinusY, PlusZ, MinusZ };

inline constexpr std::array<Face, 6> kAllFaces{Face::PlusX, Face::MinusX, Face::PlusY,
                                               Face::MinusY, Face::PlusZ, Face::MinusZ};

// "+x" ... "-z", the spelling used in CSV files and prompts.
std::string_view face_name(Face face);
// Parses "+x" ... "-z" (also "x" for "+x"); nullopt for anything else.
std::optional<Face> parse_face(std::string_view text);
// Index 0..2 of the body axis the face names, and its sign (+1 / -1).
int face_axis(Face face);
int face_sign(Face face);

// The HMC5883L reports -4096 on an axis whose ADC over- or under-flowed.
inline constexpr int kSaturatedCount = -4096;

// Whether a count is the chip's saturation mark, told by the gain the counts were taken at:
// at the QMC5883L's gains (3000 and 12000 LSB/G, beyond every HMC5883L gain) an axis rails
// at -32768 / +32767 and -4096 is an ordinary count; at the HMC5883L's, -4096 marks an overflow.
inline bool is_saturated_count(double count, double gain_lsb_per_gauss) {
    if (gain_lsb_per_gauss >= 3000) return count <= -32768 || count >= 32767;
    return count == kSaturatedCount;
}
inline bool any_saturated(const Eigen::Vector3d& counts, double gain_lsb_per_gauss) {
    return is_saturated_count(counts.x(), gain_lsb_per_gauss) || is_saturated_count(counts.y(), gain_lsb_per_gauss) ||
           is_saturated_count(counts.z(), gain_lsb_per_gauss);
}

struct Sample {
    Eigen::Vector3d raw;             // raw counts, X Y Z (sensor order, not chip register order)
    std::optional<Face> face;        // which face was up; empty for free-rotation data
    std::optional<double> turn_deg;  // degrees from the face's first position; empty = whole turn
    // The accelerometer's reading taken with it (raw g: counts over the chip's nominal LSB per
    // g), when there is one: a face's readings are the accelerometer's six-position data too.
    std::optional<Eigen::Vector3d> accel_g = std::nullopt;
    // The still pose (1, 2, ...) the reading was taken in, for the `gravity` method: the body held
    // still with some side up, no face named, so the accelerometer's reading is the vertical.
    // A pose's readings are averaged into one; it has no face (a face's rows are the brick's).
    std::optional<int> pose = std::nullopt;
    // A recording's (read --record): seconds since it began, and the gyroscope's reading taken with
    // the accelerometer's (raw deg/s, the accelerometer chip's frame: they share one die), for a
    // replay through the attitude filter (`magcald apply`).
    std::optional<double> time_s = std::nullopt;
    std::optional<Eigen::Vector3d> gyro_dps = std::nullopt;
};

using Samples = std::vector<Sample>;

}  // namespace magcald
