#include "magcald/service/dbus_arguments.hpp"

#include "magcald/core/ini.hpp"

#include <fmt/format.h>

#include <cstring>
#include <string_view>

namespace magcald::service {
namespace {

// Reads an "ad" argument into a vector.
int read_doubles(sd_bus_message* m, std::vector<double>& out) {
    const void* data = nullptr;
    std::size_t size = 0;
    const int r = sd_bus_message_read_array(m, 'd', &data, &size);
    if (r < 0) return r;
    out.resize(size / sizeof(double));
    if (size > 0) std::memcpy(out.data(), data, size);
    return 0;
}

// One detail's value as the text its key would have in the calibration file.
int read_variant_text(sd_bus_message* m, const std::string& key, std::string& text, sd_bus_error* error) {
    char type = 0;
    const char* contents = nullptr;
    int r = sd_bus_message_peek_type(m, &type, &contents);
    if (r < 0) return r;
    const std::string_view signature = contents ? contents : "";
    if (r = sd_bus_message_enter_container(m, 'v', contents); r < 0) return r;
    if (signature == "d") {
        double value = 0;
        r = sd_bus_message_read(m, "d", &value);
        text = fmt::format("{}", value);
    } else if (signature == "s") {
        const char* value = nullptr;
        r = sd_bus_message_read(m, "s", &value);
        if (r >= 0) text = value;
    } else if (signature == "u" || signature == "i") {
        std::uint32_t value = 0;
        r = sd_bus_message_read_basic(m, signature[0], &value);
        text = signature == "u" ? fmt::format("{}", value) : fmt::format("{}", static_cast<std::int32_t>(value));
    } else if (signature == "ad") {
        std::vector<double> values;
        r = read_doubles(m, values);
        text = fmt::format("{}", fmt::join(values, " "));
    } else {
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS,
                                 "key %s: a value of type %s is not taken (d, s, u, i or ad)",
                                 quote_for_message(key).c_str(), quote_for_message(signature).c_str());
    }
    if (r < 0) return r;
    return sd_bus_message_exit_container(m);
}

int read_calibration_keys(sd_bus_message* m, std::vector<CalibrationKey>& keys, sd_bus_error* error) {
    int r = sd_bus_message_enter_container(m, 'a', "{sv}");
    if (r < 0) return r;
    while ((r = sd_bus_message_enter_container(m, 'e', "sv")) > 0) {
        if (keys.size() == kMaxCalibrationKeys)
            return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "more than %zu keys", kMaxCalibrationKeys);
        const char* key = nullptr;
        if (r = sd_bus_message_read(m, "s", &key); r < 0) return r;
        CalibrationKey entry{key, {}};
        if (r = read_variant_text(m, entry.name, entry.value, error); r < 0) return r;
        keys.push_back(std::move(entry));
        if (r = sd_bus_message_exit_container(m); r < 0) return r;
    }
    if (r < 0) return r;
    return sd_bus_message_exit_container(m);
}

}  // namespace

int read_set_calibration_arguments(sd_bus_message* m, SetCalibrationArguments& out, sd_bus_error* error) {
    const char* method = nullptr;
    int r = read_doubles(m, out.matrix);
    if (r >= 0) r = read_doubles(m, out.offset_ut);
    if (r >= 0) r = sd_bus_message_read(m, "s", &method);
    if (r < 0) return r;
    out.method = method;
    return read_calibration_keys(m, out.keys, error);
}

std::optional<std::string> read_raw_count_refusal(std::uint32_t count, double rate_hz) {
    if (count < 1 || count > kMaxReadRawCount)
        return fmt::format("count must be 1..{}, got {}", kMaxReadRawCount, count);
    const double expected_seconds = count / rate_hz;
    if (expected_seconds > kMaxReadRawSeconds)
        return fmt::format("count {} takes {:.0f} s at SampleRate {:g} Hz; at most {:.0f} s per call", count,
                           expected_seconds, rate_hz, kMaxReadRawSeconds);
    return std::nullopt;
}

std::uint64_t read_raw_timeout_usec(std::uint32_t count, double rate_hz) {
    return static_cast<std::uint64_t>((2.0 * count / rate_hz + 2.0) * 1e6);
}

}  // namespace magcald::service
