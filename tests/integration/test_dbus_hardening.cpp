// What an unprivileged caller, a crash or a careless file can do to the daemon, tried on the
// real binary over a real private bus: none of it may stop the compass or make it hold more.
#include "dbus_harness.hpp"
#include "raw_dbus_client.hpp"
#include "test_paths.hpp"

#include "magcald/io/calibration_store.hpp"
#include "magcald/service/dbus_object.hpp"

#include <fcntl.h>
#include <fmt/core.h>
#include <gmock/gmock.h>
#include <grp.h>
#include <gtest/gtest.h>
#include <pwd.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <functional>
#include <thread>

namespace magcald::testing {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

using service::kBusName;
using service::kInterface;
using service::kObjectPath;
constexpr const char* kLimitsExceeded = "org.freedesktop.DBus.Error.LimitsExceeded";

// Asynchronous ReadRaw calls on one connection, and the error names of their replies.
class PendingCalls {
public:
    explicit PendingCalls(Client& client) : client_(client) {}
    void read_raw(std::uint32_t count) {
        sd_bus_slot* slot = nullptr;
        const int r = sd_bus_call_method_async(client_.bus(), &slot, kBusName, kObjectPath, kInterface, "ReadRaw",
                                               &PendingCalls::on_reply, this, "u", count);
        if (r < 0) throw std::runtime_error("ReadRaw async: " + std::string(std::strerror(-r)));
        slots_.emplace_back(slot);
        ++sent_;
    }
    // Processes the connection until `replies` replies came or `timeout` passed.
    void wait_for(std::size_t replies, std::chrono::milliseconds timeout) {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        while (errors_.size() < replies && std::chrono::steady_clock::now() < deadline) {
            if (sd_bus_process(client_.bus(), nullptr) > 0) continue;
            sd_bus_wait(client_.bus(), 20'000);
        }
    }
    // Returns once the daemon has taken every call sent so far: a synchronous call on the same
    // connection is handled after them.
    void sync() { client_.get_sample(); }
    const std::vector<std::string>& replies() const { return errors_; }
    long count(const std::string& name) const { return std::count(errors_.begin(), errors_.end(), name); }
    // How many replies' error messages hold `words`.
    long count_saying(const std::string& words) const {
        return std::count_if(messages_.begin(), messages_.end(),
                             [&](const std::string& m) { return m.find(words) != std::string::npos; });
    }

private:
    static int on_reply(sd_bus_message* m, void* userdata, sd_bus_error*) {
        auto* self = static_cast<PendingCalls*>(userdata);
        const sd_bus_error* e = sd_bus_message_get_error(m);
        self->errors_.push_back(e && e->name ? e->name : "");
        self->messages_.push_back(e && e->message ? e->message : "");
        return 0;
    }
    Client& client_;
    std::vector<service::SlotPtr> slots_;
    std::vector<std::string> errors_;
    std::vector<std::string> messages_;
    std::size_t sent_ = 0;
};

// One round over the connections: each takes the replies that came, waiting up to 10 ms for one.
void take_replies(std::vector<std::unique_ptr<PendingCalls>>& calls) {
    for (auto& c : calls) c->wait_for(c->replies().size() + 1, 10ms);
}

// 16 descriptors attached to each of 80 ReadRaw calls once filled the daemon's descriptor
// table (the "u" signature ignored them; the pending calls kept them) and sd-bus dropped the
// connection. The daemon now takes no descriptors at all, so the bus refuses such calls: with an
// error reply, or (some dbus-daemon builds and kernels) by closing the sender's connection.
// Either way the daemon never sees them; what matters is that it holds none and keeps serving.
TEST(DbusHardening, DescriptorsAttachedToACallAreRefusedAndNeverHeld) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n"));
    const pid_t daemon = f.daemon().pid();
    const int fds_before = open_fd_count(daemon);
    auto attacker = std::make_unique<RawDbusClient>(f.address());
    std::vector<int> fds;
    for (int i = 0; i < 16; ++i) fds.push_back(::open("/dev/null", O_RDONLY | O_CLOEXEC));
    int errors = 0;
    int closed = 0;
    // One after another, each answered before the next: the bus's own queue limits stay out of it.
    for (int call = 0; call < 80; ++call) {
        const std::uint32_t serial =
            attacker->call_u32_with_fds(kBusName, kObjectPath, kInterface, "ReadRaw", 1000, fds);
        const std::string reply = attacker->wait_reply(serial, 10'000);
        ASSERT_NE(reply, "") << "call " << call << ": a call carrying descriptors must not be taken";
        ASSERT_NE(reply, "timeout") << "call " << call << ": and must be refused at once";
        if (reply == "closed") {
            ++closed;
            attacker = std::make_unique<RawDbusClient>(f.address());
        } else {
            ++errors;
        }
    }
    EXPECT_EQ(errors + closed, 80);
    RecordProperty("refused_with_an_error", errors);
    RecordProperty("refused_by_closing", closed);
    for (int fd : fds) ::close(fd);
    EXPECT_LE(open_fd_count(daemon), fds_before) << "the daemon holds none of them";
    EXPECT_TRUE(f.daemon().running());
    EXPECT_EQ(f.client().get_string("State"), "running");
    std::vector<std::array<std::int16_t, 3>> samples;
    EXPECT_EQ(f.client().read_raw(5, &samples), "") << "an honest caller is still served";
    EXPECT_EQ(samples.size(), 5u);
}

TEST(DbusHardening, WaitingReadRawCallsAreBoundedPerCallerAndInTotal) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=20\n"));
    PendingCalls first(f.client());
    for (int i = 0; i < 5; ++i) first.read_raw(1000 / 20 * 10);  // 10 s each: they stay waiting
    first.wait_for(1, 5s);
    ASSERT_EQ(first.replies().size(), 1u) << "only the call over the per-caller limit is answered now";
    EXPECT_EQ(first.replies()[0], kLimitsExceeded);

