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

struct Sample {
    Eigen::Vector3d raw;             // raw counts, X Y Z (sensor order, not chip register order)
    std::optional<Face> face;        // which face was up; empty for free-rotation data
    std::optional<double> turn_deg;  // degrees from the face's first position; empty = whole turn
};

using Samples = std::vector<Sample>;

}  // namespace magcald
