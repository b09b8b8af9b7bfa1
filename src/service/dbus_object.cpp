#include "magcald/service/dbus_object.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/core/error.hpp"
#include "magcald/service/callback_guard.hpp"
#include "magcald/service/dbus_arguments.hpp"
#include "magcald/core/ini.hpp"
#include "magcald/core/text.hpp"
#include "magcald/service/access.hpp"
#include "magcald/service/log.hpp"
#include "magcald/service/properties.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/format.h>
#include <sys/socket.h>
#include <systemd/sd-id128.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <exception>
#include <map>
#include <set>
#include <string_view>

namespace magcald::service {
namespace {

constexpr const char* kTimeoutError = "org.magcald.Magnetometer1.Error.Timeout";

// The signal sd_bus_emit_properties_changed_strv would send (every changed property with its
// value, no invalidated ones: all of them are EMITS_CHANGE), built straight from the property
// table: sd-bus's own looks each name up in the object tree and calls its getter, about 51 000
// instructions a signal, a third of all the daemon ran at 75 Hz (bench/floor.sh).
int send_properties_changed(sd_bus* bus, const std::vector<const Property*>& changed, const PublishedState& state) {
    sd_bus_message* raw = nullptr;
    int r = sd_bus_message_new_signal(bus, &raw, kObjectPath, "org.freedesktop.DBus.Properties", "PropertiesChanged");
    MessagePtr message(raw);
    if (r >= 0) r = sd_bus_message_append_basic(message.get(), 's', kInterface);
    if (r >= 0) r = sd_bus_message_open_container(message.get(), 'a', "{sv}");
    for (const Property* property : changed) {
        if (r < 0) break;
        const PropertyValue value = property->value(state);
        r = sd_bus_message_open_container(message.get(), 'e', "sv");
        if (r >= 0) r = sd_bus_message_append_basic(message.get(), 's', property->name);
        if (r >= 0) r = sd_bus_message_open_container(message.get(), 'v', dbus_signature(value));
        if (r >= 0) r = append_value(message.get(), value);
        if (r >= 0) r = sd_bus_message_close_container(message.get());
        if (r >= 0) r = sd_bus_message_close_container(message.get());
    }
    if (r >= 0) r = sd_bus_message_close_container(message.get());
    if (r >= 0) r = sd_bus_message_append(message.get(), "as", 0);  // nothing invalidated
    if (r >= 0) r = sd_bus_send(bus, message.get(), nullptr);
    return r;
}

}  // namespace

// A method of the interface: its vtable entry and its documentation, side by side.
struct DbusObject::Method {
    sd_bus_vtable entry;
    const char* doc;
};

// clang-format off
// Methods are UNPRIVILEGED for sd-bus (it would demand CAP_SYS_ADMIN otherwise): reads are
// open, and the writing methods do their own root-or-group check (check_writer) on top of the
// bus policy.
std::span<const DbusObject::Method> DbusObject::methods() {
    static const std::array<Method, 4> kMethods{{
    {SD_BUS_METHOD_WITH_ARGS("GetSample", SD_BUS_NO_ARGS,
                             SD_BUS_RESULT("(ddd)", field, "d", heading, "d", true_heading, "t", timestamp_usec),
                             DbusObject::method_get_sample, SD_BUS_VTABLE_UNPRIVILEGED),
     "One atomic snapshot: the calibrated body field (uT), heading, true heading, timestamp (CLOCK_REALTIME, "
     "usec). NaN values while there is no valid sample."},
    {SD_BUS_METHOD_WITH_ARGS("ReadRaw", SD_BUS_ARGS("u", count), SD_BUS_RESULT("a(nnn)", samples),
                             DbusObject::method_read_raw, SD_BUS_VTABLE_UNPRIVILEGED),
     "Replies once COUNT (1..1000, at most 60 s of samples at SampleRate) fresh raw samples X Y Z are read; "
     "error org.magcald.Magnetometer1.Error.Timeout if they do not come in time."},
    {SD_BUS_METHOD_WITH_ARGS("ReloadCalibration", SD_BUS_NO_ARGS, SD_BUS_NO_RESULT,
                             DbusObject::method_reload_calibration, SD_BUS_VTABLE_UNPRIVILEGED),
     "Re-reads the calibration file; a bad file is refused with the reason and the old calibration kept. Root "
     "or group magcald only."},
    {SD_BUS_METHOD_WITH_ARGS("SetCalibration",
                             SD_BUS_ARGS("ad", matrix, "ad", offset, "s", method, "a{sv}", details),
                             SD_BUS_NO_RESULT, DbusObject::method_set_calibration, SD_BUS_VTABLE_UNPRIVILEGED),
     "Validates MATRIX (9 finite numbers, row-major, invertible, plausible, not a reflection), OFFSET (3 finite "
     "numbers, uT, raw space), METHOD (a method name; identity only with the identity matrix and a zero offset, "
     "and then Calibrated is false) and DETAILS (further keys of the calibration file by name: Date, "
     "FieldSpreadPercent, ExpectedHeadingErrorDeg, ... as d, s, u, i or ad; Gain and Chip are the daemon's), "
     "keeps the previous file as .bak, writes the new one atomically and applies it at once; InvalidArgs with "
     "the reason and nothing changed otherwise. Root or group magcald only."},
    }};
    return kMethods;
}
// clang-format on

// The vtable: the property table's rows, then the methods. Built once; sd-bus keeps a
// pointer to it for as long as the object is registered.
const sd_bus_vtable* DbusObject::vtable() {
    static const std::vector<sd_bus_vtable> table = [] {
        std::vector<sd_bus_vtable> v;
        v.push_back(SD_BUS_VTABLE_START(0));
        const PublishedState example;
        for (const Property& p : properties()) {
            const std::uint64_t flags = p.change == Change::Announced ? SD_BUS_VTABLE_PROPERTY_EMITS_CHANGE
                                                                      : SD_BUS_VTABLE_PROPERTY_CONST;
            v.push_back(SD_BUS_PROPERTY(p.name, dbus_signature(p.value(example)), get_property, 0, flags));
        }
        for (const Method& method : methods()) v.push_back(method.entry);
        v.push_back(SD_BUS_VTABLE_END);
        return v;
    }();
    return table.data();
}

// One line of documentation per member, from the two tables; introspection_xml() puts them
// into the XML.
std::map<std::string, std::string> DbusObject::member_docs() {
    std::map<std::string, std::string> docs;
    for (const Property& p : properties()) docs.emplace(p.name, p.doc);
    for (const Method& m : methods()) docs.emplace(m.entry.x.method.member, m.doc);
    return docs;
}

DbusObject::DbusObject(sd_bus* bus, sd_event* event, CalibrationSink& sink, PublishedState initial,
                       double signal_rate_hz, std::optional<gid_t> privileged_gid)
    : bus_(bus), event_(event), sink_(sink), state_(std::move(initial)), announced_(state_),
      privileged_gid_(privileged_gid), limiter_(signal_rate_hz) {
    sd_bus_slot* slot = nullptr;
    int r = sd_bus_add_object_vtable(bus_, &slot, kObjectPath, kInterface, vtable(), this);
    if (r < 0) throw Error(fmt::format("cannot register {} on the bus: {}", kObjectPath, std::strerror(-r)));
    slot_.reset(slot);
    // One match for every caller that leaves, installed before any call can come (the bus sends
    // a caller's NameOwnerChanged after forwarding its calls, so none is missed). A track per
    // caller (sd_bus_track_add_name) asked the bus synchronously whether the name still existed:
    // a round trip for each new caller that held up the loop while a flood piled into our read
    // queue (2,900 messages, 3 MB), and a match rule each against the bus's limit.
    r = sd_bus_match_signal(bus_, &slot, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus",
                            "NameOwnerChanged", on_name_owner_changed, this);
    if (r < 0) throw Error(fmt::format("cannot watch ReadRaw callers leaving the bus: {}", std::strerror(-r)));
    departures_.reset(slot);
}

DbusObject::~DbusObject() = default;

std::uint64_t DbusObject::now_usec() const {
    std::uint64_t now = 0;
    // sd-event's cached time of this loop iteration; the clock itself if the loop is not running.
    if (sd_event_now(event_, CLOCK_MONOTONIC, &now) < 0) now = sys::monotonic_usec();
    return now;
}

void DbusObject::publish(const PublishedState& state) {
    state_ = state;
    if (signal_timer_) return;  // a signal is already scheduled; it will carry these values
    const std::uint64_t now = now_usec();
    const std::uint64_t due = limiter_.earliest_signal(now);
    if (due == now) {
        emit_changes();
        return;
    }
    changed_.clear();
    changed_properties(announced_, state_, changed_);
    if (changed_.empty()) return;
    sd_event_source* source = nullptr;
    // Late by up to a sample period: the wake-up is the next sample tick's (timer_slack_usec).
    const int r = sd_event_add_time(event_, &source, CLOCK_MONOTONIC, due, limiter_.timer_slack_usec(state_.sample_rate_hz),
                                    on_signal_timer, this);
    if (r < 0) {
        log(LogLevel::Warning, "cannot schedule PropertiesChanged: {}", std::strerror(-r));
        return;
    }
    signal_timer_.reset(source);
}

int DbusObject::on_signal_timer(sd_event_source*, std::uint64_t, void* userdata) {
    return guard_event("PropertiesChanged", [&] {
        auto* self = static_cast<DbusObject*>(userdata);
        self->signal_timer_.reset();
        self->emit_changes();
    });
}

void DbusObject::emit_changes() {
    changed_.clear();
    changed_properties(announced_, state_, changed_);
    if (changed_.empty()) return;
    const int r = send_properties_changed(bus_, changed_, state_);
    if (r < 0) log(LogLevel::Warning, "cannot emit PropertiesChanged: {}", std::strerror(-r));
    announced_ = state_;
    limiter_.signalled(now_usec());
}

int DbusObject::get_property(sd_bus*, const char*, const char*, const char* property, sd_bus_message* reply,
                             void* userdata, sd_bus_error* error) {
    return guard_method(error, "Get", [&] {
        const Property* p = find_property(property);
        if (!p) return sd_bus_error_setf(error, SD_BUS_ERROR_UNKNOWN_PROPERTY, "no property %s", property);
        return append_value(reply, p->value(static_cast<DbusObject*>(userdata)->state_));
    });
}

int DbusObject::method_get_sample(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    return guard_call(m, error, "GetSample", [&] {
        const CompassSample& s = static_cast<DbusObject*>(userdata)->state_.sample;
        return sd_bus_reply_method_return(m, "(ddd)ddt", s.field_ut.x(), s.field_ut.y(), s.field_ut.z(),
                                          s.heading_deg, s.true_heading_deg, s.timestamp_usec);
    });
}

int DbusObject::method_read_raw(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    return guard_call(m, error, "ReadRaw", [&] { return static_cast<DbusObject*>(userdata)->start_read(m, error); });
}

int DbusObject::start_read(sd_bus_message* m, sd_bus_error* error) {
    std::uint32_t count = 0;
    const int r = sd_bus_message_read(m, "u", &count);
    if (r < 0) return r;
    if (const auto refusal = read_raw_count_refusal(count, state_.sample_rate_hz))
        return sd_bus_error_set(error, SD_BUS_ERROR_INVALID_ARGS, refusal->c_str());
    const char* sender = sd_bus_message_get_sender(m);
    if (!sender) return sd_bus_error_set(error, SD_BUS_ERROR_ACCESS_DENIED, "ReadRaw needs a caller on a bus");
    // Past the bounds that need no identity the call costs no question to the bus.
    if (const auto refusal = admission_.refusal_by_name(sender))
        return sd_bus_error_set(error, SD_BUS_ERROR_LIMITS_EXCEEDED, refusal->c_str());
    if (const auto known = identities_.find(sender); known != identities_.end())
        return begin_read(m, count, ReadRawCaller{sender, known->second.uid, known->second.writer}, error);
    return ask_identity(m, count, sender, error);
}

// Who calls: its uid is a question to the bus (GetConnectionUnixUser), asked asynchronously
// with the call held until the answer (a synchronous question let a flood's calls pile up in
// our queue while it waited: 7 MB for 100 connections of 128 calls), and its groups a look in
// the user database. Both are kept per unique name, which is one connection of one user for
// its whole life and never given again: each connection is asked once. The questions in flight
// are bounded as the waiting calls are (4 a caller, 64 in all), and so is the cache (when full
// it starts again).
int DbusObject::ask_identity(sd_bus_message* m, std::uint32_t count, const std::string& sender,
                             sd_bus_error* error) {
    std::uint32_t of_sender = 0;
    for (const auto& [key, asked] : identifying_) of_sender += asked.sender == sender ? 1 : 0;
    if (identifying_.size() >= kMaxPendingReadRaw || of_sender >= kMaxPendingReadRawPerCaller)
        return sd_bus_error_setf(error, SD_BUS_ERROR_LIMITS_EXCEEDED,
                                 "%zu ReadRaw callers are being identified already (at most %u, %u a caller): "
                                 "try again shortly",
                                 identifying_.size(), kMaxPendingReadRaw, kMaxPendingReadRawPerCaller);
    const std::uint64_t key = next_identifying_++;
    Identifying& asked = identifying_[key];
    asked.owner = this;
    asked.key = key;
    asked.call = ref_message(m);
    asked.sender = sender;
    asked.count = count;
    sd_bus_slot* slot = nullptr;
    const int r = sd_bus_call_method_async(bus_, &slot, "org.freedesktop.DBus", "/org/freedesktop/DBus",
                                           "org.freedesktop.DBus", "GetConnectionUnixUser", on_identified, &asked,
                                           "s", sender.c_str());
    if (r < 0) {
        identifying_.erase(key);
        return sd_bus_error_setf(error, SD_BUS_ERROR_ACCESS_DENIED, "cannot identify the caller: %s",
                                 std::strerror(-r));
    }
    asked.slot.reset(slot);
    return 1;  // replied later, from on_identified
}

int DbusObject::on_identified(sd_bus_message* reply, void* userdata, sd_bus_error*) {
    return guard_event("identifying a ReadRaw caller", [&] {
        auto* asked = static_cast<Identifying*>(userdata);
        DbusObject* self = asked->owner;
        // Out of the table first (its slot is this callback's, kept alive by sd-bus meanwhile).
        const MessagePtr call = std::move(asked->call);
        const std::string sender = asked->sender;
        const std::uint32_t count = asked->count;
        self->identifying_.erase(asked->key);
        sd_bus_error error = SD_BUS_ERROR_NULL;
        std::uint32_t uid = 0;
        int r = 0;
        if (const sd_bus_error* failed = sd_bus_message_get_error(reply)) {
            r = sd_bus_error_setf(&error, SD_BUS_ERROR_ACCESS_DENIED, "cannot identify the caller: %s",
                                  failed->message ? failed->message : failed->name);
        } else if (sd_bus_message_read(reply, "u", &uid) < 0) {
            r = sd_bus_error_set(&error, SD_BUS_ERROR_ACCESS_DENIED, "cannot tell the caller's user id");
        } else {
            // Caught here, not only by guard_event: the held call must still get its reply.
            try {
                r = self->begin_read(call.get(), count, self->remember(sender, static_cast<uid_t>(uid)), &error);
            } catch (const std::exception& e) {
                sd_bus_error_free(&error);
                r = sd_bus_error_setf(&error, SD_BUS_ERROR_FAILED, "ReadRaw failed: %s", e.what());
            }
        }
        if (r < 0) {
            if (sd_bus_error_is_set(&error))
                sd_bus_reply_method_error(call.get(), &error);
            else
                sd_bus_reply_method_errno(call.get(), r, nullptr);
        }
        sd_bus_error_free(&error);
    });
}

ReadRawCaller DbusObject::remember(const std::string& sender, uid_t uid) {
    ReadRawCaller caller{sender, uid, may_write(uid, group_ids_of_user(uid), privileged_gid_)};
    if (identities_.size() >= kMaxKnownCallers) identities_.clear();
    identities_.insert_or_assign(sender, Identity{caller.uid, caller.writer});
    return caller;
}

// An identified caller's call: admitted (its read waits for the samples) or refused.
int DbusObject::begin_read(sd_bus_message* m, std::uint32_t count, const ReadRawCaller& caller,
                           sd_bus_error* error) {
    if (const auto refusal = admission_.refusal(caller))
        return sd_bus_error_set(error, SD_BUS_ERROR_LIMITS_EXCEEDED, refusal->c_str());

    const std::uint64_t timeout_usec = read_raw_timeout_usec(count, state_.sample_rate_hz);
    const RawReadQueue::Id id = queue_.start(count);
    PendingRead& read = pending_[id];
    read.owner = this;
    read.id = id;
    read.call = ref_message(m);
    read.sender = caller.name;
    sd_event_source* source = nullptr;
    const int r =
        sd_event_add_time_relative(event_, &source, CLOCK_MONOTONIC, timeout_usec, 10000, on_read_timeout, &read);
    if (r < 0) {
        queue_.cancel(id);
        pending_.erase(id);
        return r;
    }
    read.timeout.reset(source);
    admission_.admit(caller);
    return 1;  // replied later, from on_raw_sample or on_read_timeout
}

int DbusObject::on_name_owner_changed(sd_bus_message* m, void* userdata, sd_bus_error*) {
    return guard_event("dropping a departed caller's ReadRaw calls", [&] {
        auto* self = static_cast<DbusObject*>(userdata);
        const char* name = nullptr;
        const char* old_owner = nullptr;
        const char* new_owner = nullptr;
        if (sd_bus_message_read(m, "sss", &name, &old_owner, &new_owner) < 0 || !name || !new_owner) return;
        if (*new_owner != '\0') return;  // a name changed hands; its connection is still here
        std::vector<RawReadQueue::Id> ids;
        for (const auto& [id, read] : self->pending_)
            if (read.sender == name) ids.push_back(id);
        for (RawReadQueue::Id id : ids) self->drop_read(id);
    });
}

void DbusObject::drop_read(RawReadQueue::Id id) {
    const auto read = pending_.find(id);
    if (read == pending_.end()) return;
    const std::string sender = read->second.sender;
    admission_.release(sender);
    queue_.cancel(id);
    pending_.erase(read);  // also drops its timer source
}

void DbusObject::on_raw_sample(const std::array<std::int16_t, 3>& raw) {
    completed_.clear();
    queue_.push(raw, completed_);
    for (RawReadQueue::Id id : completed_) finish_read(id);
}

void DbusObject::finish_read(RawReadQueue::Id id) {
    const auto read = pending_.find(id);
    if (read == pending_.end()) return;
    sd_bus_message* reply_raw = nullptr;
    int r = sd_bus_message_new_method_return(read->second.call.get(), &reply_raw);
    MessagePtr reply(reply_raw);
    if (r >= 0) r = sd_bus_message_open_container(reply.get(), 'a', "(nnn)");
    for (const auto& s : queue_.samples(id)) {
        if (r < 0) break;
        r = sd_bus_message_append(reply.get(), "(nnn)", s[0], s[1], s[2]);
    }
    if (r >= 0) r = sd_bus_message_close_container(reply.get());
    if (r >= 0) r = sd_bus_send(bus_, reply.get(), nullptr);
    if (r < 0) log(LogLevel::Warning, "cannot reply to ReadRaw: {}", std::strerror(-r));
    drop_read(id);
}

int DbusObject::on_read_timeout(sd_event_source*, std::uint64_t, void* userdata) {
    return guard_event("ReadRaw timeout", [&] {
        auto* read = static_cast<PendingRead*>(userdata);
        DbusObject* self = read->owner;
        const std::string message = fmt::format(
            "got {} of {} raw samples in time; State is {}{}{}", self->queue_.received(read->id),
            self->queue_.wanted(read->id), state_name(self->state_.state),
            self->state_.state_detail.empty() ? "" : ": ", self->state_.state_detail);
        // StateDetail may carry any bytes (a device path): the reply's text is made UTF-8.
        const int r = sd_bus_reply_method_errorf(read->call.get(), kTimeoutError, "%s", valid_utf8_text(message).c_str());
        if (r < 0) log(LogLevel::Warning, "cannot reply to ReadRaw (timeout): {}", std::strerror(-r));
        self->drop_read(read->id);
    });
}

int DbusObject::caller_uid(sd_bus_message* m, sd_bus_error* error, uid_t& uid) const {
    sd_bus_creds* raw_creds = nullptr;
    // Only what the bus itself vouches for: the caller's user id (dbus-daemon reads it from
    // the socket). Its groups come from the user database, as the bus policy's group rules do,
    // never from /proc (a process can change or exit between the call and a look there).
    const int r = sd_bus_query_sender_creds(m, SD_BUS_CREDS_UID | SD_BUS_CREDS_EUID, &raw_creds);
    if (r < 0)
        return sd_bus_error_setf(error, SD_BUS_ERROR_ACCESS_DENIED, "cannot identify the caller: %s",
                                 std::strerror(-r));
    CredsPtr creds(raw_creds);
    if (sd_bus_creds_get_euid(creds.get(), &uid) < 0 && sd_bus_creds_get_uid(creds.get(), &uid) < 0)
        return sd_bus_error_set(error, SD_BUS_ERROR_ACCESS_DENIED, "cannot tell the caller's user id");
    return 0;
}

int DbusObject::check_writer(sd_bus_message* m, sd_bus_error* error) const {
    uid_t uid = 0;
    if (const int r = caller_uid(m, error, uid); r < 0) return r;
    if (may_write(uid, group_ids_of_user(uid), privileged_gid_)) return 0;
    return sd_bus_error_setf(error, SD_BUS_ERROR_ACCESS_DENIED,
                             "only root and members of group %s may change the calibration (caller uid %u)",
                             kPrivilegedGroup, static_cast<unsigned>(uid));
}

int DbusObject::method_reload_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    return guard_call(m, error, "ReloadCalibration", [&] {
        auto* self = static_cast<DbusObject*>(userdata);
        if (int r = self->check_writer(m, error); r < 0) return r;
        try {
            self->sink_.reload_calibration();
        } catch (const ParseError& e) {
            // A bad file is not a bad argument: the call itself was fine.
            return sd_bus_error_setf(error, SD_BUS_ERROR_FAILED, "%s", e.what());
        }
        return sd_bus_reply_method_return(m, "");
    });
}

