#include "magcald/cli/daemon_properties.hpp"

#include "magcald/core/error.hpp"
#include "magcald/service/dbus_object.hpp"

#include <fmt/format.h>

#include <cstring>

namespace magcald::cli {
namespace {

// sd_bus_error and the reply freed on every path.
struct Reply {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    sd_bus_message* message = nullptr;
    Reply() = default;
    Reply(const Reply&) = delete;
    Reply& operator=(const Reply&) = delete;
    ~Reply() {
        sd_bus_error_free(&error);
        sd_bus_message_unref(message);
    }
    std::string why(int r) const { return error.message ? error.message : std::strerror(-r); }
};

void check(int r, const char* what) {
    if (r < 0) throw Error(fmt::format("the daemon's properties could not be read ({}): {}", what, std::strerror(-r)));
}

bool is_number_type(char type) { return std::strchr("ynqiuxtd", type) != nullptr; }

template <typename T>
T read_basic(sd_bus_message* m, char type) {
    T value{};
    check(sd_bus_message_read_basic(m, type, &value), "a number");
    return value;
}

// One basic value of a numeric `type` at the read position, widened.
BusValue read_number(sd_bus_message* m, char type) {
    switch (type) {
        case 'y': return std::uint64_t{read_basic<std::uint8_t>(m, type)};
        case 'n': return std::int64_t{read_basic<std::int16_t>(m, type)};
        case 'q': return std::uint64_t{read_basic<std::uint16_t>(m, type)};
        case 'i': return std::int64_t{read_basic<std::int32_t>(m, type)};
        case 'u': return std::uint64_t{read_basic<std::uint32_t>(m, type)};
        case 'x': return read_basic<std::int64_t>(m, type);
        case 't': return read_basic<std::uint64_t>(m, type);
        default: return read_basic<double>(m, 'd');
    }
}

double as_double(const BusValue& value) {
    if (const auto* d = std::get_if<double>(&value)) return *d;
    if (const auto* i = std::get_if<std::int64_t>(&value)) return static_cast<double>(*i);
    return static_cast<double>(std::get<std::uint64_t>(value));
}

// A struct whose members are all numbers, as a vector; nullopt (skipped) otherwise.
std::optional<std::vector<double>> read_number_struct(sd_bus_message* m, const char* contents) {
    const std::string members(contents + 1, std::strlen(contents) - 2);  // "(ddd)" -> "ddd"
    for (const char c : members)
        if (!is_number_type(c)) return std::nullopt;
    check(sd_bus_message_enter_container(m, SD_BUS_TYPE_STRUCT, members.c_str()), "a struct");
    std::vector<double> numbers;
    for (const char c : members) numbers.push_back(as_double(read_number(m, c)));
    check(sd_bus_message_exit_container(m), "the end of a struct");
    return numbers;
}

// The value inside the variant at the read position.
BusValue read_variant(sd_bus_message* m) {
    char type = 0;
    const char* contents = nullptr;
    check(sd_bus_message_peek_type(m, &type, &contents), "a variant's type");
    if (type != SD_BUS_TYPE_VARIANT || !contents) throw Error("the daemon's properties could not be read: a value is not a variant");
    const std::string signature = contents;
    check(sd_bus_message_enter_container(m, SD_BUS_TYPE_VARIANT, signature.c_str()), "a variant");
    BusValue value;
    const char inner = signature.empty() ? '\0' : signature[0];
    if (signature.size() == 1 && is_number_type(inner)) {
        value = read_number(m, inner);
    } else if (signature == "b") {
        int flag = 0;
        check(sd_bus_message_read_basic(m, 'b', &flag), "a boolean");
        value = flag != 0;
    } else if (signature == "s" || signature == "o" || signature == "g") {
        const char* text = nullptr;
        check(sd_bus_message_read_basic(m, inner, &text), "a string");
        value = std::string(text ? text : "");
    } else if (inner == '(' && signature.back() == ')') {
        if (std::optional<std::vector<double>> numbers = read_number_struct(m, signature.c_str())) {
            value = std::move(*numbers);
        } else {
            check(sd_bus_message_skip(m, signature.c_str()), "a struct");
            value = "<unsupported " + signature + ">";
        }
    } else {
        check(sd_bus_message_skip(m, signature.c_str()), "a value");
        value = "<unsupported " + signature + ">";
    }
    check(sd_bus_message_exit_container(m), "the end of a variant");
    return value;
}

}  // namespace

BusProperties read_property_dict(sd_bus_message* m) {
    check(sd_bus_message_enter_container(m, SD_BUS_TYPE_ARRAY, "{sv}"), "the a{sv}");
    BusProperties properties;
    while (true) {
        const int r = sd_bus_message_enter_container(m, SD_BUS_TYPE_DICT_ENTRY, "sv");
        check(r, "a property");
        if (r == 0) break;  // the end of the array
        const char* name = nullptr;
        check(sd_bus_message_read_basic(m, 's', &name), "a property's name");
        std::string property_name = name ? name : "";
        BusValue value = read_variant(m);
        check(sd_bus_message_exit_container(m), "the end of a property");
        properties.push_back({std::move(property_name), std::move(value)});
    }
    check(sd_bus_message_exit_container(m), "the end of the a{sv}");
    return properties;
}

std::optional<std::string> daemon_owner(sd_bus* bus) {
    Reply reply;
    const int r = sd_bus_call_method(bus, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus",
                                     "GetNameOwner", &reply.error, &reply.message, "s", service::kBusName);
    if (r < 0) {
        if (sd_bus_error_has_name(&reply.error, "org.freedesktop.DBus.Error.NameHasNoOwner")) return std::nullopt;
        throw Error(fmt::format("could not ask the bus who owns {}: {}", service::kBusName, reply.why(r)));
    }
    const char* owner = nullptr;
    if (sd_bus_message_read_basic(reply.message, 's', &owner) < 0 || !owner)
        throw Error("the bus's answer to GetNameOwner is not a name");
    return std::string(owner);
}

BusProperties get_all_properties(sd_bus* bus, const std::string& destination) {
    Reply reply;
    const int r = sd_bus_call_method(bus, destination.c_str(), service::kObjectPath, "org.freedesktop.DBus.Properties",
                                     "GetAll", &reply.error, &reply.message, "s", service::kInterface);
    if (r < 0)
        throw Error(fmt::format("GetAll({}) on the magcald daemon ({}) failed: {}", service::kInterface, destination,
                                reply.why(r)));
    return read_property_dict(reply.message);
}

}  // namespace magcald::cli
