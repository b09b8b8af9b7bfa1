#include "magcald/core/bus_value.hpp"

#include "magcald/core/text.hpp"
#include "magcald/core/utc_time.hpp"

#include <fmt/format.h>

#include <cmath>
#include <type_traits>

namespace magcald {

const BusValue* find_bus_value(const BusProperties& properties, std::string_view name) {
    for (const NamedBusValue& property : properties)
        if (property.name == name) return &property.value;
    return nullptr;
}

std::optional<double> bus_number(const BusProperties& properties, std::string_view name) {
    const BusValue* value = find_bus_value(properties, name);
    if (!value) return std::nullopt;
    return std::visit(
        [](const auto& v) -> std::optional<double> {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::int64_t> ||
                          std::is_same_v<T, std::uint64_t>)
                return static_cast<double>(v);
            else
                return std::nullopt;
        },
        *value);
}

std::optional<std::string> bus_text(const BusProperties& properties, std::string_view name) {
    const BusValue* value = find_bus_value(properties, name);
    if (!value) return std::nullopt;
    if (const auto* text = std::get_if<std::string>(value)) return *text;
    return std::nullopt;
}

std::optional<std::vector<double>> bus_numbers(const BusProperties& properties, std::string_view name) {
    const BusValue* value = find_bus_value(properties, name);
    if (!value) return std::nullopt;
    if (const auto* numbers = std::get_if<std::vector<double>>(value)) return *numbers;
    return std::nullopt;
}

std::string json_string(std::string_view text) {
    const std::string valid = valid_utf8_text(text);
    std::string out;
    out.reserve(valid.size() + 2);
    out += '"';
    for (const char c : valid) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\b': out += "\\b"; break;
            case '\f': out += "\\f"; break;
            case '\n': out += "\\n"; break;
            case '\r': out += "\\r"; break;
            case '\t': out += "\\t"; break;
            default:
                if (static_cast<unsigned char>(c) < 0x20)
                    out += fmt::format("\\u{:04x}", static_cast<unsigned>(static_cast<unsigned char>(c)));
                else
                    out += c;
        }
    }
    out += '"';
    return out;
}

std::string json_number(double value) {
    if (!std::isfinite(value)) return "null";
    // fmt's shortest round-trip form: "12", "0.1", "1e-05", "-1.5e+20" are all JSON numbers.
    return fmt::format("{}", value);
}

namespace {

std::string plain_number(double value) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    std::string text = fmt::format("{:.4f}", value);
    while (text.back() == '0') text.pop_back();
    if (text.back() == '.') text.pop_back();
    if (text == "-0") text = "0";
    return text;
}

// One value in either form: they differ only in how a number is written and what brackets a
// vector (JSON's [a,b,c]; busctl-like (a,b,c) in the plain form).
std::string format_value(const BusValue& value, std::string (*number)(double), char open, char close) {
    return std::visit(
        [&](const auto& v) -> std::string {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, bool>)
                return v ? "true" : "false";
            else if constexpr (std::is_same_v<T, double>)
                return number(v);
            else if constexpr (std::is_same_v<T, std::string>)
                return json_string(v);
            else if constexpr (std::is_same_v<T, std::vector<double>>) {
                std::string out(1, open);
                for (std::size_t i = 0; i < v.size(); ++i) {
                    if (i > 0) out += ',';
                    out += number(v[i]);
                }
                return out + close;
            } else
                return fmt::format("{}", v);
        },
        value);
}

}  // namespace

std::string json_value(const BusValue& value) { return format_value(value, json_number, '[', ']'); }

std::string json_object(std::string_view time, const BusProperties& properties) {
    std::string out = "{\"time\":" + json_string(time);
    for (const NamedBusValue& property : properties) {
        out += ',';
        out += json_string(property.name);
        out += ':';
        out += json_value(property.value);
    }
    return out + "}";
}

std::string plain_value(const BusValue& value) { return format_value(value, plain_number, '(', ')'); }

std::string plain_line(std::string_view time, const BusProperties& properties) {
    std::string out(time);
    for (const NamedBusValue& property : properties) {
        out += ' ';
        out += property.name;
        out += '=';
        out += plain_value(property.value);
    }
    return out;
}

std::string format_utc_millis(std::uint64_t usec_since_epoch) {
    std::string text = format_utc_timestamp(usec_since_epoch);  // "...:SSZ"
    text.insert(text.size() - 1, fmt::format(".{:03}", (usec_since_epoch / 1000) % 1000));
    return text;
}

}  // namespace magcald