    // 15 more callers with 4 each fill the 64 the daemon holds; the next caller is refused.
    std::vector<std::unique_ptr<Client>> clients;
    std::vector<std::unique_ptr<PendingCalls>> calls;
    for (int c = 0; c < 16; ++c) {
        clients.push_back(std::make_unique<Client>(f.address()));
        calls.push_back(std::make_unique<PendingCalls>(*clients.back()));
        for (int i = 0; i < 4; ++i) calls.back()->read_raw(200);
        calls.back()->sync();
    }
    calls.back()->wait_for(4, 5s);
    EXPECT_EQ(calls.back()->count(kLimitsExceeded), 4) << "64 calls wait already";
    std::string message;
    EXPECT_EQ(f.client().read_raw(1, nullptr, &message), kLimitsExceeded);
    EXPECT_THAT(message, HasSubstr("64 ReadRaw calls are waiting already (at most 64)"));
    EXPECT_TRUE(f.daemon().running());
}

// The questions to the bus about new ReadRaw callers are bounded too: 64 in flight, 4 a caller.
// With the daemon stopped, 17 new callers queue 4 calls each; woken, it takes all 68 before the
// bus can answer its first question (the answers come behind them on its socket), so 64 are
// being identified when the last 4 arrive, and exactly those are refused.
TEST(DbusHardening, AtMostSixtyFourReadRawCallersAreIdentifiedAtOnce) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=20\n"));
    ASSERT_EQ(f.client().read_raw(1, nullptr), "");
    std::vector<std::unique_ptr<Client>> clients;
    std::vector<std::unique_ptr<PendingCalls>> calls;
    for (int c = 0; c < 17; ++c) clients.push_back(std::make_unique<Client>(f.address()));
    f.daemon().signal(SIGSTOP);
    for (auto& client : clients) {
        calls.push_back(std::make_unique<PendingCalls>(*client));
        for (int i = 0; i < 4; ++i) calls.back()->read_raw(200);  // 10 s each: they stay waiting
        sd_bus_flush(client->bus());
    }
    std::this_thread::sleep_for(1s);  // the bus hands all 68 to the stopped daemon's socket
    f.daemon().signal(SIGCONT);
    // The refusal names how many were being identified: 64, the bound, not one more.
    const std::string refusal = "64 ReadRaw callers are being identified already (at most 64, 4 a caller)";
    const auto refused = [&] {
        long n = 0;
        for (auto& c : calls) n += c->count_saying(refusal);
        return n;
    };
    EXPECT_TRUE(eventually([&] {
        take_replies(calls);
        return refused() >= 4;
    }, 10s)) << refused() << " refused";
    const auto settled = std::chrono::steady_clock::now() + 500ms;  // any more would have come by then
    while (std::chrono::steady_clock::now() < settled)
        take_replies(calls);
    EXPECT_EQ(refused(), 4);
    EXPECT_TRUE(f.daemon().running());
}

