// What the org.magcald.Magnetometer1 methods take from a caller, read and validated in one
// place: the method handlers use it, and so does the D-Bus fuzz target (tests/fuzz/), which
// feeds it messages no well-behaved client would send.
#pragma once

#include "magcald/core/calibration_file.hpp"

#include <systemd/sd-bus.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace magcald::service {

// ReadRaw bounds: at most this many samples, and at most this long at the current rate.
inline constexpr std::uint32_t kMaxReadRawCount = 1000;
inline constexpr double kMaxReadRawSeconds = 60.0;
// SetCalibration's details: more keys than the calibration file has are refused unread.
inline constexpr std::size_t kMaxCalibrationKeys = 32;

// SetCalibration(ad matrix, ad offset, s method, a{sv} details), as read from the message.
// The details' values are the text the calibration file would hold, so the file's parser
// validates them (one set of rules for both).
struct SetCalibrationArguments {
    std::vector<double> matrix;
    std::vector<double> offset_ut;
    std::string method;
    std::vector<CalibrationKey> keys;
};

// Reads SetCalibration's arguments from `m` (signature checked by sd-bus already). Returns a
// negative errno for a malformed message, or the InvalidArgs set in `error` for a detail of a
// type the file cannot hold or too many details; >= 0 when `out` is filled. Validating the
// values is calibration_from_parts' work.
int read_set_calibration_arguments(sd_bus_message* m, SetCalibrationArguments& out, sd_bus_error* error);

// Why ReadRaw(count) at `rate_hz` samples a second is refused, in words; nullopt when it is
// taken: 1..kMaxReadRawCount samples that come within kMaxReadRawSeconds.
std::optional<std::string> read_raw_count_refusal(std::uint32_t count, double rate_hz);

// How long a taken ReadRaw(count) may wait for its samples: twice the expected time plus two
// seconds (room for a retry after a transient fault).
std::uint64_t read_raw_timeout_usec(std::uint32_t count, double rate_hz);

}  // namespace magcald::service
