#include "magcald/service/properties.hpp"

#include "magcald/core/text.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <string>

namespace magcald::service {
namespace {

constexpr Change kAnnounced = Change::Announced;
constexpr Change kConstant = Change::Constant;

Vector3 vector3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// clang-format off
const std::array kProperties{
    Property{"Heading", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.heading_deg; },
             "Magnetic heading of the body's x axis, degrees clockwise from magnetic north in [0, 360). With a "
             "gyroscope, the attitude filter's once it has settled (FilterState past initialising). With an "
             "accelerometer (TiltCompensated true) from Field projected on the plane normal to Gravity; without one, "
             "atan2 of the calibrated body-frame Hy, Hx (AN-203 formula 1.2: a level body). NaN while there is no "
             "valid sample, and with an accelerometer when the tilt is not known (TiltState unknown) or the pitch "
             "is beyond 80 degrees (StateDetail says why)."},
    Property{"TrueHeading", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.true_heading_deg; },
             "Heading plus Declination, wrapped into [0, 360). NaN while there is no valid sample."},
    Property{"Declination", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.declination_deg; },
             "Magnetic declination added to Heading, degrees, east positive: the World Magnetic Model's for today "
             "at Location (Declination=auto, the default with a location; refreshed daily), the config's number, "
             "or 0 as a fallback when the model is unavailable (see DeclinationSource)."},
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
             "starting, running, disturbed, no-device, device-error or saturated. disturbed: samples come in and "
             "the heading is published, but FieldStrength (or Inclination) has departed from the expected field "
             "by more than the config's DisturbanceThreshold (InclinationThreshold) for DisturbanceHoldSec (a "
             "magnet, a motor, steel nearby). no-device, device-error and saturated take precedence."},
    Property{"StateDetail", kAnnounced, [](const PublishedState& s) -> PropertyValue { return Text{s.state_detail.c_str()}; },
             "Why State is not running, in words (the error, the chip found, by how much the field departs); "
             "while running, a warning when TrueHeading rests on a fallback declination; empty otherwise."},
    Property{"Calibrated", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.calibrated; },
             "True when a calibration file is applied; false means raw field (identity)."},
    Property{"CalibrationMethod", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return Text{method_name(s.calibration_method).data()}; },
             "Method of the applied calibration (seed, six-face, ...), identity when none."},
    Property{"CalibrationTimeUSec", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return s.calibration_time_usec; },
             "When the applied calibration was made, microseconds since the epoch; 0 if unknown."},
    Property{"CalibrationPath", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return Text{s.calibration_path.c_str()}; },
             "The calibration file the daemon reads at start and on ReloadCalibration, and SetCalibration writes "
             "(keeping the file it replaces as PATH.bak): the config's [Service] CalibrationPath=, by default "
             "calibration.conf in the daemon's state directory (/var/lib/magcald). Calibrated says whether one "
             "is applied."},
    Property{"CalibrationExpectedErrorDeg", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return s.calibration_expected_error_deg; },
             "RMS heading error over level headings the applied calibration is expected to leave (its "
             "ExpectedHeadingErrorDeg, estimated from the calibration's own data), degrees; NaN if unknown."},
    // The location (location.hpp): the declination's source and the field expected there.
    Property{"DeclinationSource", kAnnounced,
             [](const PublishedState& s) -> PropertyValue {
                 return Text{declination_source_name(s.declination_source).data()};
             },
             "config (Declination= a number, or no location), model (the World Magnetic Model for today at "
             "Location) or fallback (Declination=auto but the model is unavailable: 0, see LocationDetail)."},
    Property{"Location", kAnnounced, [](const PublishedState& s) -> PropertyValue { return vector3(s.location); },
             "The config's [Location]: geodetic latitude and longitude (degrees, east positive) and altitude (km "
             "above the WGS-84 ellipsoid); NaN when no location is set."},
    Property{"LocationDetail", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return Text{s.location_detail.c_str()}; },
             "Where Declination and the expected field come from, in words: the model, the place and the date, or "
             "why the model is not used; empty without a location."},
    Property{"ExpectedFieldStrength", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return s.expected_field_ut; },
             "The Earth's field strength at Location today from the World Magnetic Model, microtesla; NaN when "
             "unknown (no location, or the model unavailable)."},
    Property{"ExpectedInclination", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return s.expected_inclination_deg; },
             "The model's inclination at Location today, degrees, positive where the field points down; NaN when "
             "unknown."},
    Property{"Inclination", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.inclination_deg; },
             "Measured inclination of Field assuming a level body, degrees, positive down: atan2(-z, hypot(x, y)) "
             "in the body frame (z up). NaN while there is no valid sample."},
    Property{"Disturbance", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return s.disturbance_percent; },
             "Relative departure of FieldStrength from the expected field, percent, signed: from "
             "ExpectedFieldStrength when a location is set, else from the calibration's mean field. NaN when "
             "nothing is expected (uncalibrated, or neither known) or there is no valid sample."},
    Property{"Chip", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return Text{s.chip ? chip_name(*s.chip).data() : ""}; },
             "The chip the daemon drives: HMC5883L or QMC5883L, as found by the probe (Chip=auto) or configured; "
             "empty before a chip was found. Changes when the board is swapped."},
    Property{"Device", kConstant, [](const PublishedState& s) -> PropertyValue { return Text{s.device.c_str()}; },
             "The I2C device node (or sim for the simulator)."},
    Property{"Address", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.address; },
             "The 7-bit I2C address of the chip found (0x1e HMC5883L, 0x0d QMC5883L); 0 before one was found."},
    Property{"Pitch", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.pitch_deg; },
             "Pitch of the body, degrees, nose (x) up positive, from Gravity: atan2(gx, hypot(gy, gz)). NaN without "
             "an accelerometer or while the tilt is not known."},
    Property{"Roll", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.roll_deg; },
             "Roll of the body, degrees, right side down (left side, y, up) positive: atan2(gy, gz). NaN without an "
             "accelerometer or while the tilt is not known."},
    Property{"Gravity", kAnnounced, [](const PublishedState& s) -> PropertyValue { return vector3(s.sample.gravity_g); },
             "The specific force the tilt is taken from, body frame (x forward, y left, z up), in g: +1 on z for a "
             "level body at rest. Smoothed over a quarter second while steady; the last steady value while holding. "
             "NaN without an accelerometer or while the tilt is not known."},
    Property{"TiltCompensated", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.sample.tilt_compensated; },
             "True when Heading is tilt-compensated (an accelerometer gave the vertical of this sample)."},
    Property{"TiltState", kAnnounced, [](const PublishedState& s) -> PropertyValue { return Text{s.tilt_state.c_str()}; },
             "none (no accelerometer: Heading assumes a level body), steady (the accelerometer measures gravity), "
             "holding (the body accelerates: the last steady tilt is used, for at most the config's TiltHoldSec) or "
             "unknown (accelerating for longer, or no steady reading yet: no Heading)."},
    Property{"TiltDetail", kAnnounced, [](const PublishedState& s) -> PropertyValue { return Text{s.tilt_detail.c_str()}; },
             "Why TiltState is not steady, in words (no accelerometer found, how fast the body accelerates, an "
             "accelerometer fault); empty while steady."},
    Property{"AccelerometerChip", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return Text{s.accel_chip ? accel_name(*s.accel_chip).data() : ""}; },
             "The accelerometer the daemon drives: MPU6050, MPU6500, MPU9250 or ADXL345; empty when none was found."},
    Property{"AccelerometerAddress", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.accel_address; },
             "The 7-bit I2C address of the accelerometer found (0x68/0x69 MPU, 0x53/0x1d ADXL345); 0 when none."},
    // The gyroscope and the attitude filter (attitude_filter.hpp).
    Property{"Attitude", kAnnounced,
             [](const PublishedState& s) -> PropertyValue {
                 const auto& q = s.attitude;
                 return Quaternion4{q[0], q[1], q[2], q[3]};
             },
             "The body's attitude from the attitude filter, a unit quaternion (w, x, y, z) that turns body-frame "
             "vectors (x forward, y left, z up) into the local level frame x magnetic north, y west, z up (NWU): "
             "v_level = q v_body q*. Its heading is Heading, clockwise from magnetic north. NaN without a "
             "gyroscope (FilterState none)."},
    Property{"RateOfTurn", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.rate_of_turn_dps; },
             "Rate of turn about the vertical, degrees per second, positive turning to starboard (clockwise seen "
             "from above, as a marine ROT), from the gyroscope with its bias removed. NaN without a gyroscope."},
    Property{"FilterState", kAnnounced, [](const PublishedState& s) -> PropertyValue { return Text{s.filter_state.c_str()}; },
             "none (no gyroscope: Heading is the accelerometer's tilt compensation), initialising (the filter "
             "settles after start-up or a FIFO overflow, a bus error or a chip reset: Heading is the "
             "accelerometer's meanwhile), running, accelerating (the accelerometer disagrees with the gyroscope's "
             "attitude and is ignored: the gyroscope carries the tilt) or magnetically-disturbed (the field "
             "departs from the expected one and is ignored: the gyroscope carries the heading)."},
    Property{"FilterDetail", kAnnounced, [](const PublishedState& s) -> PropertyValue { return Text{s.filter_detail.c_str()}; },
             "Why FilterState is what it is, in words (no gyroscope, the last FIFO overflow, since when the "
             "accelerometer or the field is ignored); empty while running."},
    Property{"GyroBias", kAnnounced, [](const PublishedState& s) -> PropertyValue { return vector3(s.gyro_bias_dps); },
             "The gyroscope's bias the filter removes, degrees per second, in the body frame: calibrate's stored "
             "GyroBias to begin with, then learnt at rest (every still period). NaN without a gyroscope."},
    Property{"GyroTemperature", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.gyro_temperature_c; },
             "The inertial chip's temperature, degrees C (its bias drifts with it). NaN without a gyroscope."},
    Property{"FifoOverflows", kAnnounced, [](const PublishedState& s) -> PropertyValue { return s.fifo_overflows; },
             "How often the gyroscope's FIFO overflowed (the daemon fell behind) or lost its frame alignment: "
             "each time it was emptied and the filter re-initialised."},
    Property{"Reinitialisations", kAnnounced,
             [](const PublishedState& s) -> PropertyValue { return s.reinitialisations; },
             "How often the periodic read-back of the chip's configuration registers found them changed (a "
             "brown-out or glitch reset the chip) and the chip was configured again."},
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
    bool operator()(Quaternion4 a, Quaternion4 b) const {
        return same_double(a.w, b.w) && same_double(a.x, b.x) && same_double(a.y, b.y) && same_double(a.z, b.z);
    }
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
    const char* operator()(Quaternion4) const { return "(dddd)"; }
};