// A child process as another user that opens connections, makes its calls and holds them
// (and the connections) until released; what it did comes back as one line of text.
class HeldAsUser {
public:
    using Setup = std::function<std::string(std::vector<std::unique_ptr<Client>>& clients,
                                            std::vector<std::unique_ptr<PendingCalls>>& calls)>;
    HeldAsUser(uid_t uid, const Setup& setup) {
        int report[2];
        if (::pipe2(report, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
        pid_ = ::fork();
        if (pid_ < 0) throw std::runtime_error("fork");
        if (pid_ == 0) {
            ::close(report[0]);
            std::string result;
            std::vector<std::unique_ptr<Client>> clients;
            std::vector<std::unique_ptr<PendingCalls>> calls;
            if (::setgroups(0, nullptr) != 0 || ::setresgid(uid, uid, uid) != 0 || ::setresuid(uid, uid, uid) != 0) {
                result = "cannot become the user";
            } else {
                try {
                    result = setup(clients, calls);
                } catch (const std::exception& e) {
                    result = std::string("exception: ") + e.what();
                }
            }
            result += "\n";
            [[maybe_unused]] auto n = ::write(report[1], result.data(), result.size());
            ::close(report[1]);
            for (;;) ::pause();  // holding, until the parent kills it (a pipe's end would be
                                 // inherited by the next child, and never close)
        }
        ::close(report[1]);
        char c = 0;
        while (::read(report[0], &c, 1) == 1 && c != '\n') result_ += c;
        ::close(report[0]);
    }
    ~HeldAsUser() { release(); }
    HeldAsUser(const HeldAsUser&) = delete;
    HeldAsUser& operator=(const HeldAsUser&) = delete;
    const std::string& result() const { return result_; }
    void release() {
        if (pid_ <= 0) return;
        ::kill(pid_, SIGKILL);
        int status = 0;
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
    }

private:
    pid_t pid_ = -1;
    std::string result_;
};

// Users the bus knows (dbus-daemon refuses a uid the user database does not have): the base
// system's, none of them root or in group magcald.
std::vector<uid_t> ordinary_users(std::size_t count) {
    std::vector<uid_t> uids;
    for (const char* name : {"daemon", "bin", "sys", "sync", "games", "man", "lp", "mail", "news", "uucp", "proxy",
                             "www-data", "backup", "list", "irc", "nobody"}) {
        if (const passwd* user = ::getpwnam(name); user && user->pw_uid != 0) uids.push_back(user->pw_uid);
        if (uids.size() == count) break;
    }
    return uids;
}

// Issue #22, finding 3: every ReadRaw caller was tracked (a match rule on the daemon's
// connection) until it left the bus; the system bus allows 512 match rules a connection, and a
// failed match closes the connection: three users with 180 connections each, each connection
// one ReadRaw and kept open, knocked the daemon off the bus. Now one match rule serves all
// callers.
TEST(DbusHardening, HundredsOfReadRawCallersWhoStayDoNotKnockTheDaemonOffTheBus) {
    if (::geteuid() != 0) GTEST_FAIL() << "needs root to act as other users (the suite runs as root in CI)";
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n"));
    const std::string address = f.address();
    const std::string owner_before = name_owner(f.client(), kBusName);
    ASSERT_FALSE(owner_before.empty());
    const auto callers = [address](std::vector<std::unique_ptr<Client>>& clients,
                                   std::vector<std::unique_ptr<PendingCalls>>&) {
        int served = 0;
        for (int c = 0; c < 180; ++c) {
            clients.push_back(std::make_unique<Client>(address));
            if (clients.back()->read_raw(1, nullptr, nullptr, 5'000'000) == "") ++served;
        }
        return std::to_string(served);
    };
    std::vector<std::unique_ptr<HeldAsUser>> users;
    const std::vector<uid_t> uids = ordinary_users(3);
    ASSERT_EQ(uids.size(), 3u) << "the base system's users";
    for (uid_t uid : uids) users.push_back(std::make_unique<HeldAsUser>(uid, callers));
    for (const auto& user : users) EXPECT_EQ(user->result(), "180") << "every caller served";
    EXPECT_EQ(name_owner(f.client(), kBusName), owner_before) << "the daemon kept its connection and its name";
    EXPECT_EQ(f.client().read_raw(2, nullptr), "");
    EXPECT_EQ(f.client().get_string("State"), "running");
}

// Issue #22, finding 2: one ordinary user with 16 connections of 4 calls each held all 64
// places, and root's ReadRaw (`magcald calibrate` through the daemon) was refused. Now a user
// holds 16 on all its connections, ordinary users 48 together, and the last 16 are root's and
// group magcald's.
TEST(DbusHardening, NoOrdinaryUserCanTakeTheReadRawPlacesOfRoot) {
    if (::geteuid() != 0) GTEST_FAIL() << "needs root to act as other users (the suite runs as root in CI)";
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=20\n"));
    const std::string address = f.address();
    // Each connection sends 4 calls of 10 s (they stay waiting); the line says how many were
    // refused, and the first refusal's words.
    const auto holder = [address](int connections) {
        return [address, connections](std::vector<std::unique_ptr<Client>>& clients,
                                      std::vector<std::unique_ptr<PendingCalls>>& calls) {
            for (int c = 0; c < connections; ++c) {
                clients.push_back(std::make_unique<Client>(address));
                calls.push_back(std::make_unique<PendingCalls>(*clients.back()));
                for (int i = 0; i < 4; ++i) calls.back()->read_raw(200);
                calls.back()->sync();
            }
            long refused = 0;
            for (auto& call : calls) {
                call->wait_for(4, 200ms);  // the refusals came before sync()'s reply; the others wait
                refused += call->count(kLimitsExceeded);
            }
            std::string message;
            clients.push_back(std::make_unique<Client>(address));   // a connection with nothing waiting
            const std::string one_more = clients.back()->read_raw(1, nullptr, &message, 2'000'000);
            return fmt::format("{} refused; one more: {} {}", refused, one_more, message);
        };
    };
    const std::vector<uid_t> uids = ordinary_users(4);
    ASSERT_EQ(uids.size(), 4u) << "the base system's users";
    // The first user tries all 64: it keeps 16.
    HeldAsUser greedy(uids[0], holder(16));
    EXPECT_THAT(greedy.result(), HasSubstr("48 refused; one more: org.freedesktop.DBus.Error.LimitsExceeded"));
    EXPECT_THAT(greedy.result(), HasSubstr(fmt::format("user {} has 16 ReadRaw calls waiting on all its connections",
                                                       static_cast<unsigned>(uids[0]))));
    std::vector<std::unique_ptr<HeldAsUser>> others;
    for (int u = 1; u <= 2; ++u) others.push_back(std::make_unique<HeldAsUser>(uids[u], holder(4)));
    for (const auto& other : others) EXPECT_THAT(other->result(), HasSubstr("0 refused")) << "16 each";
    // 48 ordinary calls wait: a fourth user gets none, root still gets its.
    HeldAsUser late(uids[3], holder(1));
    EXPECT_THAT(late.result(), HasSubstr("4 refused"));
    EXPECT_THAT(late.result(), HasSubstr("48 ReadRaw calls of ordinary users are waiting already (at most 48; the "
                                         "other 16 are kept for root and group magcald)"));
    std::vector<std::array<std::int16_t, 3>> samples;
    EXPECT_EQ(f.client().read_raw(3, &samples), "") << "root is served past 48 ordinary callers";
    EXPECT_EQ(samples.size(), 3u);
    EXPECT_TRUE(f.daemon().running());
}

// A caller that left with calls waiting used to hold them until they timed out.
TEST(DbusHardening, TheCallsOfADepartedCallerAreDroppedAtOnce) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=20\n"));
    {
        std::vector<std::unique_ptr<Client>> clients;
        std::vector<std::unique_ptr<PendingCalls>> calls;
        for (int c = 0; c < 16; ++c) {
            clients.push_back(std::make_unique<Client>(f.address()));
            calls.push_back(std::make_unique<PendingCalls>(*clients.back()));
            for (int i = 0; i < 4; ++i) calls.back()->read_raw(200);
            calls.back()->sync();
        }
        // All 64 places are taken now.
        ASSERT_EQ(f.client().read_raw(1, nullptr), kLimitsExceeded);
    }  // the 16 callers disconnect with their 64 calls waiting (10 s each)
    EXPECT_TRUE(eventually([&] { return f.client().read_raw(1, nullptr) == ""; }, 5s))
        << "the departed callers' calls were dropped long before their 22 s timeout";
}

// 100 connections with 128 ReadRaw(1000) calls each, flushed at once; returns how many were
// refused once every refusal came (or 30 s passed).
long flood_of_read_raw(const std::string& address, long admitted) {
    std::vector<std::unique_ptr<Client>> clients;
    std::vector<std::unique_ptr<PendingCalls>> calls;
    for (int c = 0; c < 100; ++c) {
        clients.push_back(std::make_unique<Client>(address));
        calls.push_back(std::make_unique<PendingCalls>(*clients.back()));
        for (int i = 0; i < 128; ++i) calls.back()->read_raw(1000);
        sd_bus_flush(clients.back()->bus());
    }
    auto refused = [&] {
        long n = 0;
        for (auto& c : calls) n += c->count(kLimitsExceeded);
        return n;
    };
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (refused() < 100 * 128 - admitted && std::chrono::steady_clock::now() < deadline)
        take_replies(calls);
    return refused();
}

void expect_rss_bounded(long before_kb, long after_kb) {
    std::printf("daemon RSS %ld -> %ld kB\n", before_kb, after_kb);
    if (!magcald::test_paths::daemon_is_sanitized()) {
        EXPECT_LT(after_kb - before_kb, 2 * 1024) << "kB; before " << before_kb << ", after " << after_kb;
        return;
    }
    // Under AddressSanitizer freed memory waits in its quarantine (256 MB) instead of being
    // reused, so RSS measures the sanitizer, not the daemon: the bound is the normal pass's.
    std::printf("AddressSanitizer build: not judged (quarantine)\n");
}

// 12,800 waiting ReadRaw(1000) calls took the daemon from 7 MB to 100 MB and stalled sampling.
// Later a synchronous question per new caller (sd_bus_track_add_name) let 2,900 of them pile
// into the read queue meanwhile: 2.5 to 4.6 MB more; with one match for departures, 0.4 MB.
TEST(DbusHardening, AFloodOfReadRawCallsNeitherGrowsTheDaemonNorStopsSampling) {
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n"));
    const pid_t daemon = f.daemon().pid();
    const long rss_before = status_kb(daemon, "VmRSS");
    const std::uint64_t stamp_before = f.client().get_u64("TimestampUSec");
    // Every call past the 64 the daemon holds is refused at once.
    EXPECT_EQ(flood_of_read_raw(f.address(), 64), 100 * 128 - 64);
    EXPECT_TRUE(f.daemon().running());
    expect_rss_bounded(rss_before, status_kb(daemon, "VmRSS"));
    EXPECT_GT(f.client().get_u64("TimestampUSec"), stamp_before) << "sampling went on";
}

// The same flood from an ordinary user: each of its connections is identified (a question to
// the bus), and it may hold 16 calls. Asked synchronously, the question let the flood pile up
// in the daemon's queue meanwhile (7 MB more); asked asynchronously, it does not.
TEST(DbusHardening, AnOrdinaryUsersFloodIsIdentifiedWithoutGrowingTheDaemon) {
    if (::geteuid() != 0) GTEST_FAIL() << "needs root to act as other users (the suite runs as root in CI)";
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=75\n"));
    const pid_t daemon = f.daemon().pid();
    const long rss_before = status_kb(daemon, "VmRSS");
    const std::string address = f.address();
    const std::vector<uid_t> uids = ordinary_users(1);
    ASSERT_EQ(uids.size(), 1u);
    HeldAsUser flood(uids[0], [address](std::vector<std::unique_ptr<Client>>&, std::vector<std::unique_ptr<PendingCalls>>&) {
        return std::to_string(flood_of_read_raw(address, 16));
    });
    EXPECT_EQ(flood.result(), std::to_string(100 * 128 - 16));
    EXPECT_TRUE(f.daemon().running());
    expect_rss_bounded(rss_before, status_kb(daemon, "VmRSS"));
    std::vector<std::array<std::int16_t, 3>> samples;
    EXPECT_EQ(f.client().read_raw(2, &samples), "") << "root is still served";
}

// The daemon used to exit when its bus connection dropped (dbus-daemon restarted).
TEST(DbusHardening, ALostBusConnectionIsAReconnectNotAnExit) {
    DaemonOptions options = sim_options("");
    options.fixed_bus_address = true;
    DaemonFixture f(options);
    f.bus().restart();
    Client fresh(f.address());
    EXPECT_TRUE(eventually([&] { return fresh.name_has_owner(kBusName); }, 15s))
        << "the daemon owns its name on the new bus; its log:\n" << f.daemon_log();
    EXPECT_TRUE(f.daemon().running());
    EXPECT_TRUE(eventually([&] { return fresh.get_string("State") == "running"; }, 5s));
    EXPECT_THAT(f.daemon_log(), HasSubstr("lost the connection"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("reconnected"));
}

// While the bus is away the daemon tries again after a doubling delay (at once, then 200, 400,
// 800, 1600 ms ...; at most 5 s): four attempts in 2.5 s, not a busy loop, each failure saying
// when the next comes.
TEST(DbusHardening, WhileTheBusIsAwayTheReconnectsBackOff) {
    DaemonOptions options = sim_options("");
    options.fixed_bus_address = true;
    options.verbose = true;  // a failed attempt is a debug line
    DaemonFixture f(options);
    // The bus away for `down`, then back: true once the daemon owns its name on it again.
    const auto bus_away_for = [&](std::chrono::milliseconds down) {
        f.bus().restart(down);
        Client fresh(f.address());
        return eventually([&] { return fresh.name_has_owner(kBusName); }, 15s);
    };
    ASSERT_TRUE(bus_away_for(2500ms)) << f.daemon_log();
    const std::string log = f.daemon_log();
    const int failures = occurrences(log, "reconnect failed");
    EXPECT_GE(failures, 3) << log;
    EXPECT_LE(failures, 6) << log;
    for (const char* next : {"next in 200 ms", "next in 400 ms", "next in 800 ms"}) EXPECT_THAT(log, HasSubstr(next));
    // A later loss starts from the first delay again, not from where the last one left off.
    ASSERT_TRUE(bus_away_for(500ms)) << f.daemon_log();
    const std::string both = f.daemon_log();
    EXPECT_EQ(occurrences(both, "next in 200 ms"), 2) << both;
}

TEST(DbusHardening, ImplausibleCalibrationsAreRefusedAndIdentityIsNotACalibration) {
    DaemonFixture f;
    std::string message;
    EXPECT_EQ(f.client().set_calibration({-1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "six-face", &message),
              "org.freedesktop.DBus.Error.InvalidArgs");
    EXPECT_THAT(message, HasSubstr("reflection"));
    EXPECT_EQ(f.client().set_calibration({1.1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "identity", &message),
              "org.freedesktop.DBus.Error.InvalidArgs");
    EXPECT_THAT(message, HasSubstr("Method is identity but"));
    EXPECT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "six-face", &message, {{"Gain", "1e-300"}}),
              "org.freedesktop.DBus.Error.InvalidArgs");
    EXPECT_FALSE(exists(f.calibration_path())) << "nothing was written";

    ASSERT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "identity"), "");
    EXPECT_FALSE(f.client().get_bool("Calibrated")) << "identity is the raw field, not a calibration";
    EXPECT_EQ(f.client().get_string("CalibrationMethod"), "identity");
}

