#include "magcald/service/properties.hpp"

#include <array>
#include <cmath>
#include <cstring>

namespace magcald::service {
namespace {

constexpr Change kAnnounced = Change::Announced;
constexpr Change kConstant = Change::Constant;

Vector3 vector3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// clang-format off
const std::array kProperties{
    Property{"Heading", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.heading_deg; },
             "Magnetic heading, degrees clockwise from magnetic north in [0, 360), atan2 of the calibrated body-frame "
             "Hy, Hx (AN-203 formula 1.2). NaN while there is no valid sample."},
    Property{"TrueHeading", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.true_heading_deg; },
             "Heading plus Declination, wrapped into [0, 360). NaN while there is no valid sample."},
    Property{"Declination", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.declination_deg; },
             "Magnetic declination from the config, degrees, east positive."},
    Property{"Field", kAnnounced, [](const PublishedState& s) -> PropertyValue { return vector3(s.sample.field_ut); },
             "Calibrated field in the body frame (x forward, y left, z up), microtesla: mount * M * (raw_uT - offset). "
             "NaN while there is no valid sample."},
    Property{"FieldStrength", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.field_strength_ut; },
             "Magnitude of Field, microtesla."},
    Property{"RawField", kAnnounced,
             [](const PublishedState& s) -> PropertyValue {
                 const auto& c = s.sample.raw.counts;
                 return Counts3{c[0], c[1], c[2]};
             },
             "Last raw counts as read, X Y Z order (-4096 on an axis = saturated)."},
    Property{"TimestampUSec", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.timestamp_usec; },
             "CLOCK_REALTIME of the last sample, microseconds since the epoch; 0 before the first."},
    Property{"SampleRate", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample_rate_hz; },
             "Samples the daemon reads per second (config SampleRate)."},
    Property{"State", kAnnounced, [](const PublishedState& s) -> PropertyValue { return Text{state_name(s.state).data()}; },
             "starting, running, no-device, device-error or saturated."},
    Property{"StateDetail", kAnnounced, [](const PublishedState& s) -> PropertyValue { return Text{s.state_detail.c_str()}; },
             "Why State is not running, in words (the error, or the chip found); empty when running."},
    Property{"Calibrated", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.calibrated; },
             "True when a calibration file is applied; false means raw field (identity)."},
    Property{"CalibrationMethod", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return Text{method_name(s.calibration_method).data()}; },
             "Method of the applied calibration (seed, six-face, ...), identity when none."},
    Property{"CalibrationTimeUSec", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return s.calibration_time_usec; },
             "When the applied calibration was made, microseconds since the epoch; 0 if unknown."},
    Property{"Chip", kConstant, [](const PublishedState& s) -> PropertyValue { return Text{chip_name(s.chip).data()}; },
             "The chip the daemon drives (HMC5883L)."},
    Property{"Device", kConstant, [](const PublishedState& s) -> PropertyValue { return Text{s.device.c_str()}; },
             "The I2C device node (or sim for the simulator)."},
    Property{"Address", kConstant, [](const PublishedState& s) -> PropertyValue { return s.address; },
             "The 7-bit I2C address of the chip."},
};
// clang-format on

bool same_double(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

struct SameValue {
    bool operator()(double a, double b) const { return same_double(a, b); }
    bool operator()(Text a, Text b) const { return std::strcmp(a.value, b.value) == 0; }
    bool operator()(Vector3 a, Vector3 b) const {
        return same_double(a.x, b.x) && same_double(a.y, b.y) && same_double(a.z, b.z);
    }
    bool operator()(Counts3 a, Counts3 b) const { return a.x == b.x && a.y == b.y && a.z == b.z; }
    template <typename T>
    bool operator()(T a, T b) const { return a == b; }
    template <typename T, typename U>
    bool operator()(T, U) const { return false; }
};

struct Signature {
    const char* operator()(double) const { return "d"; }
    const char* operator()(bool) const { return "b"; }
    const char* operator()(std::uint16_t) const { return "q"; }
    const char* operator()(std::uint64_t) const { return "t"; }
    const char* operator()(Text) const { return "s"; }
    const char* operator()(Vector3) const { return "(ddd)"; }
    const char* operator()(Counts3) const { return "(nnn)"; }
};

struct Append {
    sd_bus_message* m;
    int operator()(double v) const { return sd_bus_message_append(m, "d", v); }
    int operator()(bool v) const { return sd_bus_message_append(m, "b", static_cast<int>(v)); }
    int operator()(std::uint16_t v) const { return sd_bus_message_append(m, "q", v); }
    int operator()(std::uint64_t v) const { return sd_bus_message_append(m, "t", v); }
    int operator()(Text v) const { return sd_bus_message_append(m, "s", v.value); }
    int operator()(Vector3 v) const { return sd_bus_message_append(m, "(ddd)", v.x, v.y, v.z); }
    int operator()(Counts3 v) const { return sd_bus_message_append(m, "(nnn)", v.x, v.y, v.z); }
};

}  // namespace

std::span<const Property> properties() { return kProperties; }

const Property* find_property(std::string_view name) {
    for (const Property& property : kProperties)
        if (name == property.name) return &property;
    return nullptr;
}

const char* dbus_signature(const PropertyValue& value) { return std::visit(Signature{}, value); }

int append_value(sd_bus_message* message, const PropertyValue& value) { return std::visit(Append{message}, value); }

bool same_value(const PropertyValue& a, const PropertyValue& b) { return std::visit(SameValue{}, a, b); }

void changed_properties(const PublishedState& before, const PublishedState& after, std::vector<const char*>& out) {
    for (const Property& property : kProperties) {
        if (property.change == Change::Announced && !same_value(property.value(before), property.value(after)))
            out.push_back(property.name);
    }
}

}  // namespace magcald::service
