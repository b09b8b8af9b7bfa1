#include "magcald/service/compass.hpp"

#include "magcald/core/heading.hpp"
#include "magcald/core/samples.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <ctime>

namespace magcald::service {

CompassSample compute_sample(const std::array<std::int16_t, 3>& raw, bool saturated,
                             const CompassSettings& settings, std::uint64_t timestamp_usec) {
    CompassSample sample;
    sample.raw = raw;
    sample.timestamp_usec = timestamp_usec;
    const bool any_saturated =
        saturated || std::any_of(raw.begin(), raw.end(), [](std::int16_t c) { return c == kSaturatedCount; });
    if (any_saturated) return sample;

    const Eigen::Vector3d counts(raw[0], raw[1], raw[2]);
    const Eigen::Vector3d raw_ut = counts_to_microtesla(counts, settings.gain_lsb_per_gauss);
    const Eigen::Vector3d body = settings.mount * apply_calibration(settings.calibration, raw_ut);
    sample.valid = true;
    sample.field_ut = body;
    sample.field_strength_ut = body.norm();
    if (auto heading = heading_degrees(body.x(), body.y())) {
        sample.heading_deg = *heading;
        sample.true_heading_deg = true_heading_degrees(*heading, settings.declination_deg);
    }
    return sample;
}

bool may_write(uid_t euid, gid_t egid, std::span<const gid_t> supplementary_gids,
               std::optional<gid_t> privileged_gid) {
    if (euid == 0) return true;
    if (!privileged_gid) return false;
    if (egid == *privileged_gid) return true;
    return std::find(supplementary_gids.begin(), supplementary_gids.end(), *privileged_gid) !=
           supplementary_gids.end();
}

bool is_valid_method_name(std::string_view method) {
    if (method.empty() || method.size() > 32) return false;
    return std::all_of(method.begin(), method.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
    });
}

std::optional<std::uint64_t> parse_utc_timestamp(std::string_view text) {
    if (text.size() != 20) return std::nullopt;
    const std::string owned(text);
    std::tm tm{};
    char zulu = 0;
    int consumed = 0;
    if (std::sscanf(owned.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%c%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                    &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &zulu, &consumed) != 7 ||
        zulu != 'Z' || consumed != 20)
        return std::nullopt;
    if (tm.tm_year < 1970 || tm.tm_mon < 1 || tm.tm_mon > 12 || tm.tm_mday < 1 || tm.tm_mday > 31 ||
        tm.tm_hour > 23 || tm.tm_min > 59 || tm.tm_sec > 60)
        return std::nullopt;
    tm.tm_year -= 1900;
    tm.tm_mon -= 1;
    const std::time_t seconds = ::timegm(&tm);
    if (seconds < 0) return std::nullopt;
    return static_cast<std::uint64_t>(seconds) * 1'000'000u;
}

std::string format_utc_timestamp(std::uint64_t usec) {
    const std::time_t seconds = static_cast<std::time_t>(usec / 1'000'000u);
    std::tm tm{};
    ::gmtime_r(&seconds, &tm);
    return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                       tm.tm_hour, tm.tm_min, tm.tm_sec);
}

}  // namespace magcald::service
