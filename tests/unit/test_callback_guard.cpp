// No exception crosses into sd-bus or sd-event: the guards answer as C expects.
#include "magcald/service/callback_guard.hpp"

#include "magcald/service/sd_handles.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <systemd/sd-id128.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace magcald::service {
namespace {

struct Error {
    sd_bus_error error = SD_BUS_ERROR_NULL;
    ~Error() { sd_bus_error_free(&error); }
    std::string name() const { return error.name ? error.name : ""; }
    std::string message() const { return error.message ? error.message : ""; }
};

TEST(CallbackGuard, AMethodBodysResultPassesThrough) {
    Error e;
    EXPECT_EQ(guard_method(&e.error, "M", [] { return 1; }), 1);
    EXPECT_EQ(e.name(), "");
}

TEST(CallbackGuard, EveryExceptionBecomesADbusError) {
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw ParseError("count must be 1..1000"); }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_INVALID_ARGS);
        EXPECT_EQ(e.message(), "count must be 1..1000");
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw std::bad_alloc(); }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_NO_MEMORY);
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw std::runtime_error("disk full"); }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_FAILED);
        EXPECT_EQ(e.message(), "disk full");
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw 42; }), 0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_FAILED);
    }
}

// sd-bus sends no reply at all for an error whose message is not UTF-8 (the caller times out):
// every error a method or getter returns is made well-formed, the bad bytes shown as \xNN.
TEST(CallbackGuard, AnErrorMessageThatIsNotUtf8IsEscapedWhateverSetIt) {
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw ParseError("Method: '\xff\xfe' is not a method"); }),
                  0);
        EXPECT_EQ(e.name(), SD_BUS_ERROR_INVALID_ARGS);
        EXPECT_EQ(e.message(), "Method: '\\xff\\xfe' is not a method");
    }
    {
        Error e;
        int set = 0;
        const int r = guard_method(&e.error, "M", [&] {
            set = sd_bus_error_setf(&e.error, SD_BUS_ERROR_FAILED, "no device /dev/i2c-%s", "\xff");
            return set;
        });
        EXPECT_LT(r, 0);
        EXPECT_EQ(r, set) << "the body's errno is kept";
        EXPECT_EQ(e.name(), SD_BUS_ERROR_FAILED);
        EXPECT_EQ(e.message(), "no device /dev/i2c-\\xff");
    }
    {
        Error e;
        EXPECT_LT(guard_method(&e.error, "M", []() -> int { throw std::runtime_error("caf\xc3\xa9 \xc3"); }), 0);
        EXPECT_EQ(e.message(), "caf\xc3\xa9 \\xc3") << "well-formed UTF-8 kept, the cut-off byte escaped";
    }
}

// Two ends of a private peer connection (a socketpair): a method call sent on `client` arrives
// at `server`'s filter, where the test answers it.
struct PeerPair {
    BusPtr server;
    BusPtr client;
    PeerPair() {
        int fds[2];
        if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) < 0) throw std::runtime_error("socketpair");
        server = peer_connection(fds[0], true);
        client = peer_connection(fds[1], false);
    }
    static BusPtr peer_connection(int fd, bool is_server) {
        sd_bus* raw = nullptr;
        int r = sd_bus_new(&raw);
        BusPtr bus(raw);
        if (r >= 0) r = sd_bus_set_fd(bus.get(), fd, fd);
        sd_id128_t id{};
        if (r >= 0 && is_server) r = sd_id128_randomize(&id);
        if (r >= 0 && is_server) r = sd_bus_set_server(bus.get(), 1, id);
        if (r >= 0 && is_server) r = sd_bus_set_anonymous(bus.get(), 1);
        if (r >= 0) r = sd_bus_start(bus.get());
        if (r < 0) throw std::runtime_error(std::string("peer bus: ") + std::strerror(-r));
        return bus;
    }
    // What came back to a call of x.Test.Frob on /x.
    struct Reply {
        bool replied = false;
        std::string name, message;  // of its error, when it is one
    };
    // Calls Frob from the client and processes both ends until the reply came (or two seconds).
    Reply call_frob() {
        Reply reply;
        sd_bus_slot* raw_call = nullptr;
        const int r = sd_bus_call_method_async(
            client.get(), &raw_call, nullptr, "/x", "x.Test", "Frob",
            [](sd_bus_message* m, void* userdata, sd_bus_error*) -> int {
                auto* got = static_cast<Reply*>(userdata);
                got->replied = true;
                if (const sd_bus_error* e = sd_bus_message_get_error(m)) {
                    got->name = e->name ? e->name : "";
                    got->message = e->message ? e->message : "";
                }
                return 0;
            },
            &reply, "");
        if (r < 0) throw std::runtime_error(std::string("call Frob: ") + std::strerror(-r));
        const SlotPtr call(raw_call);
        pump([&] { return reply.replied; });
        return reply;
    }
    // Processes both ends until `done` holds or two seconds pass.
    template <typename Done>
    void pump(Done done) {
        for (int i = 0; i < 2000 && !done(); ++i) {
            const int a = sd_bus_process(server.get(), nullptr);
            const int b = sd_bus_process(client.get(), nullptr);
            if (a <= 0 && b <= 0) sd_bus_wait(client.get(), 1000);
        }
    }
};

