// Who may start one more waiting ReadRaw call: the bounds on what callers can make the daemon
// hold, per caller (a unique bus name), per user (the caller's uid, as the bus vouches for it)
// and in all, with places no ordinary user can take. Pure bookkeeping: no bus.
//
// Why per user: one user with 16 connections of 4 calls each once held all 64 places, and root's
// and group magcald's calls (`magcald calibrate` through the daemon) were refused (issue #22,
// finding 2). An ordinary user now holds at most 16; ordinary users together at most 48; the
// last 16 are root's and group magcald's (the writers': access.hpp's may_write).
//
// Callers leaving are seen by one match rule for all of them (dbus_object.cpp), not a rule per
// caller: the system bus allows 512 match rules a connection.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace magcald::service {

inline constexpr std::uint32_t kMaxPendingReadRawPerCaller = 4;
inline constexpr std::uint32_t kMaxPendingReadRawPerUser = 16;   // an ordinary user's, all connections
inline constexpr std::uint32_t kMaxPendingReadRaw = 64;
inline constexpr std::uint32_t kReadRawPlacesForWriters = 16;    // of the 64: root's and group magcald's only

// Who calls, as the bus vouches for it.
struct ReadRawCaller {
    std::string name;       // the unique bus name
    uid_t uid = 0;
    bool writer = false;    // root or group magcald
};

class ReadRawAdmission {
public:
    // Why the call may not wait, or nullopt: it may.
    std::optional<std::string> refusal(const ReadRawCaller& caller) const;
    // The part of refusal() that needs no identity (the total, the caller's own): asked first,
    // so that a flood past the bounds costs no question to the bus.
    std::optional<std::string> refusal_by_name(const std::string& name) const;
    void admit(const ReadRawCaller& caller);
    // A call of the caller named `name` ended (answered, timed out, or its caller left).
    void release(const std::string& name);

    std::uint32_t pending() const { return total_; }
    std::uint32_t pending_of(const std::string& name) const;
    std::uint32_t pending_of_user(uid_t uid) const;
    // The callers with a call waiting: the ones the daemon tracks on the bus.
    std::size_t callers() const { return pending_.size(); }

private:
    struct Waiting {
        uid_t uid = 0;
        bool writer = false;
        std::uint32_t calls = 0;
    };
    std::map<std::string, Waiting> pending_;   // callers with calls waiting
    std::map<uid_t, std::uint32_t> per_user_;  // ordinary users with calls waiting
    std::uint32_t total_ = 0;
    std::uint32_t ordinary_ = 0;               // of total_: ordinary users' calls
};

}  // namespace magcald::service