// SetCalibration's details had no range for MeanFieldUT: 1e-300 was taken, and the daemon sat
// in State=disturbed for good with a Disturbance of 5e303. Every numeric detail is checked
// against its range (kCalibrationValueRanges), as a string or as a typed value.
TEST(DbusHardening, CalibrationDetailsOutsideTheirRangesAreRefused) {
    DaemonFixture f;
    std::string message;
    EXPECT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "six-face", &message,
                                         {{"MeanFieldUT", "1e-300"}}),
              "org.freedesktop.DBus.Error.InvalidArgs");
    EXPECT_THAT(message, HasSubstr("MeanFieldUT: 1e-300 is outside 1 to 1000 uT"));
    const auto typed = run_command(f.busctl() + " call " + kObject +
                                   " SetCalibration adadsa{sv} 9 1 0 0 0 1 0 0 0 1 3 0 0 0 six-face 1 MeanFieldUT d 1e-300");
    EXPECT_NE(typed.exit_code, 0);
    EXPECT_THAT(typed.err, HasSubstr("MeanFieldUT: 1e-300 is outside 1 to 1000 uT"));
    EXPECT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "six-face", &message,
                                         {{"NoiseUT", "1e300"}}),
              "org.freedesktop.DBus.Error.InvalidArgs");
    EXPECT_THAT(message, HasSubstr("NoiseUT: 1e+300 is outside 0 to 100 uT"));
    EXPECT_FALSE(exists(f.calibration_path())) << "nothing was written";
    EXPECT_EQ(f.client().get_string("State"), "running");

    // A plausible mean field is taken (and the daemon compares the field with it).
    ASSERT_EQ(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}, "six-face", &message,
                                         {{"MeanFieldUT", "48.5"}}),
              "")
        << message;
    EXPECT_EQ(io::load_calibration(f.calibration_path()).quality.mean_field_ut, 48.5);
}

