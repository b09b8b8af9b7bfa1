#include "magcald/service/dbus_object.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/ini.hpp"
#include "magcald/service/access.hpp"
#include "magcald/service/log.hpp"
#include "magcald/service/properties.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/core.h>
#include <sys/socket.h>
#include <systemd/sd-id128.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <map>
#include <set>
#include <string_view>

namespace magcald::service {
namespace {

constexpr const char* kTimeoutError = "org.magcald.Magnetometer1.Error.Timeout";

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
    {SD_BUS_METHOD_WITH_ARGS("SetCalibration", SD_BUS_ARGS("ad", matrix, "ad", offset, "s", method),
                             SD_BUS_NO_RESULT, DbusObject::method_set_calibration, SD_BUS_VTABLE_UNPRIVILEGED),
     "Validates MATRIX (9 finite numbers, row-major, invertible, plausible), OFFSET (3 finite numbers, uT, raw "
     "space) and METHOD (seed, six-face or identity), writes the calibration file atomically and applies it at "
     "once; InvalidArgs with the reason and nothing changed otherwise. Root or group magcald only."},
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
    const int r = sd_bus_add_object_vtable(bus_, &slot, kObjectPath, kInterface, vtable(), this);
    if (r < 0) throw Error(fmt::format("cannot register {} on the bus: {}", kObjectPath, std::strerror(-r)));
    slot_.reset(slot);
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
    const int r = sd_event_add_time(event_, &source, CLOCK_MONOTONIC, due, 1000, on_signal_timer, this);
    if (r < 0) {
        log(LogLevel::Warning, "cannot schedule PropertiesChanged: {}", std::strerror(-r));
        return;
    }
    signal_timer_.reset(source);
}

int DbusObject::on_signal_timer(sd_event_source*, std::uint64_t, void* userdata) {
    auto* self = static_cast<DbusObject*>(userdata);
    self->signal_timer_.reset();
    self->emit_changes();
    return 0;
}

void DbusObject::emit_changes() {
    changed_.clear();
    changed_properties(announced_, state_, changed_);
    if (changed_.empty()) return;
    changed_.push_back(nullptr);
    const int r = sd_bus_emit_properties_changed_strv(bus_, kObjectPath, kInterface, const_cast<char**>(changed_.data()));
    if (r < 0) log(LogLevel::Warning, "cannot emit PropertiesChanged: {}", std::strerror(-r));
    announced_ = state_;
    limiter_.signalled(now_usec());
}

int DbusObject::get_property(sd_bus*, const char*, const char*, const char* property, sd_bus_message* reply,
                             void* userdata, sd_bus_error* error) {
    const Property* p = find_property(property);
    if (!p) return sd_bus_error_setf(error, SD_BUS_ERROR_UNKNOWN_PROPERTY, "no property %s", property);
    return append_value(reply, p->value(static_cast<DbusObject*>(userdata)->state_));
}

int DbusObject::method_get_sample(sd_bus_message* m, void* userdata, sd_bus_error*) {
    const CompassSample& s = static_cast<DbusObject*>(userdata)->state_.sample;
    return sd_bus_reply_method_return(m, "(ddd)ddt", s.field_ut.x(), s.field_ut.y(), s.field_ut.z(),
                                      s.heading_deg, s.true_heading_deg, s.timestamp_usec);
}

int DbusObject::method_read_raw(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    auto* self = static_cast<DbusObject*>(userdata);
    std::uint32_t count = 0;
    int r = sd_bus_message_read(m, "u", &count);
    if (r < 0) return r;
    const double rate = self->state_.sample_rate_hz;
    if (count < 1 || count > kMaxReadRawCount)
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "count must be 1..%u, got %u",
                                 kMaxReadRawCount, count);
    const double expected_seconds = count / rate;
    if (expected_seconds > kMaxReadRawSeconds)
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS,
                                 "count %u takes %.0f s at SampleRate %g Hz; at most %.0f s per call", count,
                                 expected_seconds, rate, kMaxReadRawSeconds);

    // Twice the expected time plus two seconds: room for a retry after a transient fault.
    const auto timeout_usec = static_cast<std::uint64_t>((2.0 * expected_seconds + 2.0) * 1e6);
    auto& read = self->pending_reads_.emplace_back();
    read.owner = self;
    read.call = ref_message(m);
    read.count = count;
    read.samples.reserve(count);
    sd_event_source* source = nullptr;
    r = sd_event_add_time_relative(self->event_, &source, CLOCK_MONOTONIC, timeout_usec, 10000, on_read_timeout,
                                   &read);
    if (r < 0) {
        self->pending_reads_.pop_back();
        return r;
    }
    read.timeout.reset(source);
    return 1;  // replied later, from on_raw_sample or on_read_timeout
}

void DbusObject::on_raw_sample(const std::array<std::int16_t, 3>& raw) {
    for (auto it = pending_reads_.begin(); it != pending_reads_.end();) {
        auto current = it++;
        current->samples.push_back(raw);
        if (current->samples.size() >= current->count) finish_read(current);
    }
}

