// A D-Bus property's value as a client reads it (any signature the daemon's properties have),
// and the two ways `magcald watch` writes a set of them: a plain line (NAME=VALUE) and a JSON
// object (for jq). Pure: no bus here, the reading is src/cli/daemon_properties.cpp's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace magcald {

// b; n q i u x (signed, widened); t (unsigned); d; s o g; a struct of numbers, each widened to
// double ((ddd), (nnn), (dddd): exact for every integer up to 2^53).
using BusValue = std::variant<bool, std::int64_t, std::uint64_t, double, std::string, std::vector<double>>;

struct NamedBusValue {
    std::string name;
    BusValue value;
};
// In the order the bus gave them (GetAll's, a PropertiesChanged's).
using BusProperties = std::vector<NamedBusValue>;

// The value named `name`, or nullptr.
const BusValue* find_bus_value(const BusProperties& properties, std::string_view name);
// A number (any numeric type) by name; nullopt when absent or not a number. NaN stays NaN.
std::optional<double> bus_number(const BusProperties& properties, std::string_view name);
// A string by name; nullopt when absent or not a string.
std::optional<std::string> bus_text(const BusProperties& properties, std::string_view name);
// A struct of numbers by name; nullopt when absent or not one.
std::optional<std::vector<double>> bus_numbers(const BusProperties& properties, std::string_view name);

// A JSON string literal: quoted, with '"', '\\' and every control character escaped (\n, \t,
// ..., else \u00XX), so one value never spans lines. Bytes that are not well-formed UTF-8
// are shown as the text \xNN first (valid_utf8_text): the result is always valid JSON.
std::string json_string(std::string_view text);
// A JSON number: the shortest text that reads back as the same double; null for NaN and the
// infinities (JSON has neither: the daemon's "no value" NaN becomes null).
std::string json_number(double value);
std::string json_value(const BusValue& value);
// One JSON object on one line: {"time":TIME,NAME:VALUE,...}, in the properties' order.
std::string json_object(std::string_view time, const BusProperties& properties);

// A value for a person: numbers with at most 4 decimals, trailing zeros dropped ("12.5",
// "-0.0001", "10"), NaN as "nan"; strings quoted and escaped as in JSON (an empty one shows as
// ""); structs as (x,y,z); booleans true/false.
std::string plain_value(const BusValue& value);
// TIME NAME=VALUE NAME=VALUE ...
std::string plain_line(std::string_view time, const BusProperties& properties);

// Microseconds since the epoch -> "YYYY-MM-DDTHH:MM:SS.mmmZ" (UTC, milliseconds).
std::string format_utc_millis(std::uint64_t usec_since_epoch);

}  // namespace magcald
