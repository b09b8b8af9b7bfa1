// The place options of `magcald fit` and `calibrate`: --latitude --longitude [--altitude-km]
// [--model], and the field the World Magnetic Model expects there today, which the fits scale
// to and check the data against (FitOptions::expected_field_ut).
#pragma once

#include "magcald/core/wmm.hpp"

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace magcald::cli {

struct LocationArguments {
    std::optional<double> latitude_deg;
    std::optional<double> longitude_deg;
    double altitude_km = 0.0;
    std::string model;  // --model FILE; empty: the default lookup (io/wmm_file.hpp)

    // Given on the command line (CLI11 makes --latitude and --longitude need each other).
    std::optional<GeodeticPosition> position() const;
};

void add_location_options(CLI::App& command, LocationArguments& args);

struct ExpectedField {
    GeodeticPosition position;
    double total_ut = 0.0;
    double inclination_deg = 0.0;
    std::string model_name;  // "WMM-2025"
    std::string date;        // "YYYY-MM-DD", UTC
};

// The model's field at `position` today (UTC). Throws magcald::Error when the model file is
// missing or bad, or today is outside its validity; `how_to_name` tells how to name a file.
ExpectedField expected_field_today(const GeodeticPosition& position, const std::string& model_path,
                                   std::string_view how_to_name = "--model FILE");

// "49.55 uT at inclination 67.10 deg (WMM-2025 at latitude 52 deg, longitude 4 deg, altitude 0 km on 2026-03-02)".
std::string describe(const ExpectedField& field);

}  // namespace magcald::cli
