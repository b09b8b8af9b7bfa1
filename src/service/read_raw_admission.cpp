#include "magcald/service/read_raw_admission.hpp"

#include <fmt/format.h>

namespace magcald::service {

std::optional<std::string> ReadRawAdmission::refusal(const std::string& caller) const {
    if (total_ >= kMaxPendingReadRaw)
        return fmt::format("{} ReadRaw calls are waiting already (at most {}): try again shortly", total_,
                           kMaxPendingReadRaw);
    if (const std::uint32_t mine = pending_of(caller); mine >= kMaxPendingReadRawPerCaller)
        return fmt::format("this caller has {} ReadRaw calls waiting (at most {}); wait for their replies", mine,
                           kMaxPendingReadRawPerCaller);
    return std::nullopt;
}

void ReadRawAdmission::admit(const std::string& caller) {
    ++pending_[caller];
    ++total_;
}

void ReadRawAdmission::release(const std::string& caller) {
    const auto found = pending_.find(caller);
    if (found == pending_.end()) return;
    --total_;
    if (--found->second == 0) pending_.erase(found);
}

std::uint32_t ReadRawAdmission::pending_of(const std::string& caller) const {
    const auto found = pending_.find(caller);
    return found == pending_.end() ? 0 : found->second;
}

}  // namespace magcald::service
