#include "magcald/cli/calibrate_dbus.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/service/bus_connection.hpp"
#include "magcald/service/dbus_object.hpp"

#include <fmt/core.h>
#include <systemd/sd-bus.h>

#include <cstdlib>
#include <cstring>

namespace magcald::cli {
namespace {

using service::kBusName;
using service::kInterface;
using service::kObjectPath;

// sd_bus_error and sd_bus_message freed on every path.
struct CallResult {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    sd_bus_message* reply = nullptr;
    ~CallResult() {
        sd_bus_error_free(&error);
        sd_bus_message_unref(reply);
    }
    std::string why(int r) const {
        if (error.message) return error.message;
        return std::strerror(-r);
    }
};

bool name_has_owner(sd_bus* bus) {
    CallResult call;
    const int r = sd_bus_call_method(bus, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus",
                                     "NameHasOwner", &call.error, &call.reply, "s", kBusName);
    if (r < 0) return false;
    int owned = 0;
    if (sd_bus_message_read(call.reply, "b", &owned) < 0) return false;
    return owned != 0;
}

}  // namespace

DaemonClient::DaemonClient(service::BusPtr bus, std::string description)
    : bus_(std::move(bus)), bus_description_(std::move(description)) {}
DaemonClient::DaemonClient(DaemonClient&&) noexcept = default;
DaemonClient& DaemonClient::operator=(DaemonClient&&) noexcept = default;
DaemonClient::~DaemonClient() = default;

std::optional<DaemonClient> DaemonClient::connect_if_running(const std::string& bus) {
    service::BusPtr connection;
    try {
        connection = service::connect_bus(bus);
    } catch (const Error&) {
        return std::nullopt;  // no such bus (no system bus in a container, for example)
    }
    if (!name_has_owner(connection.get())) return std::nullopt;
    return DaemonClient(std::move(connection), service::describe_bus(bus));
}

std::vector<std::array<std::int16_t, 3>> DaemonClient::read_raw(std::uint32_t count) {
    CallResult call;
    int r = sd_bus_call_method(bus_.get(), kBusName, kObjectPath, kInterface, "ReadRaw", &call.error, &call.reply,
                               "u", count);
    if (r < 0) throw Error(fmt::format("ReadRaw({}) on the magcald daemon failed: {}", count, call.why(r)));
    std::vector<std::array<std::int16_t, 3>> samples;
    r = sd_bus_message_enter_container(call.reply, SD_BUS_TYPE_ARRAY, "(nnn)");
    while (r >= 0) {
        std::array<std::int16_t, 3> s{};
        r = sd_bus_message_read(call.reply, "(nnn)", &s[0], &s[1], &s[2]);
        if (r <= 0) break;
        samples.push_back(s);
    }
    if (r < 0) throw Error(fmt::format("the reply of ReadRaw({}) is not a(nnn): {}", count, std::strerror(-r)));
    return samples;
}

namespace {

bool unknown_property(const sd_bus_error& error) {
    return sd_bus_error_has_name(&error, SD_BUS_ERROR_UNKNOWN_PROPERTY) != 0;
}

std::string string_property(sd_bus* bus, const char* property) {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    char* text = nullptr;
    const int r = sd_bus_get_property_string(bus, kBusName, kObjectPath, kInterface, property, &error, &text);
    sd_bus_error_free(&error);
    if (r < 0)
        throw Error(fmt::format("reading the magcald daemon's {} property failed: {}", property, std::strerror(-r)));
    std::string value = text ? text : "";
    std::free(text);
    return value;
}

}  // namespace

std::optional<ChipModel> DaemonClient::chip() { return parse_chip_name(string_property(bus_.get(), "Chip")); }

std::optional<AccelModel> DaemonClient::accel_chip() {
    return parse_accel_name(string_property(bus_.get(), "AccelerometerChip"));
}

std::optional<std::string> DaemonClient::calibration_path() {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    char* text = nullptr;
    const int r = sd_bus_get_property_string(bus_.get(), kBusName, kObjectPath, kInterface, "CalibrationPath", &error,
                                             &text);
    const bool unknown = unknown_property(error);
    sd_bus_error_free(&error);
    if (r < 0) {
        if (unknown) return std::nullopt;  // a daemon older than the property
        throw Error(fmt::format("reading the magcald daemon's CalibrationPath property failed: {}", std::strerror(-r)));
    }
    std::string value = text ? text : "";
    std::free(text);
    return value;
}

bool DaemonClient::calibrated() {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    int value = 0;
    const int r =
        sd_bus_get_property_trivial(bus_.get(), kBusName, kObjectPath, kInterface, "Calibrated", &error, 'b', &value);
    sd_bus_error_free(&error);
    if (r < 0)
        throw Error(fmt::format("reading the magcald daemon's Calibrated property failed: {}", std::strerror(-r)));
    return value != 0;
}

void DaemonClient::set_calibration(const Calibration& cal) {
    sd_bus_message* raw = nullptr;
    int r = sd_bus_message_new_method_call(bus_.get(), &raw, kBusName, kObjectPath, kInterface, "SetCalibration");
    const service::MessagePtr message(raw);
    double matrix[9];
    for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) matrix[row * 3 + col] = cal.matrix(row, col);
    }
    const double offset[3] = {cal.offset_ut.x(), cal.offset_ut.y(), cal.offset_ut.z()};
    if (r >= 0) r = sd_bus_message_append_array(message.get(), 'd', matrix, sizeof matrix);
    if (r >= 0) r = sd_bus_message_append_array(message.get(), 'd', offset, sizeof offset);
    if (r >= 0) r = sd_bus_message_append(message.get(), "s", std::string(method_name(cal.method)).c_str());
    // Everything else the file would hold (quality, date), as the file's text: the daemon reads
    // it with the file's own rules and keeps it.
    if (r >= 0) r = sd_bus_message_open_container(message.get(), 'a', "{sv}");
    for (const CalibrationKey& key : calibration_detail_keys(cal)) {
        if (r < 0) break;
        r = sd_bus_message_append(message.get(), "{sv}", key.name.c_str(), "s", key.value.c_str());
    }
    if (r >= 0) r = sd_bus_message_close_container(message.get());
    if (r < 0) throw Error(fmt::format("could not build the SetCalibration call: {}", std::strerror(-r)));
    CallResult call;
    r = sd_bus_call(bus_.get(), message.get(), 0, &call.error, &call.reply);
    if (r < 0) {
        throw Error(fmt::format("the magcald daemon refused the calibration: {}", call.why(r)));
    }
}

}  // namespace magcald::cli