void DbusObject::finish_read(std::list<PendingRead>::iterator read) {
    sd_bus_message* reply_raw = nullptr;
    int r = sd_bus_message_new_method_return(read->call.get(), &reply_raw);
    MessagePtr reply(reply_raw);
    if (r >= 0) r = sd_bus_message_open_container(reply.get(), 'a', "(nnn)");
    for (const auto& s : read->samples) {
        if (r < 0) break;
        r = sd_bus_message_append(reply.get(), "(nnn)", s[0], s[1], s[2]);
    }
    if (r >= 0) r = sd_bus_message_close_container(reply.get());
    if (r >= 0) r = sd_bus_send(bus_, reply.get(), nullptr);
    if (r < 0) log(LogLevel::Warning, "cannot reply to ReadRaw: {}", std::strerror(-r));
    pending_reads_.erase(read);
}

int DbusObject::on_read_timeout(sd_event_source*, std::uint64_t, void* userdata) {
    auto* read = static_cast<PendingRead*>(userdata);
    DbusObject* self = read->owner;
    const std::string message =
        fmt::format("got {} of {} raw samples in time; State is {}{}{}", read->samples.size(), read->count,
                    state_name(self->state_.state), self->state_.state_detail.empty() ? "" : ": ",
                    self->state_.state_detail);
    sd_bus_reply_method_errorf(read->call.get(), kTimeoutError, "%s", message.c_str());
    for (auto it = self->pending_reads_.begin(); it != self->pending_reads_.end(); ++it) {
        if (&*it == read) {
            self->pending_reads_.erase(it);  // also drops this timer source
            break;
        }
    }
    return 0;
}

int DbusObject::check_writer(sd_bus_message* m, sd_bus_error* error) const {
    sd_bus_creds* raw_creds = nullptr;
    // AUGMENT fills what the bus does not vouch for (groups) from /proc, as sd-bus's own
    // privilege checks do.
    const int r = sd_bus_query_sender_creds(
        m, SD_BUS_CREDS_EUID | SD_BUS_CREDS_EGID | SD_BUS_CREDS_SUPPLEMENTARY_GIDS | SD_BUS_CREDS_AUGMENT,
        &raw_creds);
    if (r < 0) return sd_bus_error_setf(error, SD_BUS_ERROR_ACCESS_DENIED, "cannot identify the caller: %s",
                                        std::strerror(-r));
    CredsPtr creds(raw_creds);
    uid_t euid = 0;
    if (sd_bus_creds_get_euid(creds.get(), &euid) < 0)
        return sd_bus_error_set(error, SD_BUS_ERROR_ACCESS_DENIED, "cannot tell the caller's user id");
    gid_t egid = static_cast<gid_t>(-1);
    sd_bus_creds_get_egid(creds.get(), &egid);
    const gid_t* gids = nullptr;
    const int n = sd_bus_creds_get_supplementary_gids(creds.get(), &gids);
    const std::span<const gid_t> groups(gids, n > 0 ? static_cast<std::size_t>(n) : 0u);
    if (may_write(euid, egid, groups, privileged_gid_)) return 0;
    return sd_bus_error_setf(error, SD_BUS_ERROR_ACCESS_DENIED,
                             "only root and members of group %s may change the calibration (caller uid %u)",
                             kPrivilegedGroup, static_cast<unsigned>(euid));
}

int DbusObject::method_reload_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    auto* self = static_cast<DbusObject*>(userdata);
    if (int r = self->check_writer(m, error); r < 0) return r;
    try {
        self->sink_.reload_calibration();
    } catch (const Error& e) {
        return sd_bus_error_setf(error, SD_BUS_ERROR_FAILED, "%s", e.what());
    }
    return sd_bus_reply_method_return(m, "");
}

int DbusObject::method_set_calibration(sd_bus_message* m, void* userdata, sd_bus_error* error) {
    auto* self = static_cast<DbusObject*>(userdata);
    if (int r = self->check_writer(m, error); r < 0) return r;
    std::vector<double> matrix;
    std::vector<double> offset;
    const char* method = nullptr;
    int r = read_doubles(m, matrix);
    if (r >= 0) r = read_doubles(m, offset);
    if (r >= 0) r = sd_bus_message_read(m, "s", &method);
    if (r < 0) return r;
    if (matrix.size() != 9)
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "matrix needs 9 numbers (row-major), got %zu",
                                 matrix.size());
    if (offset.size() != 3)
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "offset needs 3 numbers (uT), got %zu",
                                 offset.size());
    const std::optional<CalibrationMethod> parsed_method = parse_method(method);
    if (!parsed_method)
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "unknown method %s (one of %s)",
                                 quote_for_message(method).c_str(),
                                 method_names(all_methods()).c_str());
    const Eigen::Matrix3d m3 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(matrix.data());
    const Eigen::Vector3d o3(offset[0], offset[1], offset[2]);
    try {
        self->sink_.set_calibration(m3, o3, *parsed_method);
    } catch (const ParseError& e) {
        return sd_bus_error_setf(error, SD_BUS_ERROR_INVALID_ARGS, "%s", e.what());
    } catch (const Error& e) {
        return sd_bus_error_setf(error, SD_BUS_ERROR_FAILED, "%s", e.what());
    }
    return sd_bus_reply_method_return(m, "");
}

namespace {

// A CalibrationSink for the introspection run: no method is ever called there.
class NoCalibration final : public CalibrationSink {
public:
    void set_calibration(const Eigen::Matrix3d&, const Eigen::Vector3d&, CalibrationMethod) override {
        throw Error("introspection only");
    }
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
    std::string body = " " + node_xml.substr(begin, end + std::strlen("</interface>") - begin);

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