// calibrate with a daemon running wrote the file and its .bak, then SetCalibration wrote the
// file again: the .bak held the new calibration, and the daemon dropped the quality figures.
TEST(DbusHardening, SetCalibrationKeepsTheWholeCalibrationAndTheOneTrueBackup) {
    DaemonFixture f;
    const auto exact = exact_demo_calibration(1);
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "seed", nullptr,
                                         {{"Date", "2026-12-01T10:00:00Z"}, {"FieldSpreadPercent", "0.9"}}),
              "");
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face", nullptr,
                                         {{"Date", "2026-12-14T08:00:00Z"},
                                          {"FieldSpreadPercent", "0.38"},
                                          {"NoiseUT", "0.186"},
                                          {"Samples", "1697"},
                                          {"ExpectedHeadingErrorDeg", "0.42"}}),
              "");
    const Calibration saved = io::load_calibration(f.calibration_path());
    EXPECT_EQ(saved.method, CalibrationMethod::SixFace);
    EXPECT_EQ(saved.date, "2026-12-14T08:00:00Z") << "the date the caller made it, not when it was handed over";
    EXPECT_EQ(saved.quality.field_spread_percent, 0.38);
    EXPECT_EQ(saved.quality.noise_ut, 0.186);
    EXPECT_EQ(saved.quality.sample_count, 1697);
    const Calibration backup = io::load_calibration(f.calibration_path() + ".bak");
    EXPECT_EQ(backup.method, CalibrationMethod::Seed) << "the .bak is the previous calibration";
    EXPECT_EQ(backup.date, "2026-12-01T10:00:00Z");
    EXPECT_EQ(f.client().get_u64("CalibrationTimeUSec"), 1'797'235'200'000'000u) << "2026-12-14T08:00:00Z";
    EXPECT_EQ(saved.quality.expected_heading_error_deg, 0.42);
    EXPECT_EQ(f.client().get_double("CalibrationExpectedErrorDeg"), 0.42) << "published as the file has it";
}