// The reply to a call that failed with an error sd-bus cannot send (its text not UTF-8): sd-bus
// on its own dropped it without a word and the caller waited for its timeout. Sent by hand, a
// failure to send is logged and a plain Failed goes out instead.
TEST(CallbackGuard, AFailedCallsErrorThatCannotBeSentIsLoggedAndAPlainFailedSent) {
    PeerPair peers;
    struct Seen {
        int handled = 0;
    } seen;
    sd_bus_slot* raw_filter = nullptr;
    ASSERT_GE(sd_bus_add_filter(
                  peers.server.get(), &raw_filter,
                  [](sd_bus_message* m, void* userdata, sd_bus_error*) -> int {
                      if (sd_bus_message_is_method_call(m, nullptr, nullptr) <= 0) return 0;
                      sd_bus_error bad = SD_BUS_ERROR_NULL;
                      // Not through guard_method: an error it did not make UTF-8.
                      const int r = sd_bus_error_setf(&bad, SD_BUS_ERROR_FAILED, "bad bytes \xff\xfe");
                      static_cast<Seen*>(userdata)->handled = reply_to_failed_call(m, "Frob", r, &bad);
                      return 1;
                  },
                  &seen),
              0);
    const SlotPtr filter(raw_filter);
    ::testing::internal::CaptureStderr();
    const PeerPair::Reply reply = peers.call_frob();
    const std::string log = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(seen.handled, 1);
    ASSERT_TRUE(reply.replied) << "the caller got no reply";
    EXPECT_EQ(reply.name, SD_BUS_ERROR_FAILED);
    EXPECT_EQ(reply.message, "Frob failed, and its error reply could not be sent");
    EXPECT_NE(log.find("Frob failed: cannot send its error reply (org.freedesktop.DBus.Error.Failed)"),
              std::string::npos)
        << log;
}

// And through guard_call: the error made UTF-8 goes out as it is, nothing logged.
TEST(CallbackGuard, GuardCallRepliesWithTheEscapedError) {
    PeerPair peers;
    struct Seen {
        int handled = 0;
    } seen;
    sd_bus_slot* raw_filter = nullptr;
    ASSERT_GE(sd_bus_add_filter(
                  peers.server.get(), &raw_filter,
                  [](sd_bus_message* m, void* userdata, sd_bus_error* error) -> int {
                      if (sd_bus_message_is_method_call(m, nullptr, nullptr) <= 0) return 0;
                      static_cast<Seen*>(userdata)->handled = guard_call(m, error, "Frob", []() -> int {
                          throw ParseError("Method: '\xff' is not a method");
                      });
                      return 1;
                  },
                  &seen),
              0);
    const SlotPtr filter(raw_filter);
    const PeerPair::Reply reply = peers.call_frob();
    EXPECT_EQ(seen.handled, 1);
    ASSERT_TRUE(reply.replied);
    EXPECT_EQ(reply.name, SD_BUS_ERROR_INVALID_ARGS);
    EXPECT_EQ(reply.message, "Method: '\\xff' is not a method");
}

TEST(CallbackGuard, AnEventBodyAlwaysReturnsZeroSoItsSourceStaysArmed) {
    EXPECT_EQ(guard_event("tick", [] {}), 0);
    EXPECT_EQ(guard_event("tick", [] { throw std::bad_alloc(); }), 0);
    EXPECT_EQ(guard_event("tick", [] { throw std::logic_error("x"); }), 0);
}

}  // namespace
}  // namespace magcald::service
