// `magcald status` (one screen for a person, from one GetAll) and `magcald watch` (the daemon's
// PropertiesChanged, one line or one JSON object per change, from the name's current owner only).
#include "magcald/cli/commands.hpp"
#include "magcald/cli/daemon_properties.hpp"
#include "magcald/cli/options.hpp"
#include "magcald/cli/status_report.hpp"
#include "magcald/core/bus_value.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/text.hpp"
#include "magcald/service/bus_connection.hpp"
#include "magcald/service/dbus_object.hpp"
#include "magcald/service/sd_handles.hpp"
#include "magcald/sys/clock.hpp"

#include <fmt/format.h>
#include <sys/ioctl.h>
#include <systemd/sd-bus.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <string>

namespace magcald::cli {
namespace {

using service::kBusName;
using service::kInterface;
using service::kObjectPath;

struct Connection {
    service::BusPtr bus;
    std::string owner;  // the daemon's unique name
};

// The bus, and the daemon's owner on it; an Error saying plainly that it is not running.
Connection connect_to_daemon(const std::string& bus) {
    Connection connection{service::connect_bus(bus), {}};
    const std::optional<std::string> owner = daemon_owner(connection.bus.get());
    if (!owner) throw Error(not_running_message(bus));
    connection.owner = *owner;
    return connection;
}

void print_line(const std::string& line) {
    const bool written = std::fwrite(line.data(), 1, line.size(), stdout) == line.size() && std::fputc('\n', stdout) != EOF;
    // Flushed line by line: a pipe into jq or a script sees each change when it happens.
    if (!written || std::fflush(stdout) != 0) throw Error(fmt::format("cannot write to standard output: {}", std::strerror(errno)));
}

void notice(const std::string& text) {
    fmt::print(stderr, "magcald watch: {}\n", text);
    (void)std::fflush(stderr);
}

std::string format_change(bool json, const BusProperties& properties) {
    const std::string time = format_utc_millis(sys::realtime_usec());
    return json ? json_object(time, properties) : plain_line(time, properties);
}

// The terminal's width; 0 (no wrapping: whole lines for grep) off a terminal.
std::size_t stdout_columns() {
    winsize size{};
    if (::isatty(STDOUT_FILENO) != 1 || ::ioctl(STDOUT_FILENO, TIOCGWINSZ, &size) != 0) return 0;
    return size.ws_col;
}

void run_status(const std::string& bus) {
    const Connection daemon = connect_to_daemon(bus);
    const BusProperties properties = get_all_properties(daemon.bus.get(), daemon.owner);
    const std::string report =
        status_report(properties, sys::realtime_usec(), fmt::format("the {} ({})", service::describe_bus(bus), daemon.owner));
    write_output("-", wrap_text(report, stdout_columns()));
}

// Follows the daemon: PropertiesChanged matched on the owner's unique name (a signal another
// connection sends on the same path and interface never matches), and NameOwnerChanged of the
// well-known name to move the match to a new owner when the daemon restarts.
class Watcher {
public:
    Watcher(std::string bus, bool json) : bus_name_(std::move(bus)), json_(json) {}

    void run() {
        bus_ = service::connect_bus(bus_name_);
        // First the owner's changes, then the owner: a restart in between is not missed.
        const std::string owner_rule = fmt::format(
            "type='signal',sender='org.freedesktop.DBus',path='/org/freedesktop/DBus',"
            "interface='org.freedesktop.DBus',member='NameOwnerChanged',arg0='{}'",
            kBusName);
        add_match(owner_slot_, owner_rule, &Watcher::on_owner_changed);
        const std::optional<std::string> owner = daemon_owner(bus_.get());
        if (!owner) throw Error(not_running_message(bus_name_));
        follow(*owner);
        print_line(format_change(json_, get_all_properties(bus_.get(), owner_)));
        loop();
    }

private:
    using Handler = int (*)(sd_bus_message*, void*, sd_bus_error*);

    void add_match(service::SlotPtr& slot, const std::string& rule, Handler handler) {
        sd_bus_slot* raw = nullptr;
        const int r = sd_bus_add_match(bus_.get(), &raw, rule.c_str(), handler, this);
        if (r < 0) throw Error(fmt::format("cannot subscribe to the daemon's signals on the {}: {}",
                                           service::describe_bus(bus_name_), std::strerror(-r)));
        slot.reset(raw);
    }

    void follow(const std::string& owner) {
        owner_ = owner;
        add_match(changes_slot_,
                  fmt::format("type='signal',sender='{}',path='{}',interface='org.freedesktop.DBus.Properties',"
                              "member='PropertiesChanged',arg0='{}'",
                              owner, kObjectPath, kInterface),
                  &Watcher::on_properties_changed);
    }