int DbusObject::method_set_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    return guard_call(m, error, "SetCalibration", [&] {
        auto* self = static_cast<DbusObject*>(userdata);
        if (int r = self->check_writer(m, error); r < 0) return r;
        SetCalibrationArguments args;
        if (int r = read_set_calibration_arguments(m, args, error); r < 0) return r;
        // ParseError (InvalidArgs) names what is wrong; nothing has changed then.
        const Calibration cal = calibration_from_parts(args.matrix, args.offset_ut, args.method, args.keys);
        self->sink_.set_calibration(cal);
        return sd_bus_reply_method_return(m, "");
    });
}

namespace {

// A CalibrationSink for the introspection run: no method is ever called there.
class NoCalibration final : public CalibrationSink {
public:
    void set_calibration(const Calibration&) override { throw Error("introspection only"); }
    void reload_calibration() override { throw Error("introspection only"); }
};

BusPtr peer_bus(int fd, bool server) {
    sd_bus* raw = nullptr;
    int r = sd_bus_new(&raw);
    BusPtr bus(raw);
    if (r >= 0) r = sd_bus_set_fd(bus.get(), fd, fd);
    if (r >= 0 && server) {
        sd_id128_t id{};
        r = sd_id128_randomize(&id);
        if (r >= 0) r = sd_bus_set_server(bus.get(), 1, id);
        if (r >= 0) r = sd_bus_set_anonymous(bus.get(), 1);
    }
    if (r >= 0) r = sd_bus_start(bus.get());
    if (r < 0) throw Error(fmt::format("cannot start a private peer bus: {}", std::strerror(-r)));
    return bus;
}

struct IntrospectResult {
    std::string xml;
    std::string error;
};

int on_introspect_reply(sd_bus_message* reply, void* userdata, sd_bus_error*) {
    auto* result = static_cast<IntrospectResult*>(userdata);
    const sd_bus_error* err = sd_bus_message_get_error(reply);
    const char* text = nullptr;
    if (err) {
        result->error = err->message ? err->message : err->name;
    } else if (sd_bus_message_read(reply, "s", &text) >= 0) {
        result->xml = text;
    } else {
        result->error = "unreadable Introspect reply";
    }
    sd_event_exit(sd_bus_get_event(sd_bus_message_get_bus(reply)), 0);
    return 0;
}

// Cuts our interface out of the full node (which also lists Peer, Introspectable and
// Properties) and puts a documentation comment before each member.
std::string document_interface(const std::string& node_xml, const std::map<std::string, std::string>& docs) {
    const std::string open_tag = fmt::format("<interface name=\"{}\">", kInterface);
    const auto begin = node_xml.find(open_tag);
    const auto end = node_xml.find("</interface>", begin);
    if (begin == std::string::npos || end == std::string::npos)
        throw Error(fmt::format("introspection lacks interface {}", kInterface));
    // Appended, not " " + substr(): g++ 12 at -O3 sees a false -Wrestrict overlap in operator+.
    std::string body(1, ' ');
    body.append(node_xml, begin, end + std::strlen("</interface>") - begin);

    std::set<std::string> documented;
    std::string out;
    std::size_t pos = 0;
    while (pos < body.size()) {
        auto line_end = body.find('\n', pos);
        if (line_end == std::string::npos) line_end = body.size();
        const std::string line = body.substr(pos, line_end - pos);
        for (const char* kind : {"<method name=\"", "<property name=\"", "<signal name=\""}) {
            const auto at = line.find(kind);
            if (at == std::string::npos) continue;
            const auto name_begin = at + std::strlen(kind);
            const std::string name = line.substr(name_begin, line.find('"', name_begin) - name_begin);
            const auto doc = docs.find(name);
            if (doc == docs.end()) throw Error(fmt::format("D-Bus member {} has no documentation", name));
            documented.insert(name);
            out += fmt::format("{}<!-- {}: {} -->\n", line.substr(0, at), name, doc->second);
        }
        out += line + "\n";
        pos = line_end + 1;
    }
    for (const auto& [name, text] : docs)
        if (!documented.contains(name)) throw Error(fmt::format("documented member {} is not in the vtable", name));
    return out;
}

}  // namespace

