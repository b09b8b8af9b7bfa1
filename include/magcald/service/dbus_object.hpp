// The org.magcald.Magnetometer1 object: the sd-bus vtable (built from the property table in
// properties.hpp and the method table here), the methods, rate-limited PropertiesChanged,
// asynchronous ReadRaw replies, and the sender check for the writing methods. The daemon owns
// the data; this class only serves it.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/service/dbus_arguments.hpp"
#include "magcald/service/properties.hpp"
#include "magcald/service/published_state.hpp"
#include "magcald/service/raw_read_queue.hpp"
#include "magcald/service/read_raw_admission.hpp"
#include "magcald/service/sd_handles.hpp"
#include "magcald/service/signal_limiter.hpp"

#include <Eigen/Core>
#include <sys/types.h>

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

namespace magcald::service {

inline constexpr const char* kBusName = "org.magcald.Magnetometer1";
inline constexpr const char* kObjectPath = "/org/magcald/Magnetometer1";
inline constexpr const char* kInterface = "org.magcald.Magnetometer1";
// ReadRaw calls waiting at once are bounded by read_raw_admission.hpp: each keeps its message
// and a timer; the samples sit once in a 1000-sample ring.

// What the writing methods do; the daemon implements it. ParseError means the arguments
// are invalid (InvalidArgs, nothing changed); any other magcald::Error means it failed.
class CalibrationSink {
public:
    virtual ~CalibrationSink() = default;
    // A validated calibration from SetCalibration (its gain and chip are the sink's to set).
    virtual void set_calibration(const Calibration& cal) = 0;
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
    void set_signal_rate(double signal_rate_hz) { limiter_.set_rate(signal_rate_hz); }
    // Every raw reading (saturated ones too) feeds the pending ReadRaw calls.
    void on_raw_sample(const std::array<std::int16_t, 3>& raw);

    const PublishedState& state() const { return state_; }

    // The interface's introspection XML, produced by sd-bus from the real vtable on a
    // private peer connection, with a comment documenting each member. Throws if a member
    // is undocumented or a documented one is missing, so the docs cannot drift.
    static std::string introspection_xml();

private:
    struct PendingRead {
        DbusObject* owner = nullptr;
        RawReadQueue::Id id = 0;
        MessagePtr call;
        std::string sender;  // unique bus name
        EventSourcePtr timeout;
    };
    struct Method;  // a method's vtable entry and its documentation
    static std::span<const Method> methods();
    static const sd_bus_vtable* vtable();
    static std::map<std::string, std::string> member_docs();
    static int get_property(sd_bus* bus, const char* path, const char* interface, const char* property,
                            sd_bus_message* reply, void* userdata, sd_bus_error* error);
    static int method_get_sample(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_read_raw(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_reload_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int method_set_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error);
    static int on_signal_timer(sd_event_source* source, std::uint64_t usec, void* userdata);
    static int on_read_timeout(sd_event_source* source, std::uint64_t usec, void* userdata);
    // A caller that left the bus: its waiting ReadRaw calls are dropped at once.
    static int on_name_owner_changed(sd_bus_message* m, void* userdata, sd_bus_error* error);

    std::uint64_t now_usec() const;
    // The caller's user id as the bus vouches for it (0 and uid set), or an AccessDenied error.
    int caller_uid(sd_bus_message* m, sd_bus_error* error, uid_t& uid) const;
    int check_writer(sd_bus_message* m, sd_bus_error* error) const;
    void emit_changes();
    int start_read(sd_bus_message* m, sd_bus_error* error);
    int ask_identity(sd_bus_message* m, std::uint32_t count, const std::string& sender, sd_bus_error* error);
    static int on_identified(sd_bus_message* reply, void* userdata, sd_bus_error* error);
    ReadRawCaller remember(const std::string& sender, uid_t uid);
    int begin_read(sd_bus_message* m, std::uint32_t count, const ReadRawCaller& caller, sd_bus_error* error);
    void finish_read(RawReadQueue::Id id);
    void drop_read(RawReadQueue::Id id);

    sd_bus* bus_;
    sd_event* event_;
    CalibrationSink& sink_;
    PublishedState state_;
    PublishedState announced_;  // the values as last announced
    std::optional<gid_t> privileged_gid_;
    SlotPtr slot_;
    SlotPtr departures_;  // the NameOwnerChanged match
    SignalLimiter limiter_;
    EventSourcePtr signal_timer_;
    std::vector<const Property*> changed_;  // reused: no allocation per sample
    RawReadQueue queue_{kMaxReadRawCount};
    std::vector<RawReadQueue::Id> completed_;  // reused by on_raw_sample
    std::map<RawReadQueue::Id, PendingRead> pending_;
    ReadRawAdmission admission_;
    struct Identity {
        uid_t uid = 0;
        bool writer = false;
    };
    static constexpr std::size_t kMaxKnownCallers = 1024;
    std::unordered_map<std::string, Identity> identities_;  // by unique name (ask_identity)
    // A ReadRaw call held while the bus is asked who made it.
    struct Identifying {
        DbusObject* owner = nullptr;
        std::uint64_t key = 0;
        MessagePtr call;
        std::string sender;
        std::uint32_t count = 0;
        SlotPtr slot;   // the question in flight; dropped with the object, so no answer comes late
    };
    std::map<std::uint64_t, Identifying> identifying_;
    std::uint64_t next_identifying_ = 0;
};

}  // namespace magcald::service
