// UTC timestamps as text and the calendar arithmetic behind them.
#include "magcald/core/utc_time.hpp"

#include <gtest/gtest.h>

#include <array>
#include <stdexcept>

namespace magcald {
namespace {

TEST(UtcTime, TimestampsRoundTrip) {
    EXPECT_EQ(parse_utc_timestamp("2026-01-02T03:04:05Z"), std::optional<std::uint64_t>(1767323045000000u));
    EXPECT_EQ(format_utc_timestamp(1767323045123456u), "2026-01-02T03:04:05Z");
    EXPECT_EQ(format_utc_timestamp(0), "1970-01-01T00:00:00Z");
    // Every day of a leap year and the years around a century rule survive the round trip.
    for (std::uint64_t day = 0; day < 366 * 3; ++day) {
        const std::uint64_t usec = (1'704'067'200u + day * 86'400u + 86'399u) * 1'000'000u;  // from 2024-01-01
        EXPECT_EQ(parse_utc_timestamp(format_utc_timestamp(usec)), usec / 1'000'000u * 1'000'000u);
    }
    EXPECT_EQ(format_utc_timestamp(951'782'400'000'000u), "2000-02-29T00:00:00Z");
    EXPECT_EQ(format_utc_timestamp(4'107'542'400'000'000u), "2100-03-01T00:00:00Z") << "2100 is no leap year";
}

TEST(UtcTime, OnlyTheExactFormWithARealDateIsRead) {
    EXPECT_EQ(parse_utc_timestamp("2026-01-02 03:04:05"), std::nullopt);
    // Each separator in its place, each checked alone: one wrong is enough to refuse.
    for (const char* one_wrong : {"2026x01-02T03:04:05Z", "2026-01x02T03:04:05Z", "2026-01-02x03:04:05Z",
                                  "2026-01-02T03x04:05Z", "2026-01-02T03:04x05Z", "2026-01-02T03:04:05x"})
        EXPECT_EQ(parse_utc_timestamp(one_wrong), std::nullopt) << one_wrong;
    EXPECT_EQ(parse_utc_timestamp("2026-13-02T03:04:05Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-02-29T00:00:00Z"), std::nullopt) << "2026 is no leap year";
    EXPECT_NE(parse_utc_timestamp("2028-02-29T00:00:00Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-04-31T00:00:00Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-01-02T24:00:00Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-01-02T23:60:00Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("1969-12-31T23:59:59Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-01-02T03:04:05+"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-0a-02T03:04:05Z"), std::nullopt);
    // Each field must be digits on its own (a bad one beside good ones too).
    EXPECT_EQ(parse_utc_timestamp("2026-01-02T03:0x:05Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-01-02T03:04:x5Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-01-02Tx3:04:05Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("2026-01-x2T03:04:05Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("x026-01-02T03:04:05Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp("+026-01-02T03:04:05Z"), std::nullopt);
    EXPECT_EQ(parse_utc_timestamp(""), std::nullopt);
}

TEST(UtcTime, DaysFromCivilAndDaysInMonth) {
    EXPECT_EQ(days_from_civil(1970, 1, 1), 0);
    EXPECT_EQ(days_from_civil(2000, 3, 1), 11'017);
    EXPECT_EQ(days_from_civil(1969, 12, 31), -1);
    // The proleptic calendar before year 1 (its eras of 400 years count down too): 0000-03-01
    // is day -719468, year 0 a leap year, year -1 not.
    EXPECT_EQ(days_from_civil(0, 3, 1), -719'468);
    EXPECT_EQ(days_from_civil(0, 1, 1), -719'468 - 60);
    EXPECT_EQ(days_from_civil(-1, 1, 1), -719'468 - 60 - 365);
    EXPECT_EQ(days_from_civil(-400, 3, 1), -719'468 - 146'097);
    EXPECT_EQ(days_in_month(2024, 2), 29u);
    EXPECT_EQ(days_in_month(2100, 2), 28u);
    EXPECT_EQ(days_in_month(2000, 2), 29u);
    EXPECT_EQ(days_in_month(2026, 12), 31u);
    EXPECT_EQ(days_in_month(2026, 11), 30u);
    // Every month of a common year, and none past December.
    const std::array<unsigned, 12> common{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    for (unsigned month = 1; month <= 12; ++month) EXPECT_EQ(days_in_month(2026, month), common[month - 1]) << month;
    EXPECT_THROW(days_in_month(2026, 13), std::out_of_range);
}

}  // namespace
}  // namespace magcald