// A FIFO at the calibration path blocked the daemon in open(): at start-up before it joined the
// bus, later inside the event loop (ReloadCalibration, SIGHUP, SetCalibration reading the old
// file for its .bak). It is refused at once, its kind named, and the daemon keeps answering.
TEST(DbusHardening, AFifoAtTheCalibrationPathIsRefusedWithoutBlockingTheDaemon) {
    DaemonFixture f;
    // Every call gives up after 5 s: a blocked daemon fails the test instead of hanging it
    // (and start() gives up after 20 s without the bus name).
    ASSERT_GE(sd_bus_set_method_call_timeout(f.client().bus(), 5'000'000), 0);
    ASSERT_EQ(::mkfifo(f.calibration_path().c_str(), 0644), 0);

    // In the event loop: ReloadCalibration, SetCalibration (its .bak reads the old file), SIGHUP.
    std::string message;
    const auto before = std::chrono::steady_clock::now();
    EXPECT_EQ(f.client().reload_calibration(&message), "org.freedesktop.DBus.Error.Failed") << message;
    EXPECT_THAT(message, HasSubstr(f.calibration_path() + " is a FIFO, not a regular file"));
    EXPECT_NE(f.client().set_calibration({1, 0, 0, 0, 1, 0, 0, 0, 1}, {1, 2, 3}, "six-face", &message), "");
    EXPECT_THAT(message, HasSubstr("is a FIFO, not a regular file"));
    EXPECT_LT(std::chrono::steady_clock::now() - before, 4s) << "the refusals come at once";
    const auto fifo_lines = [&] { return occurrences(f.daemon_log(), "is a FIFO"); };
    const int before_reload = fifo_lines();
    f.reload();  // SIGHUP reads the file again
    EXPECT_TRUE(eventually([&] { return fifo_lines() > before_reload; }, 5s)) << f.daemon_log();
    EXPECT_THAT(f.daemon_log(), HasSubstr("calibration not reloaded, keeping the one in use"));
    EXPECT_EQ(f.client().get_string("State"), "running");
    EXPECT_TRUE(wait_for_fresh_sample(f.client(), 5s)) << "sampling goes on";

    // At start-up, before the bus is joined: it joins, runs uncalibrated and says why.
    f.stop();
    f.start();
    EXPECT_EQ(f.client().get_string("State"), "running");
    EXPECT_FALSE(f.client().get_bool("Calibrated"));
    EXPECT_THAT(f.daemon_log(), HasSubstr("calibration not applied, publishing the uncalibrated field: " +
                                          f.calibration_path() + " is a FIFO, not a regular file"));
}