std::string DbusObject::introspection_xml() {
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) < 0)
        throw Error(fmt::format("socketpair: {}", std::strerror(errno)));
    BusPtr server = peer_bus(fds[0], true);
    BusPtr client = peer_bus(fds[1], false);
    sd_event* raw_event = nullptr;
    if (int r = sd_event_new(&raw_event); r < 0) throw Error(fmt::format("sd_event_new: {}", std::strerror(-r)));
    EventPtr event(raw_event);
    sd_bus_attach_event(server.get(), event.get(), 0);
    sd_bus_attach_event(client.get(), event.get(), 0);

    NoCalibration sink;
    DbusObject object(server.get(), event.get(), sink, PublishedState{}, 10.0, std::nullopt);
    IntrospectResult result;
    sd_bus_slot* raw_slot = nullptr;
    int r = sd_bus_call_method_async(client.get(), &raw_slot, nullptr, kObjectPath,
                                     "org.freedesktop.DBus.Introspectable", "Introspect", on_introspect_reply,
                                     &result, "");
    SlotPtr slot(raw_slot);
    if (r >= 0) r = sd_event_loop(event.get());
    if (r < 0) throw Error(fmt::format("cannot introspect the object: {}", std::strerror(-r)));
    if (!result.error.empty()) throw Error("Introspect failed: " + result.error);

    std::string xml =
        "<!DOCTYPE node PUBLIC \"-//freedesktop//DTD D-BUS Object Introspection 1.0//EN\"\n"
        " \"http://www.freedesktop.org/standards/dbus/1.0/introspect.dtd\">\n"
        "<!-- Generated at build time by `magcald introspect` from the daemon's sd-bus vtable. Do not edit.\n"
        "     Bus name org.magcald.Magnetometer1, object /org/magcald/Magnetometer1.\n"
        "     Reading is open to everyone; SetCalibration and ReloadCalibration are for root and group\n"
        "     magcald only (bus policy and a sender check in the daemon), others get AccessDenied.\n"
        "     Invalid arguments get org.freedesktop.DBus.Error.InvalidArgs with the reason. -->\n"
        "<node>\n";
    xml += document_interface(result.xml, member_docs());
    xml += "</node>\n";
    return xml;
}

}  // namespace magcald::service
