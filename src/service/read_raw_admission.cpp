#include "magcald/service/read_raw_admission.hpp"

#include <fmt/format.h>

namespace magcald::service {

namespace {
constexpr std::uint32_t kMaxPendingReadRawOrdinary = kMaxPendingReadRaw - kReadRawPlacesForWriters;
static_assert(kMaxPendingReadRawPerUser <= kMaxPendingReadRawOrdinary);
}  // namespace

std::optional<std::string> ReadRawAdmission::refusal_by_name(const std::string& name) const {
    if (total_ >= kMaxPendingReadRaw)
        return fmt::format("{} ReadRaw calls are waiting already (at most {}): try again shortly", total_,
                           kMaxPendingReadRaw);
    if (const std::uint32_t mine = pending_of(name); mine >= kMaxPendingReadRawPerCaller)
        return fmt::format("this caller has {} ReadRaw calls waiting (at most {}); wait for their replies", mine,
                           kMaxPendingReadRawPerCaller);
    return std::nullopt;
}

std::optional<std::string> ReadRawAdmission::refusal(const ReadRawCaller& caller) const {
    if (auto by_name = refusal_by_name(caller.name)) return by_name;
    if (caller.writer) return std::nullopt;
    if (ordinary_ >= kMaxPendingReadRawOrdinary)
        return fmt::format("{} ReadRaw calls of ordinary users are waiting already (at most {}; the other {} are "
                           "kept for root and group magcald): try again shortly",
                           ordinary_, kMaxPendingReadRawOrdinary, kReadRawPlacesForWriters);
    if (const std::uint32_t users = pending_of_user(caller.uid); users >= kMaxPendingReadRawPerUser)
        return fmt::format("user {} has {} ReadRaw calls waiting on all its connections (at most {} a user); wait "
                           "for their replies",
                           static_cast<unsigned>(caller.uid), users, kMaxPendingReadRawPerUser);
    return std::nullopt;
}

void ReadRawAdmission::admit(const ReadRawCaller& caller) {
    Waiting& waiting = pending_[caller.name];
    // A unique name is one connection, of one user, for its whole life: the first call's
    // identity stands.
    if (waiting.calls == 0) {
        waiting.uid = caller.uid;
        waiting.writer = caller.writer;
    }
    ++waiting.calls;
    ++total_;
    if (!waiting.writer) {
        ++per_user_[waiting.uid];
        ++ordinary_;
    }
}

void ReadRawAdmission::release(const std::string& name) {
    const auto found = pending_.find(name);
    if (found == pending_.end()) return;
    --total_;
    if (!found->second.writer) {
        --ordinary_;
        const auto user = per_user_.find(found->second.uid);
        if (user != per_user_.end() && --user->second == 0) per_user_.erase(user);
    }
    if (--found->second.calls == 0) pending_.erase(found);
}

std::uint32_t ReadRawAdmission::pending_of(const std::string& name) const {
    const auto found = pending_.find(name);
    return found == pending_.end() ? 0 : found->second.calls;
}

std::uint32_t ReadRawAdmission::pending_of_user(uid_t uid) const {
    const auto found = per_user_.find(uid);
    return found == per_user_.end() ? 0 : found->second;
}

}  // namespace magcald::service
