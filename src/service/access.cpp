#include "magcald/service/access.hpp"

#include <grp.h>
#include <pwd.h>

#include <algorithm>
#include <vector>

namespace magcald::service {

bool may_write(uid_t uid, std::span<const gid_t> group_ids, std::optional<gid_t> privileged_gid) {
    if (uid == 0) return true;
    if (!privileged_gid) return false;
    return std::find(group_ids.begin(), group_ids.end(), *privileged_gid) != group_ids.end();
}

std::vector<gid_t> group_ids_of_user(uid_t uid) {
    passwd entry{};
    passwd* result = nullptr;
    std::vector<char> buffer(16384);
    if (::getpwuid_r(uid, &entry, buffer.data(), buffer.size(), &result) != 0 || !result) return {};
    std::vector<gid_t> groups(64);
    int count = static_cast<int>(groups.size());
    if (::getgrouplist(result->pw_name, result->pw_gid, groups.data(), &count) < 0) {
        // Too small: getgrouplist said how many there are. Once more with that size.
        if (count <= static_cast<int>(groups.size()) || count > 65536) return {result->pw_gid};
        groups.resize(static_cast<std::size_t>(count));
        if (::getgrouplist(result->pw_name, result->pw_gid, groups.data(), &count) < 0) return {result->pw_gid};
    }
    groups.resize(static_cast<std::size_t>(count));
    return groups;
}

std::optional<gid_t> group_id_named(const char* name) {
    group entry{};
    group* result = nullptr;
    std::vector<char> buffer(4096);
    if (::getgrnam_r(name, &entry, buffer.data(), buffer.size(), &result) != 0 || !result) return std::nullopt;
    return result->gr_gid;
}

std::optional<gid_t> privileged_group_id() { return group_id_named(kPrivilegedGroup); }

}  // namespace magcald::service