    void loop() {
        while (true) {
            int r = sd_bus_process(bus_.get(), nullptr);
            if (failure_) std::rethrow_exception(failure_);
            if (r < 0) throw lost(r);
            if (r > 0) continue;
            r = sd_bus_wait(bus_.get(), UINT64_MAX);
            if (r < 0 && r != -EINTR) throw lost(r);
        }
    }

    Error lost(int r) const {
        return Error(fmt::format("lost the connection to the {}: {}", service::describe_bus(bus_name_), std::strerror(-r)));
    }

    // Callbacks from C: nothing may unwind through sd-bus; the failure ends the loop instead.
    template <typename Body>
    static int guarded(void* userdata, Body&& body) noexcept {
        auto* self = static_cast<Watcher*>(userdata);
        try {
            body(*self);
        } catch (...) {
            self->failure_ = std::current_exception();
        }
        return 0;
    }

    static int on_properties_changed(sd_bus_message* m, void* userdata, sd_bus_error*) {
        return guarded(userdata, [m](const Watcher& self) {
            // The match names the owner; checked again, so nothing else is ever printed.
            const char* sender = sd_bus_message_get_sender(m);
            if (!sender || self.owner_ != sender) return;
            const char* interface = nullptr;
            if (sd_bus_message_read_basic(m, 's', &interface) < 0 || !interface || std::strcmp(interface, kInterface) != 0)
                return;
            const BusProperties changed = read_property_dict(m);
            // The daemon announces values, never invalidates them (all its properties have EmitsChangedSignal true).
            if (!changed.empty()) print_line(format_change(self.json_, changed));
        });
    }

    static int on_owner_changed(sd_bus_message* m, void* userdata, sd_bus_error*) {
        return guarded(userdata, [m](Watcher& self) {
            const char* name = nullptr;
            const char* old_owner = nullptr;
            const char* new_owner = nullptr;
            if (sd_bus_message_read(m, "sss", &name, &old_owner, &new_owner) < 0 || !name || !new_owner) return;
            if (std::strcmp(name, kBusName) != 0) return;
            self.changes_slot_.reset();
            if (*new_owner == '\0') {
                self.owner_.clear();
                notice(fmt::format("magcald left the {} ({} has no owner): waiting for it to come back",
                                   service::describe_bus(self.bus_name_), kBusName));
                return;
            }
            const bool was_following = !self.owner_.empty();
            self.follow(new_owner);
            notice(was_following ? fmt::format("magcald was replaced on the bus: following the new owner {}", new_owner)
                                 : fmt::format("magcald is back (restarted, now {}): following it", new_owner));
            // Its whole state first, as at the start: every value may differ from the old daemon's.
            try {
                print_line(format_change(self.json_, get_all_properties(self.bus_.get(), new_owner)));
            } catch (const Error& e) {
                notice(fmt::format("{} (its changes will follow)", e.what()));
            }
        });
    }

    std::string bus_name_;
    bool json_;
    service::BusPtr bus_;
    std::string owner_;  // empty while nobody owns the name
    service::SlotPtr owner_slot_;
    service::SlotPtr changes_slot_;
    std::exception_ptr failure_;
};

void run_watch(const std::string& bus, bool json, bool once) {
    if (once) {
        const Connection daemon = connect_to_daemon(bus);
        print_line(format_change(json, get_all_properties(daemon.bus.get(), daemon.owner)));
        return;
    }
    Watcher(bus, json).run();
}

CLI::Option* add_bus_option(CLI::App& command, std::string& bus) {
    return command.add_option("--bus", bus, "D-Bus the daemon is on: system (default), session, or an address like "
                                            "unix:path=/run/x");
}

}  // namespace

void add_status_command(CLI::App& app) {
    auto bus = std::make_shared<std::string>("system");
    auto* status = app.add_subcommand("status", "Show the running daemon's state, heading, calibration, chip and "
                                                "location on one screen");
    add_bus_option(*status, *bus);
    status->callback([bus] { run_status(*bus); });
}

void add_watch_command(CLI::App& app) {
    struct WatchOptions {
        std::string bus = "system";
        bool json = false;
        bool once = false;
    };
    auto options = std::make_shared<WatchOptions>();
    auto* watch = app.add_subcommand("watch", "Follow the running daemon's properties: its whole state, then one line "
                                              "per change (PropertiesChanged)");
    add_bus_option(*watch, options->bus);
    watch->add_flag("--json", options->json, "one JSON object per line (time and the changed properties; NaN is null)");
    watch->add_flag("--once", options->once, "print the current state (one line) and exit");
    watch->callback([options] { run_watch(options->bus, options->json, options->once); });
}

}  // namespace magcald::cli
