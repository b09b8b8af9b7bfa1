// Who may start one more waiting ReadRaw call: the bounds on what callers can make the daemon
// hold, per caller (a unique bus name) and in all. Pure bookkeeping: no bus.
//
// The bus's own limits bound the rest: each caller with a waiting call is tracked (one match
// rule on the daemon's connection), and the system bus allows 512 match rules a connection.
// A caller is tracked only while it has a call waiting, so at most kMaxPendingReadRaw are.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace magcald::service {

inline constexpr std::uint32_t kMaxPendingReadRawPerCaller = 4;
inline constexpr std::uint32_t kMaxPendingReadRaw = 64;

class ReadRawAdmission {
public:
    // Why the call may not wait, or nullopt: it may.
    std::optional<std::string> refusal(const std::string& caller) const;
    void admit(const std::string& caller);
    // A call of `caller`'s ended (answered, timed out, or its caller left).
    void release(const std::string& caller);

    std::uint32_t pending() const { return total_; }
    std::uint32_t pending_of(const std::string& caller) const;
    // The callers with a call waiting: the ones the daemon tracks on the bus.
    std::size_t callers() const { return pending_.size(); }

private:
    std::map<std::string, std::uint32_t> pending_;  // callers with calls waiting
    std::uint32_t total_ = 0;
};

}  // namespace magcald::service
