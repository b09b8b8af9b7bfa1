#include "magcald/service/sensor_proxy.hpp"

#include "magcald/core/error.hpp"
#include "magcald/service/callback_guard.hpp"
#include "magcald/service/log.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/core.h>
#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <string_view>

namespace magcald::service {
namespace {

// RAII for an sd_bus_error filled by a synchronous call.
struct CallError {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    CallError() = default;
    CallError(const CallError&) = delete;
    CallError& operator=(const CallError&) = delete;
    ~CallError() { sd_bus_error_free(&error); }
};

// One question to the bus about a name: its reply (null when it failed).
MessagePtr ask_bus(sd_bus* bus, const char* method, const std::string& name) {
    CallError error;
    sd_bus_message* raw = nullptr;
    const int r = sd_bus_call_method(bus, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus",
                                     method, &error.error, &raw, "s", name.c_str());
    MessagePtr reply(raw);
    if (r < 0) reply.reset();
    return reply;
}

std::optional<std::uint32_t> ask_bus_number(sd_bus* bus, const char* method, const std::string& name) {
    const MessagePtr reply = ask_bus(bus, method, name);
    std::uint32_t value = 0;
    if (!reply || sd_bus_message_read(reply.get(), "u", &value) <= 0) return std::nullopt;
    return value;
}

// Copied out before the reply goes (the text is the message's).
std::string ask_bus_text(sd_bus* bus, const char* method, const std::string& name) {
    const MessagePtr reply = ask_bus(bus, method, name);
    const char* text = nullptr;
    if (!reply || sd_bus_message_read(reply.get(), "s", &text) <= 0 || !text) return {};
    return text;
}

// The program's name when this process may see it (under the unit's ProtectProc=invisible
// another user's processes are hidden: then only its pid is known).
std::string program_of(std::uint32_t pid) {
    std::ifstream comm(fmt::format("/proc/{}/comm", pid));
    std::string name;
    if (!std::getline(comm, name) || name.empty()) return {};
    return name;
}

std::string user_name(std::uint32_t uid) {
    if (const passwd* user = ::getpwuid(static_cast<uid_t>(uid)); user && user->pw_name) return user->pw_name;
    return std::to_string(uid);
}

int send_compass_changed(sd_bus* bus, const char* path, const char* interface, const bool* has_compass,
                              const double* heading_deg) {
    sd_bus_message* raw = nullptr;
    int r = sd_bus_message_new_signal(bus, &raw, path, "org.freedesktop.DBus.Properties", "PropertiesChanged");
    const MessagePtr message(raw);
    if (r >= 0) r = sd_bus_message_append_basic(message.get(), 's', interface);
    if (r >= 0) r = sd_bus_message_open_container(message.get(), 'a', "{sv}");
    if (r >= 0 && has_compass) r = sd_bus_message_append(message.get(), "{sv}", "HasCompass", "b", *has_compass ? 1 : 0);
    if (r >= 0 && heading_deg) r = sd_bus_message_append(message.get(), "{sv}", "CompassHeading", "d", *heading_deg);
    if (r >= 0) r = sd_bus_message_close_container(message.get());
    if (r >= 0) r = sd_bus_message_append(message.get(), "as", 0);  // nothing invalidated
    if (r >= 0) r = sd_bus_send(bus, message.get(), nullptr);
    return r;
}

}  // namespace

CompassView compass_view(const PublishedState& state) {
    CompassView view;
    view.has_compass = state.state == SensorState::Running || state.state == SensorState::Disturbed ||
                       state.state == SensorState::Saturated;
    const double heading = state.sample.heading_deg;
    if (view.has_compass && state.sample.valid && std::isfinite(heading) && heading >= 0.0 && heading < 360.0)
        view.heading_deg = heading;
    return view;
}

SensorProxy::SensorProxy(sd_bus* bus, sd_event* event, const PublishedState& state, double signal_rate_hz)
    : bus_(bus), event_(event), current_(compass_view(state)), announced_(current_),
      sample_rate_hz_(state.sample_rate_hz), limiter_(signal_rate_hz) {}

std::unique_ptr<SensorProxy> SensorProxy::start(sd_bus* bus, sd_event* event, const PublishedState& state,
                                                double signal_rate_hz) {
    try {
        std::unique_ptr<SensorProxy> proxy(new SensorProxy(bus, event, state, signal_rate_hz));
        proxy->register_objects();
        if (const std::string refused = proxy->request_name(); !refused.empty()) {
            log(LogLevel::Error, "[Compat] SensorProxy=yes, but {}", refused);
            return nullptr;
        }
        log(LogLevel::Info, "serving the iio-sensor-proxy compass interface too: {} {} {} ([Compat] SensorProxy=yes)",
            kSensorProxyBusName, kCompassPath, kCompassInterface);
        return proxy;
    } catch (const std::exception& e) {
        log(LogLevel::Error, "[Compat] SensorProxy=yes, but the iio-sensor-proxy compass interface cannot be served: {}",
            e.what());
        return nullptr;
    }
}

SensorProxy::~SensorProxy() {
    // A name we own goes with us (a bus already lost answers at once with an error: fine).
    if (owns_name_) (void)sd_bus_release_name(bus_, kSensorProxyBusName);
}

void SensorProxy::register_objects() {
    // Static: sd-bus keeps pointers to the vtables for as long as they are registered.
    // UNPRIVILEGED for sd-bus (it would demand CAP_SYS_ADMIN otherwise): who may call what is
    // the bus policy's (magcald-sensorproxy.conf: the compass for geoclue and root only, as
    // iio-sensor-proxy's own policy has it; the main interface for everyone).
    // clang-format off
    static const sd_bus_vtable compass[] = {
        SD_BUS_VTABLE_START(0),
        SD_BUS_PROPERTY("HasCompass", "b", get_compass_property, 0, SD_BUS_VTABLE_PROPERTY_EMITS_CHANGE),
        SD_BUS_PROPERTY("CompassHeading", "d", get_compass_property, 0, SD_BUS_VTABLE_PROPERTY_EMITS_CHANGE),
        SD_BUS_METHOD("ClaimCompass", "", "", method_claim_compass, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_METHOD("ReleaseCompass", "", "", method_release_compass, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_VTABLE_END,
    };
    static const sd_bus_vtable main[] = {
        SD_BUS_VTABLE_START(0),
        SD_BUS_PROPERTY("HasAccelerometer", "b", get_main_property, 0, SD_BUS_VTABLE_PROPERTY_CONST),
        SD_BUS_PROPERTY("AccelerometerOrientation", "s", get_main_property, 0, SD_BUS_VTABLE_PROPERTY_CONST),
        SD_BUS_PROPERTY("HasAmbientLight", "b", get_main_property, 0, SD_BUS_VTABLE_PROPERTY_CONST),
        SD_BUS_PROPERTY("LightLevelUnit", "s", get_main_property, 0, SD_BUS_VTABLE_PROPERTY_CONST),
        SD_BUS_PROPERTY("LightLevel", "d", get_main_property, 0, SD_BUS_VTABLE_PROPERTY_CONST),
        SD_BUS_PROPERTY("HasProximity", "b", get_main_property, 0, SD_BUS_VTABLE_PROPERTY_CONST),
        SD_BUS_PROPERTY("ProximityNear", "b", get_main_property, 0, SD_BUS_VTABLE_PROPERTY_CONST),
        SD_BUS_METHOD("ClaimAccelerometer", "", "", method_no_op, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_METHOD("ReleaseAccelerometer", "", "", method_no_op, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_METHOD("ClaimLight", "", "", method_no_op, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_METHOD("ReleaseLight", "", "", method_no_op, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_METHOD("ClaimProximity", "", "", method_no_op, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_METHOD("ReleaseProximity", "", "", method_no_op, SD_BUS_VTABLE_UNPRIVILEGED),
        SD_BUS_VTABLE_END,
    };
    // clang-format on
    sd_bus_slot* slot = nullptr;
    int r = sd_bus_add_object_vtable(bus_, &slot, kCompassPath, kCompassInterface, compass, this);
    if (r < 0) throw Error(fmt::format("cannot register {}: {}", kCompassPath, std::strerror(-r)));
    compass_slot_.reset(slot);
    r = sd_bus_add_object_vtable(bus_, &slot, kSensorProxyPath, kSensorProxyInterface, main, this);
    if (r < 0) throw Error(fmt::format("cannot register {}: {}", kSensorProxyPath, std::strerror(-r)));
    main_slot_.reset(slot);
    // One match for every client that leaves, installed before any claim can come: a claimer
    // that leaves right after its call is seen leaving (the bus sends its NameOwnerChanged after
    // forwarding the call). A match per claimer (sd_bus_track) would be installed only after its
    // claim, and miss one that left meanwhile.
    r = sd_bus_match_signal(bus_, &slot, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus",
                            "NameOwnerChanged", on_name_owner_changed, this);
    if (r < 0) throw Error(fmt::format("cannot watch clients leaving the bus: {}", std::strerror(-r)));
    owner_watch_.reset(slot);
}

std::string name_refusal_words(int r, const std::function<std::string()>& owner, const std::string& user) {
    constexpr const char* kOnly = "magcald serves org.magcald.Magnetometer1 only, not the iio-sensor-proxy compass interface";
    if (r == -EEXIST)
        return fmt::format("{} is owned by another program: {}. {}: stop that program (the real iio-sensor-proxy: "
                           "systemctl disable --now iio-sensor-proxy) and reload magcald to serve it",
                           kSensorProxyBusName, owner(), kOnly);
    if (r == -EACCES || r == -EPERM)
        return fmt::format("the bus policy does not let user {} own {} (is magcald-sensorproxy.conf installed in "
                           "/usr/share/dbus-1/system.d?). {}",
                           user, kSensorProxyBusName, kOnly);
    return fmt::format("cannot own {}: {}. {}", kSensorProxyBusName, std::strerror(-r), kOnly);
}

std::string SensorProxy::request_name() {
    const int r = sd_bus_request_name(bus_, kSensorProxyBusName, 0);  // not queued: refused when owned
    if (r >= 0 || r == -EALREADY) {
        owns_name_ = true;
        return {};
    }
    return name_refusal_words(r, [this] { return describe_owner(); }, user_name(static_cast<std::uint32_t>(::geteuid())));
}

std::string SensorProxy::describe_owner() {
    const std::string unique = ask_bus_text(bus_, "GetNameOwner", kSensorProxyBusName);
    if (unique.empty()) return "(it left before it could be named)";
    const std::optional<std::uint32_t> pid = ask_bus_number(bus_, "GetConnectionUnixProcessID", unique);
    const std::optional<std::uint32_t> uid = ask_bus_number(bus_, "GetConnectionUnixUser", unique);
    const std::string program = pid ? program_of(*pid) : std::string();
    std::string words = (program.empty() ? std::string("a process") : program) + " (";
    if (pid) words += fmt::format("pid {}, ", *pid);
    if (uid) words += fmt::format("user {}, ", user_name(*uid));
    words += fmt::format("connection {})", unique);
    return words;
}

std::uint64_t SensorProxy::now_usec() const {
    std::uint64_t now = 0;
    if (sd_event_now(event_, CLOCK_MONOTONIC, &now) < 0) now = sys::monotonic_usec();
    return now;
}

int SensorProxy::get_compass_property(sd_bus*, const char*, const char*, const char* property, sd_bus_message* reply,
                                      void* userdata, sd_bus_error* error) {
    return guard_method(error, "Get", [&] {
        const CompassView& view = static_cast<SensorProxy*>(userdata)->current_;
        if (std::strcmp(property, "HasCompass") == 0)
            return sd_bus_message_append(reply, "b", view.has_compass ? 1 : 0);
        if (std::strcmp(property, "CompassHeading") == 0) return sd_bus_message_append(reply, "d", view.heading_deg);
        return sd_bus_error_setf(error, SD_BUS_ERROR_UNKNOWN_PROPERTY, "no property %s", property);
    });
}

// magcald has no accelerometer to offer for screen rotation, no light and no proximity sensor.
int SensorProxy::get_main_property(sd_bus*, const char*, const char*, const char* property, sd_bus_message* reply,
                                   void*, sd_bus_error* error) {
    return guard_method(error, "Get", [&] {
        const std::string_view name = property;
        if (name == "AccelerometerOrientation") return sd_bus_message_append(reply, "s", "undefined");
        if (name == "LightLevelUnit") return sd_bus_message_append(reply, "s", "lux");
        if (name == "LightLevel") return sd_bus_message_append(reply, "d", 0.0);
        if (name == "HasAccelerometer" || name == "HasAmbientLight" || name == "HasProximity" ||
            name == "ProximityNear")
            return sd_bus_message_append(reply, "b", 0);
        return sd_bus_error_setf(error, SD_BUS_ERROR_UNKNOWN_PROPERTY, "no property %s", property);
    });
}

// As iio-sensor-proxy: claiming a sensor that is not there succeeds (its readings would come
// once it appears; here it never does).
int SensorProxy::method_no_op(sd_bus_message* m, void*, sd_bus_error* error) {
    return guard_call(m, error, sd_bus_message_get_member(m), [&] { return sd_bus_reply_method_return(m, ""); });
}

int SensorProxy::method_claim_compass(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    return guard_call(m, error, "ClaimCompass", [&] { return static_cast<SensorProxy*>(userdata)->claim(m, error); });
}

int SensorProxy::method_release_compass(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    return guard_call(m, error, "ReleaseCompass",
                      [&] { return static_cast<SensorProxy*>(userdata)->release(m, error); });
}

int SensorProxy::claim(sd_bus_message* m, sd_bus_error* error) {
    const char* sender = sd_bus_message_get_sender(m);
    if (!sender) return sd_bus_error_set(error, SD_BUS_ERROR_ACCESS_DENIED, "ClaimCompass needs a caller on a bus");
    if (!claimants_.contains(sender)) {
        if (claimants_.size() >= kMaxCompassClaims)
            return sd_bus_error_setf(error, SD_BUS_ERROR_LIMITS_EXCEEDED,
                                     "%zu clients claim the compass already (at most %zu at once): release a claim "
                                     "or try again later",
                                     claimants_.size(), kMaxCompassClaims);
        claimants_.emplace(sender);
        log(LogLevel::Debug, "compass claimed by {} ({} claims)", sender, claimants_.size());
    }
    return sd_bus_reply_method_return(m, "");
}

int SensorProxy::release(sd_bus_message* m, sd_bus_error* error) {
    const char* sender = sd_bus_message_get_sender(m);
    if (!sender) return sd_bus_error_set(error, SD_BUS_ERROR_ACCESS_DENIED, "ReleaseCompass needs a caller on a bus");
    if (claimants_.erase(sender) > 0) log(LogLevel::Debug, "compass released by {} ({} claims)", sender, claimants_.size());
    return sd_bus_reply_method_return(m, "");
}

int SensorProxy::on_name_owner_changed(sd_bus_message* m, void* userdata, sd_bus_error*) {
    return guard_event("a client leaving the bus", [&] {
        auto* self = static_cast<SensorProxy*>(userdata);
        const char* name = nullptr;
        const char* old_owner = nullptr;
        const char* new_owner = nullptr;
        if (sd_bus_message_read(m, "sss", &name, &old_owner, &new_owner) < 0 || !name || !new_owner) return;
        if (*new_owner != '\0' || self->claimants_.erase(name) == 0) return;
        log(LogLevel::Debug, "{} left the bus: its compass claim is released ({} claims)", name,
            self->claimants_.size());
    });
}

bool SensorProxy::change_pending() const {
    return current_ != announced_;
}

void SensorProxy::publish(const PublishedState& state) {
    current_ = compass_view(state);
    sample_rate_hz_ = state.sample_rate_hz;
    schedule();
}

void SensorProxy::schedule() {
    if (signal_timer_ || !change_pending()) return;  // a scheduled signal carries the newest values
    const std::uint64_t now = now_usec();
    const std::uint64_t due = limiter_.earliest_signal(now);
    if (due == now) {
        emit();
        return;
    }
    // Late by up to a sample period (or half the interval): the wake-up is then the sample
    // tick's, as for the main object's signals.
    sd_event_source* source = nullptr;
    const int r = sd_event_add_time(event_, &source, CLOCK_MONOTONIC, due, limiter_.timer_slack_usec(sample_rate_hz_),
                                    on_signal_timer, this);
    if (r < 0) {
        log(LogLevel::Warning, "cannot schedule the compass's PropertiesChanged: {}", std::strerror(-r));
        return;
    }
    signal_timer_.reset(source);
}

int SensorProxy::on_signal_timer(sd_event_source*, std::uint64_t, void* userdata) {
    return guard_event("the compass's PropertiesChanged", [&] {
        auto* self = static_cast<SensorProxy*>(userdata);
        self->signal_timer_.reset();
        self->emit();
    });
}

void SensorProxy::emit() {
    if (!change_pending()) return;
    const bool has_changed = current_.has_compass != announced_.has_compass;
    const bool heading_changed = current_.heading_deg != announced_.heading_deg;
    const int r = send_compass_changed(bus_, kCompassPath, kCompassInterface,
                                            has_changed ? &current_.has_compass : nullptr,
                                            heading_changed ? &current_.heading_deg : nullptr);
    if (r < 0) log(LogLevel::Warning, "cannot emit the compass's PropertiesChanged: {}", std::strerror(-r));
    announced_ = current_;
    limiter_.signalled(now_usec());
}

}  // namespace magcald::service
