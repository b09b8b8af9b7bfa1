#include "magcald/service/read_raw_admission.hpp"

#include <fmt/format.h>

namespace magcald::service {

std::optional<std::string> ReadRawAdmission::refusal(const std::string& caller, uid_t uid, bool writer) const {
    if (total_ >= kMaxPendingReadRaw)
        return fmt::format("{} ReadRaw calls are waiting already (at most {}): try again shortly", total_,
                           kMaxPendingReadRaw);
    if (const std::uint32_t mine = pending_of(caller); mine >= kMaxPendingReadRawPerCaller)
        return fmt::format("this caller has {} ReadRaw calls waiting (at most {}); wait for their replies", mine,
                           kMaxPendingReadRawPerCaller);
    if (writer) return std::nullopt;
    const auto user = per_user_.find(uid);
    if (const std::uint32_t users = user == per_user_.end() ? 0 : user->second; users >= kMaxPendingReadRawPerUser)
        return fmt::format("user {} has {} ReadRaw calls waiting over its connections (at most {} for a user who is "
                           "not root nor in group magcald); wait for their replies",
                           static_cast<unsigned>(uid), users, kMaxPendingReadRawPerUser);
    if (others_ >= kMaxPendingReadRaw - kReadRawReservedForWriters)
        return fmt::format("{} ReadRaw calls of users who are not root nor in group magcald are waiting already (at "
                           "most {}; the other {} are kept for calibrations): try again shortly",
                           others_, kMaxPendingReadRaw - kReadRawReservedForWriters, kReadRawReservedForWriters);
    return std::nullopt;
}

void ReadRawAdmission::admit(const std::string& caller, uid_t uid, bool writer) {
    CallerState& state = callers_[caller];
    state.uid = uid;
    state.writer = writer;
    ++state.pending;
    ++total_;
    if (!writer) {
        ++per_user_[uid];
        ++others_;
    }
}

void ReadRawAdmission::release(const std::string& caller) {
    const auto found = callers_.find(caller);
    if (found == callers_.end() || found->second.pending == 0) return;
    CallerState& state = found->second;
    --state.pending;
    --total_;
    if (!state.writer) {
        --others_;
        if (const auto user = per_user_.find(state.uid); user != per_user_.end() && --user->second == 0)
            per_user_.erase(user);
    }
    if (state.pending == 0) callers_.erase(found);
}

std::uint32_t ReadRawAdmission::pending_of(const std::string& caller) const {
    const auto found = callers_.find(caller);
    return found == callers_.end() ? 0 : found->second.pending;
}

}  // namespace magcald::service
