// What `magcald watch` writes from a set of properties: JSON that any parser takes (strings
// escaped, NaN as null, integers exact) and plain NAME=VALUE lines.
#include "magcald/core/bus_value.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace magcald {
namespace {

TEST(JsonString, EscapesQuotesBackslashesAndControlCharacters) {
    EXPECT_EQ(json_string(""), "\"\"");
    EXPECT_EQ(json_string("plain words"), "\"plain words\"");
    EXPECT_EQ(json_string("say \"hi\""), "\"say \\\"hi\\\"\"");
    EXPECT_EQ(json_string("C:\\path"), "\"C:\\\\path\"");
    EXPECT_EQ(json_string("a\nb\tc\rd\be\ff"), "\"a\\nb\\tc\\rd\\be\\ff\"");
    EXPECT_EQ(json_string(std::string("nul\0x", 5)), "\"nul\\u0000x\"");
    EXPECT_EQ(json_string("\x01\x1f"), "\"\\u0001\\u001f\"");
    EXPECT_EQ(json_string("/ stays"), "\"/ stays\"") << "'/' needs no escape";
}

TEST(JsonString, KeepsWellFormedUtf8AndShowsBadBytesVisibly) {
    EXPECT_EQ(json_string("45° ±2 µT"), "\"45° ±2 µT\"");
    // 0xff is no UTF-8: shown as the text \xff, whose backslash is then escaped for JSON.
    EXPECT_EQ(json_string("bad\xff"), "\"bad\\\\xff\"");
}

TEST(JsonString, NoByteLeavesARawControlCharacterOrAnUnescapedQuote) {
    for (int byte = 0; byte < 256; ++byte) {
        const std::string out = json_string(std::string(1, static_cast<char>(byte)));
        ASSERT_GE(out.size(), 3u);
        ASSERT_EQ(out.front(), '"');
        ASSERT_EQ(out.back(), '"');
        const std::string inside = out.substr(1, out.size() - 2);
        for (std::size_t i = 0; i < inside.size(); ++i) {
            const auto c = static_cast<unsigned char>(inside[i]);
            EXPECT_GE(c, 0x20u) << "byte " << byte;
            if (c == '\\') {
                ASSERT_LT(i + 1, inside.size()) << "byte " << byte << ": a lone backslash at the end";
                ++i;  // the escaped character
                EXPECT_NE(std::string("\"\\/bfnrtu").find(inside[i]), std::string::npos) << "byte " << byte;
            } else {
                EXPECT_NE(c, '"') << "byte " << byte;
            }
        }
    }
}

TEST(JsonNumber, IsTheShortestRoundTripAndNullForNaN) {
    EXPECT_EQ(json_number(12.0), "12");
    EXPECT_EQ(json_number(0.1), "0.1");
    EXPECT_EQ(json_number(-123.456), "-123.456");
    EXPECT_EQ(json_number(1e-5), "1e-05");
    EXPECT_EQ(json_number(std::nan("")), "null");
    EXPECT_EQ(json_number(std::numeric_limits<double>::infinity()), "null");
    EXPECT_EQ(json_number(-std::numeric_limits<double>::infinity()), "null");
    const double heading = 123.45678901234567;
    EXPECT_EQ(std::stod(json_number(heading)), heading) << "no digits lost";
}

TEST(JsonValue, GivesEachTypeItsJsonForm) {
    EXPECT_EQ(json_value(BusValue{true}), "true");
    EXPECT_EQ(json_value(BusValue{false}), "false");
    EXPECT_EQ(json_value(BusValue{std::int64_t{-4096}}), "-4096");
    EXPECT_EQ(json_value(BusValue{std::uint64_t{1798097724815443}}), "1798097724815443");
    EXPECT_EQ(json_value(BusValue{std::string("running")}), "\"running\"");
    EXPECT_EQ(json_value(BusValue{std::vector<double>{1.5, std::nan(""), -2}}), "[1.5,null,-2]");
}

TEST(JsonObject, StartsWithTheTimeAndKeepsTheOrder) {
    const BusProperties properties{{"Heading", 12.5}, {"State", std::string("disturbed")}, {"Calibrated", true}};
    EXPECT_EQ(json_object("2026-12-24T07:35:24.831Z", properties),
              "{\"time\":\"2026-12-24T07:35:24.831Z\",\"Heading\":12.5,\"State\":\"disturbed\",\"Calibrated\":true}");
    EXPECT_EQ(json_object("t", {}), "{\"time\":\"t\"}");
}

TEST(PlainValue, RoundsToFourDecimalsAndDropsTrailingZeros) {
    EXPECT_EQ(plain_value(BusValue{123.45678}), "123.4568");
    EXPECT_EQ(plain_value(BusValue{10.0}), "10");
    EXPECT_EQ(plain_value(BusValue{0.5}), "0.5");
    EXPECT_EQ(plain_value(BusValue{-0.00001}), "0") << "no -0";
    EXPECT_EQ(plain_value(BusValue{-0.0001}), "-0.0001");
    EXPECT_EQ(plain_value(BusValue{std::nan("")}), "nan");
    EXPECT_EQ(plain_value(BusValue{std::string("two words")}), "\"two words\"");
    EXPECT_EQ(plain_value(BusValue{std::string("")}), "\"\"");
    EXPECT_EQ(plain_value(BusValue{std::vector<double>{305, -36, -546}}), "(305,-36,-546)");
    EXPECT_EQ(plain_value(BusValue{std::uint64_t{30}}), "30");
}

TEST(PlainLine, IsTheTimeThenNameValuePairs) {
    const BusProperties properties{{"Heading", 357.995}, {"StateDetail", std::string("a\nb")}};
    EXPECT_EQ(plain_line("T", properties), "T Heading=357.995 StateDetail=\"a\\nb\"") << "one line, whatever the text";
}

TEST(BusLookups, FindNumbersOfAnyTypeAndTextByName) {
    const BusProperties properties{{"Heading", 1.5}, {"Address", std::uint64_t{30}}, {"State", std::string("running")},
                                   {"Location", std::vector<double>{52, 13, 0}}};
    EXPECT_EQ(bus_number(properties, "Heading"), 1.5);
    EXPECT_EQ(bus_number(properties, "Address"), 30.0);
    EXPECT_EQ(bus_number(properties, "State"), std::nullopt);
    EXPECT_EQ(bus_number(properties, "Missing"), std::nullopt);
    EXPECT_EQ(bus_text(properties, "State"), "running");
    EXPECT_EQ(bus_text(properties, "Heading"), std::nullopt);
    EXPECT_EQ(bus_numbers(properties, "Location"), (std::vector<double>{52, 13, 0}));
}

TEST(FormatUtcMillis, KeepsTheMilliseconds) {
    EXPECT_EQ(format_utc_millis(1798097724815443), "2026-12-24T07:35:24.815Z");
    EXPECT_EQ(format_utc_millis(0), "1970-01-01T00:00:00.000Z");
    EXPECT_EQ(format_utc_millis(1798097725815443), "2026-12-24T07:35:25.815Z") << "an odd second: 1815 ms past an even one";
}

}  // namespace
}  // namespace magcald
