#include "magcald/service/access.hpp"

#include <grp.h>

#include <algorithm>
#include <vector>

namespace magcald::service {

bool may_write(uid_t euid, gid_t egid, std::span<const gid_t> supplementary_gids,
               std::optional<gid_t> privileged_gid) {
    if (euid == 0) return true;
    if (!privileged_gid) return false;
    if (egid == *privileged_gid) return true;
    return std::find(supplementary_gids.begin(), supplementary_gids.end(), *privileged_gid) !=
           supplementary_gids.end();
}

std::optional<gid_t> privileged_group_id() {
    group entry{};
    group* result = nullptr;
    std::vector<char> buffer(4096);
    if (::getgrnam_r(kPrivilegedGroup, &entry, buffer.data(), buffer.size(), &result) != 0 || !result)
        return std::nullopt;
    return result->gr_gid;
}

}  // namespace magcald::service