// A gain change on SIGHUP republished the last counts converted with the new gain.
TEST(DbusHardening, AGainChangeOnReloadDoesNotRescaleTheLastSample) {
    // One sample every 10 s: the reload happens between two of them.
    DaemonFixture f(sim_options("[Sensor]\nSampleRate=0.1\n", {"spin 0"}));
    const double before = f.client().get_double("FieldStrength");
    const std::uint64_t stamp = f.client().get_u64("TimestampUSec");
    f.write_config("[Sensor]\nSampleRate=0.1\nGain=820\n");
    f.reload();
    // Logged in the reload, just before the last sample is shown again through the new settings.
    ASSERT_TRUE(eventually([&] { return f.daemon_log().find("calibration not reloaded") != std::string::npos; }, 5s));
    ASSERT_EQ(f.client().get_u64("TimestampUSec"), stamp) << "still the sample from before the reload";
    EXPECT_DOUBLE_EQ(f.client().get_double("FieldStrength"), before)
        << "its counts keep the gain they were taken at (820/1090 would change it by a third)";
}

// Outside systemd stderr may be a pipe whose reader is gone: SIGPIPE killed the daemon.
TEST(DbusHardening, AClosedStderrPipeDoesNotKillTheDaemon) {
    DaemonFixture f;  // for the bus; the daemon under test is a second one with its own name
    f.stop();
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        ::dup2(pipe_fds[1], STDERR_FILENO);
        ::close(pipe_fds[0]);
        ::setenv("MAGCALD_SIM_CONTROL", f.dir().file("control").c_str(), 1);
        ::execl(magcald_binary().c_str(), "magcald", "run", "--device", "sim", "--bus", f.address().c_str(),
                "--config", f.config_path().c_str(), "--verbose", static_cast<char*>(nullptr));
        ::_exit(127);
    }
    ::close(pipe_fds[1]);
    ::close(pipe_fds[0]);  // the reader goes away; every log line now meets a closed pipe
    EXPECT_TRUE(eventually([&] { return f.client().name_has_owner(kBusName); }, 20s));
    ::kill(pid, SIGHUP);  // more log lines, each one into the closed pipe
    // It goes on sampling after the reload: a second of new samples.
    const std::uint64_t stamp = f.client().get_u64("TimestampUSec");
    EXPECT_TRUE(eventually([&] { return f.client().get_u64("TimestampUSec") > stamp + 1'000'000; }, 10s));
    int status = 0;
    EXPECT_EQ(::waitpid(pid, &status, WNOHANG), 0) << "still running";
    EXPECT_EQ(f.client().get_string("State"), "running");
    ::kill(pid, SIGTERM);
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status)) << "it ended by SIGTERM's clean exit, not a signal";
}

}  // namespace
}  // namespace magcald::testing
