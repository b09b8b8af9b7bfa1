// UTC timestamps as text, "2026-12-13T16:00:00Z" (ISO 8601, whole seconds): the Date of a
// calibration and the times shown to users. Pure calendar arithmetic, no time zone state.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace magcald {

// Microseconds since the Unix epoch -> "YYYY-MM-DDTHH:MM:SSZ" (sub-second part dropped).
std::string format_utc_timestamp(std::uint64_t usec_since_epoch);

// The inverse; nullopt unless the text is exactly that form with a real date and time
// (1970 or later, months 1-12, days within the month, leap seconds refused).
std::optional<std::uint64_t> parse_utc_timestamp(std::string_view text);

// The UTC calendar date of a time (microseconds since the Unix epoch).
struct UtcDate {
    int year = 1970;
    unsigned month = 1;  // 1-12
    unsigned day = 1;    // 1-31
    bool operator==(const UtcDate&) const = default;
};
UtcDate utc_date(std::uint64_t usec_since_epoch);
// "YYYY-MM-DD".
std::string format_utc_date(const UtcDate& date);
// The first microsecond of the UTC day after the one `usec_since_epoch` is in.
std::uint64_t next_utc_midnight_usec(std::uint64_t usec_since_epoch);

// Days since 1970-01-01 of a proleptic Gregorian date (month 1-12, day 1-31, not checked).
std::int64_t days_from_civil(int year, unsigned month, unsigned day);
// Days in a month of a year (leap years counted).
unsigned days_in_month(int year, unsigned month);

}  // namespace magcald
