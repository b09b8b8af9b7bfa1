// Who may start one more waiting ReadRaw call: the bounds on what callers can make the daemon
// hold, per caller (a unique bus name), per user id and in all, with places no ordinary user
// can take from root and group magcald. Pure bookkeeping: no bus.
//
// The bus's own limits bound the rest: each caller with a waiting call is tracked (one match
// rule on the daemon's connection), and the system bus allows 512 match rules a connection.
// A caller is tracked only while it has a call waiting, so at most kMaxPendingReadRaw are.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace magcald::service {

inline constexpr std::uint32_t kMaxPendingReadRawPerCaller = 4;
inline constexpr std::uint32_t kMaxPendingReadRaw = 64;
// A user who is not root nor in group magcald: at most this many waiting calls over all its
// connections, and all such users together at most kMaxPendingReadRaw - kReadRawReservedForWriters
// (so a calibration through the daemon always gets its calls in).
inline constexpr std::uint32_t kMaxPendingReadRawPerUser = 8;
inline constexpr std::uint32_t kReadRawReservedForWriters = 16;

class ReadRawAdmission {
public:
    // Why the call may not wait, or nullopt: it may. `writer`: root or group magcald.
    std::optional<std::string> refusal(const std::string& caller, uid_t uid, bool writer) const;
    void admit(const std::string& caller, uid_t uid, bool writer);
    // A call of `caller`'s ended (answered, timed out, or its caller left).
    void release(const std::string& caller);

    std::uint32_t pending() const { return total_; }
    std::uint32_t pending_of(const std::string& caller) const;
    // The callers with a call waiting: the ones the daemon tracks on the bus.
    std::size_t callers() const { return callers_.size(); }

private:
    struct CallerState {
        uid_t uid = 0;
        bool writer = false;
        std::uint32_t pending = 0;
    };
    std::map<std::string, CallerState> callers_;
    std::map<uid_t, std::uint32_t> per_user_;  // users who are not writers
    std::uint32_t total_ = 0;
    std::uint32_t others_ = 0;  // calls of users who are not writers
};

}  // namespace magcald::service
