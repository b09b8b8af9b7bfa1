// The D-Bus properties of org.magcald.Magnetometer1, as one table. Each row is a name, whether
// the value changes (and so is announced by PropertiesChanged) or is fixed for the daemon's
// life, how to read the value out of a PublishedState, and the documentation. The vtable, the
// property getter, the change detection and the generated interface XML all come from it:
// adding a property is one row in src/service/properties.cpp (plus the PublishedState member
// it reads, if new). The D-Bus signature follows from the value's type.
#pragma once

#include "magcald/service/published_state.hpp"

#include <systemd/sd-bus.h>

#include <cstdint>
#include <span>
#include <string_view>
#include <variant>
#include <vector>

namespace magcald::service {

// The value types a property can have, one D-Bus signature each.
struct Text { const char* value; };                     // "s" (points into the state or a literal)
struct Vector3 { double x, y, z; };                     // "(ddd)"
struct Counts3 { std::int16_t x, y, z; };               // "(nnn)"
struct Quaternion4 { double w, x, y, z; };              // "(dddd)"
using PropertyValue = std::variant<double, bool, std::uint16_t, std::uint64_t, Text, Vector3, Counts3, Quaternion4>;

enum class Change { Announced, Constant };

struct Property {
    const char* name;
    Change change;
    PropertyValue (*value)(const PublishedState&);
    const char* doc;
};

std::span<const Property> properties();
const Property* find_property(std::string_view name);

const char* dbus_signature(const PropertyValue& value);
int append_value(sd_bus_message* message, const PropertyValue& value);
// Equal values; NaN equals NaN (no sample yet, and still none, is no change).
bool same_value(const PropertyValue& a, const PropertyValue& b);

// The announced properties whose values differ between `before` and `after`, in table order,
// appended to `out`. Compares values: nothing is formatted.
void changed_properties(const PublishedState& before, const PublishedState& after, std::vector<const Property*>& out);

}  // namespace magcald::service
