// The org.magcald.Magnetometer1 object: the sd-bus vtable, property getters, the methods,
// rate-limited PropertiesChanged, asynchronous ReadRaw replies, and the sender check for
// the writing methods. The daemon owns the data; this class only serves it.
#pragma once

#include "magcald/service/compass.hpp"
#include "magcald/service/sd_handles.hpp"

#include <Eigen/Core>
#include <sys/types.h>

#include <array>
#include <cstdint>
#include <list>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace magcald::service {

inline constexpr const char* kBusName = "org.magcald.Magnetometer1";
inline constexpr const char* kObjectPath = "/org/magcald/Magnetometer1";
inline constexpr const char* kInterface = "org.magcald.Magnetometer1";
// Group whose members (besides root) may call SetCalibration and ReloadCalibration.
inline constexpr const char* kPrivilegedGroup = "magcald";
// ReadRaw bounds: at most this many samples, and at most this long at the current rate.
inline constexpr std::uint32_t kMaxReadRawCount = 1000;
inline constexpr double kMaxReadRawSeconds = 60.0;

// Everything the properties and GetSample show, as one value (so a snapshot is atomic).
struct PublishedState {
    CompassSample sample;
    std::string state = "starting";  // starting running no-device device-error saturated
    std::string state_detail;        // words for a non-running state (e.g. which chip was found)
    double declination_deg = 0.0;
    double sample_rate_hz = 0.0;
    bool calibrated = false;
    std::string calibration_method = "identity";
    std::uint64_t calibration_time_usec = 0;
    std::string chip;                // const on the bus
    std::string device;              // const on the bus
    std::uint16_t address = 0;       // const on the bus
};

// What the writing methods do; the daemon implements it. ParseError means the arguments
// are invalid (InvalidArgs, nothing changed); any other magcald::Error means it failed.
class CalibrationSink {
public:
    virtual ~CalibrationSink() = default;
    virtual void set_calibration(const Eigen::Matrix3d& matrix, const Eigen::Vector3d& offset_ut,
                                 const std::string& method) = 0;
    virtual void reload_calibration() = 0;
};

class DbusObject {
public:
    // Registers the object on `bus`; timers for signals and ReadRaw go on `event`.
    DbusObject(sd_bus* bus, sd_event* event, CalibrationSink& sink, PublishedState initial,
               double signal_rate_hz, std::optional<gid_t> privileged_gid);
    ~DbusObject();
    DbusObject(const DbusObject&) = delete;
    DbusObject& operator=(const DbusObject&) = delete;

    // New values: changed properties are announced, at most signal_rate_hz signals a second.
    void publish(const PublishedState& state);
    void set_signal_rate(double signal_rate_hz);
    // Every raw reading (saturated ones too) feeds the pending ReadRaw calls.
    void on_raw_sample(const std::array<std::int16_t, 3>& raw);

    const PublishedState& state() const { return state_; }

    // The interface's introspection XML, produced by sd-bus from the real vtable on a
    // private peer connection, with a comment documenting each member. Throws if a member
    // is undocumented or a documented one is missing, so the docs cannot drift.
    static std::string introspection_xml();

private:
    static const sd_bus_vtable* vtable();
    static const std::map<std::string, std::string>& member_docs();

    struct PendingRead {
        DbusObject* owner = nullptr;
        MessagePtr call;
        std::uint32_t count = 0;
        std::vector<std::array<std::int16_t, 3>> samples;
        EventSourcePtr timeout;
    };

    static int get_property(sd_bus* bus, const char* path, const char* interface, const char* property,
                            sd_bus_message* reply, void* userdata, sd_bus_error* error);
    static int method_get_sample(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_read_raw(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_reload_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_set_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int on_signal_timer(sd_event_source* source, std::uint64_t usec, void* userdata);
    static int on_read_timeout(sd_event_source* source, std::uint64_t usec, void* userdata);

    int check_writer(sd_bus_message* m, sd_bus_error* error) const;
    void emit_changes();
    void finish_read(std::list<PendingRead>::iterator read);

    sd_bus* bus_;
    sd_event* event_;
    CalibrationSink& sink_;
    PublishedState state_;
    std::optional<gid_t> privileged_gid_;
    SlotPtr slot_;
    double signal_interval_usec_ = 100000;
    std::uint64_t last_signal_usec_ = 0;  // CLOCK_MONOTONIC of the last PropertiesChanged
    std::vector<std::string> announced_;  // values as last announced, one per changing property
    EventSourcePtr signal_timer_;
    std::list<PendingRead> pending_reads_;
};

// The gid of kPrivilegedGroup, nullopt when the group does not exist on this system.
std::optional<gid_t> privileged_group_id();

}  // namespace magcald::service
