#include "magcald/core/utc_time.hpp"

#include <fmt/format.h>

#include <array>
#include <charconv>

namespace magcald {
namespace {

constexpr std::int64_t kSecondsPerDay = 86'400;

struct CivilDate {
    int year;
    unsigned month;
    unsigned day;
};

// Howard Hinnant's civil_from_days: days since 1970-01-01 -> proleptic Gregorian date.
CivilDate civil_from_days(std::int64_t days) {
    days += 719'468;
    const std::int64_t era = (days >= 0 ? days : days - 146'096) / 146'097;
    const auto day_of_era = static_cast<unsigned>(days - era * 146'097);
    const unsigned year_of_era = (day_of_era - day_of_era / 1460 + day_of_era / 36'524 - day_of_era / 146'096) / 365;
    const unsigned day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    const unsigned month_index = (5 * day_of_year + 2) / 153;
    const unsigned day = day_of_year - (153 * month_index + 2) / 5 + 1;
    const unsigned month = month_index < 10 ? month_index + 3 : month_index - 9;
    const auto year = static_cast<int>(year_of_era + era * 400 + (month <= 2 ? 1 : 0));
    return {year, month, day};
}

bool is_leap(int year) { return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0; }

// A fixed-width run of digits at `pos`; nullopt if any is not a digit.
std::optional<unsigned> digits(std::string_view text, std::size_t pos, std::size_t count) {
    unsigned value = 0;
    const char* first = text.data() + pos;
    const auto [end, ec] = std::from_chars(first, first + count, value);
    if (ec != std::errc{} || end != first + count) return std::nullopt;
    return value;
}

}  // namespace

std::int64_t days_from_civil(int year, unsigned month, unsigned day) {
    year -= month <= 2 ? 1 : 0;
    const std::int64_t era = (year >= 0 ? year : year - 399) / 400;
    const auto year_of_era = static_cast<unsigned>(year - era * 400);
    const unsigned day_of_year = (153 * (month > 2 ? month - 3 : month + 9) + 2) / 5 + day - 1;
    const unsigned day_of_era = year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;
    return era * 146'097 + static_cast<std::int64_t>(day_of_era) - 719'468;
}

unsigned days_in_month(int year, unsigned month) {
    static constexpr std::array<unsigned, 12> kDays{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    if (month == 2 && is_leap(year)) return 29;
    return kDays.at(month - 1);
}

std::string format_utc_timestamp(std::uint64_t usec_since_epoch) {
    const auto seconds = static_cast<std::int64_t>(usec_since_epoch / 1'000'000u);
    const CivilDate date = civil_from_days(seconds / kSecondsPerDay);
    const std::int64_t in_day = seconds % kSecondsPerDay;
    return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z", date.year, date.month, date.day, in_day / 3600,
                       in_day / 60 % 60, in_day % 60);
}

UtcDate utc_date(std::uint64_t usec_since_epoch) {
    const auto seconds = static_cast<std::int64_t>(usec_since_epoch / 1'000'000u);
    const CivilDate date = civil_from_days(seconds / kSecondsPerDay);
    return {date.year, date.month, date.day};
}

std::string format_utc_date(const UtcDate& date) {
    return fmt::format("{:04}-{:02}-{:02}", date.year, date.month, date.day);
}

std::uint64_t next_utc_midnight_usec(std::uint64_t usec_since_epoch) {
    constexpr std::uint64_t kUsecPerDay = static_cast<std::uint64_t>(kSecondsPerDay) * 1'000'000u;
    return (usec_since_epoch / kUsecPerDay + 1) * kUsecPerDay;
}

std::optional<std::uint64_t> parse_utc_timestamp(std::string_view text) {
    // YYYY-MM-DDTHH:MM:SSZ
    if (text.size() != 20 || text[4] != '-' || text[7] != '-' || text[10] != 'T' || text[13] != ':' ||
        text[16] != ':' || text[19] != 'Z')
        return std::nullopt;
    const auto year = digits(text, 0, 4), month = digits(text, 5, 2), day = digits(text, 8, 2);
    const auto hour = digits(text, 11, 2), minute = digits(text, 14, 2), second = digits(text, 17, 2);
    if (!year || !month || !day || !hour || !minute || !second) return std::nullopt;
    if (*year < 1970 || *month < 1 || *month > 12 || *day < 1) return std::nullopt;
    if (*day > days_in_month(static_cast<int>(*year), *month) || *hour > 23 || *minute > 59 || *second > 59)
        return std::nullopt;
    const std::int64_t days = days_from_civil(static_cast<int>(*year), *month, *day);
    const auto seconds = static_cast<std::uint64_t>(days * kSecondsPerDay + *hour * 3600 + *minute * 60 + *second);
    return seconds * 1'000'000u;
}

}  // namespace magcald