// Straight to sd_bus_message_append_basic and the containers: sd_bus_message_append would
// parse a signature string for every value, which was a third of a PropertiesChanged signal's
// instructions (bench/floor.sh, callgrind over the running daemon).
template <typename T, std::size_t N>
int append_struct(sd_bus_message* m, const char* contents, char type, const std::array<T, N>& values) {
    int r = sd_bus_message_open_container(m, 'r', contents);
    for (const T& v : values)
        if (r >= 0) r = sd_bus_message_append_basic(m, type, &v);
    return r >= 0 ? sd_bus_message_close_container(m) : r;
}

struct Append {
    sd_bus_message* m;
    int operator()(double v) const { return sd_bus_message_append_basic(m, 'd', &v); }
    int operator()(bool v) const {
        const int as_int = v;  // D-Bus booleans are 32 bits
        return sd_bus_message_append_basic(m, 'b', &as_int);
    }
    int operator()(std::uint16_t v) const { return sd_bus_message_append_basic(m, 'q', &v); }
    int operator()(std::uint64_t v) const { return sd_bus_message_append_basic(m, 't', &v); }
    // Every string property passes here: D-Bus takes only well-formed UTF-8 (a Device= path,
    // a chip's words may hold any bytes), and one bad string fails the whole Get, GetAll or
    // PropertiesChanged. Checked first: the escaped copy is made only for text that needs it.
    int operator()(Text v) const {
        if (is_valid_utf8(v.value)) return sd_bus_message_append_basic(m, 's', v.value);
        const std::string shown = valid_utf8_text(v.value);
        return sd_bus_message_append_basic(m, 's', shown.c_str());
    }
    int operator()(Vector3 v) const { return append_struct(m, "ddd", 'd', std::array{v.x, v.y, v.z}); }
    int operator()(Counts3 v) const { return append_struct(m, "nnn", 'n', std::array{v.x, v.y, v.z}); }
    int operator()(Quaternion4 v) const { return append_struct(m, "dddd", 'd', std::array{v.w, v.x, v.y, v.z}); }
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

void changed_properties(const PublishedState& before, const PublishedState& after, std::vector<const Property*>& out) {
    for (const Property& property : kProperties) {
        if (property.change == Change::Announced && !same_value(property.value(before), property.value(after)))
            out.push_back(&property);
    }
}

}  // namespace magcald::service
