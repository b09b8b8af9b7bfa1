// The pure step from one raw reading to what the daemon publishes: counts -> uT ->
// calibration -> mount rotation (sensor to body, applied after the calibration) -> heading.
// Also the small pure policies the D-Bus object needs (who may write, method names, times).
#pragma once

#include "magcald/core/calibration.hpp"

#include <Eigen/Core>
#include <sys/types.h>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace magcald::service {

struct CompassSettings {
    Calibration calibration;                                // identity when uncalibrated
    Eigen::Matrix3d mount = Eigen::Matrix3d::Identity();    // sensor -> body
    double gain_lsb_per_gauss = kDefaultGainLsbPerGauss;    // gain the counts were taken at
    double declination_deg = 0.0;
};

struct CompassSample {
    std::array<std::int16_t, 3> raw{};   // counts X Y Z as read (may hold -4096)
    bool valid = false;                  // false before the first sample and when saturated
    Eigen::Vector3d field_ut = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    double field_strength_ut = std::numeric_limits<double>::quiet_NaN();
    double heading_deg = std::numeric_limits<double>::quiet_NaN();
    double true_heading_deg = std::numeric_limits<double>::quiet_NaN();
    std::uint64_t timestamp_usec = 0;    // CLOCK_REALTIME of the reading
};

// A saturated reading (any axis -4096) gives valid=false and NaN values, raw kept.
CompassSample compute_sample(const std::array<std::int16_t, 3>& raw, bool saturated,
                             const CompassSettings& settings, std::uint64_t timestamp_usec);

// Whether a caller may use the writing methods: root, or a member of the group
// (primary or supplementary). No group (it does not exist here) means root only.
bool may_write(uid_t euid, gid_t egid, std::span<const gid_t> supplementary_gids,
               std::optional<gid_t> privileged_gid);

// Calibration method names accepted over D-Bus: 1..32 of [a-z0-9-], so the name can never
// smuggle a newline (a key) into the calibration file.
bool is_valid_method_name(std::string_view method);

// "2026-12-13T16:00:00Z" <-> microseconds since the epoch; nullopt when not that form.
std::optional<std::uint64_t> parse_utc_timestamp(std::string_view text);
std::string format_utc_timestamp(std::uint64_t usec);

}  // namespace magcald::service
