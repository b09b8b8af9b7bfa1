// The soak's load: for SECONDS, on several connections at once, GetSample and property reads
// in a loop, ReadRaw calls of random lengths, and now and then a connection that leaves with
// its ReadRaw calls still waiting (a client killed mid-call). Prints what it did and how the
// daemon answered. A program driven by bench/soak.sh, not a test.
// Usage: magcald_soak_client ADDRESS SECONDS [CONNECTIONS=8]
#include "magcald/core/error.hpp"
#include "magcald/service/bus_connection.hpp"
#include "magcald/service/dbus_object.hpp"
#include "magcald/service/sd_handles.hpp"

#include <fmt/core.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace {

using magcald::service::BusPtr;
using magcald::service::MessagePtr;
using magcald::service::SlotPtr;
namespace names = magcald::service;

struct Tally {
    long calls = 0, replies = 0, abandoned = 0, reconnects = 0;
    std::map<std::string, long> errors;
};

struct ReplyCounter {
    Tally* tally;
    long* seen;
};

int on_reply(sd_bus_message* m, void* userdata, sd_bus_error*) {
    auto* counter = static_cast<ReplyCounter*>(userdata);
    ++counter->tally->replies;
    ++*counter->seen;
    if (const sd_bus_error* e = sd_bus_message_get_error(m); e && e->name) ++counter->tally->errors[e->name];
    return 0;
}

class Connection {
public:
    Connection(const std::string& address, Tally& tally) : address_(address), tally_(tally), counter_{&tally, &replies_seen_} {
        open();
    }

    // One round of load on this connection: a synchronous GetSample and property read (a
    // reader polling), a ReadRaw started now and then (at most 4 waiting, the daemon's limit
    // per caller), and, rarely, leaving with them still waiting (a client killed mid-call).
    void step(std::mt19937& rng) {
        sync_call("GetSample");
        sync_get(std::uniform_int_distribution<int>(0, 1)(rng) ? "Heading" : "State");
        if (pending_raw() < 4 && std::uniform_int_distribution<int>(0, 9)(rng) == 0)
            read_raw(std::uniform_int_distribution<std::uint32_t>(1, 150)(rng));
        if (std::uniform_int_distribution<int>(0, 999)(rng) == 0) leave();
        while (sd_bus_process(bus_.get(), nullptr) > 0) {}
    }
    void drain() {
        while (sd_bus_process(bus_.get(), nullptr) > 0) {}
    }

private:
    void open() {
        bus_ = magcald::service::connect_bus(address_);
        slots_.clear();
        replies_seen_ = 0;
    }
    void call(const char* member, const char* signature, std::uint32_t value) {
        sd_bus_slot* slot = nullptr;
        const int r = sd_bus_call_method_async(bus_.get(), &slot, names::kBusName, names::kObjectPath,
                                               names::kInterface, member, on_reply, &counter_, signature, value);
        if (r < 0) throw magcald::Error(fmt::format("{}: {}", member, std::strerror(-r)));
        slots_.emplace_back(slot);
        ++tally_.calls;
    }
    void read_raw(std::uint32_t count) { call("ReadRaw", "u", count); }
    long pending_raw() const { return static_cast<long>(slots_.size()) - replies_seen_; }
    void sync_call(const char* member) {
        sd_bus_error error = SD_BUS_ERROR_NULL;
        sd_bus_message* reply = nullptr;
        const int r = sd_bus_call_method(bus_.get(), names::kBusName, names::kObjectPath, names::kInterface, member,
                                         &error, &reply, "");
        MessagePtr owned(reply);
        count_sync(r, error);
    }
    void sync_get(const char* property) {
        sd_bus_error error = SD_BUS_ERROR_NULL;
        sd_bus_message* reply = nullptr;
        const int r = sd_bus_get_property(bus_.get(), names::kBusName, names::kObjectPath, names::kInterface, property,
                                          &error, &reply, property[0] == 'H' ? "d" : "s");
        MessagePtr owned(reply);
        count_sync(r, error);
    }
    void count_sync(int r, sd_bus_error& error) {
        ++tally_.calls;
        ++tally_.replies;
        if (r < 0) ++tally_.errors[error.name ? error.name : std::strerror(-r)];
        sd_bus_error_free(&error);
    }
    // Leaves with whatever is waiting, as a killed client would.
    void leave() {
        tally_.abandoned += pending_raw();
        slots_.clear();
        bus_.reset();
        open();
        ++tally_.reconnects;
    }

    std::string address_;
    Tally& tally_;
    BusPtr bus_;
    long replies_seen_ = 0;
    ReplyCounter counter_;
    std::vector<SlotPtr> slots_;  // this connection's ReadRaw calls (answered ones stay: cheap)
};

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        fmt::print(stderr, "usage: {} ADDRESS SECONDS [CONNECTIONS]\n", argv[0]);
        return 2;
    }
    const double seconds = std::atof(argv[2]);
    const int connections = argc > 3 ? std::atoi(argv[3]) : 8;
    try {
        Tally tally;
        std::vector<std::unique_ptr<Connection>> pool;
        for (int i = 0; i < connections; ++i) pool.push_back(std::make_unique<Connection>(argv[1], tally));
        std::mt19937 rng(20261214);
        const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
        while (std::chrono::steady_clock::now() < end) {
            for (auto& c : pool) c->step(rng);
        }
        for (auto& c : pool) c->drain();
        fmt::print("soak client: {} calls, {} replies, {} calls abandoned by {} departures\n", tally.calls,
                   tally.replies, tally.abandoned, tally.reconnects);
        for (const auto& [name, count] : tally.errors) fmt::print("  error {}: {}\n", name, count);
    } catch (const magcald::Error& e) {
        fmt::print(stderr, "soak client: {}\n", e.what());
        return 1;
    }
    return 0;
}
