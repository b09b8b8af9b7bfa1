// `magcald calibrate`: the guided procedure (free rotation, six faces) in the terminal (see calibrate_*.hpp for
// its parts: the procedure, the terminal, the sample sources, the verdict, the plot).
#pragma once

#include "magcald/cli/location_options.hpp"
#include "magcald/core/fit.hpp"

#include <optional>
#include <string>

namespace magcald::cli {

// Exit codes besides 0 (saved) and 1 (an error, printed as "magcald: ...").
inline constexpr int kExitQuit = 2;          // q, or no at the save question: nothing written
inline constexpr int kExitNotGoodEnough = 3; // --yes and the verdict was "redo": nothing written
inline constexpr int kExitInterrupted = 130; // Ctrl-C / SIGINT / SIGTERM: nothing written

struct CalibrateOptions {
    // The fit; empty: auto (hybrid's steps, the faces may be skipped, the best fit the readings support).
    std::optional<CalibrationMethod> method = CalibrationMethod::Hybrid;  // most accurate (docs/calibration.md)
    std::optional<std::string> device;   // --device; default: the daemon config's Device=
    int address = 0;                     // --address; 0: the config's Address=, else the chip's own
    std::string chip = "auto";           // --chip
    bool chip_given = false;             // --chip on the command line (else the config's Chip=)
    int samples = 100;
    std::optional<std::string> record_path;
    std::optional<std::string> plot_path;
    std::string output_path;             // default: the daemon's calibration path
    std::string bus = "system";
    bool yes = false;                    // answer every prompt; needs --device sim
    double noise_counts = 2.0;
    // --latitude/--longitude: the expected field the fit scales to and checks against; when
    // not given, the daemon config's [Location] (if it has one).
    LocationArguments location;
    std::string config_path;             // --config; empty: the daemon's default, may be missing
};

// Runs the whole procedure; returns the exit code.
int run_calibrate(const CalibrateOptions& options);

}  // namespace magcald::cli
