// Who may change the daemon's calibration: root, and members of group magcald.
#pragma once

#include <sys/types.h>

#include <optional>
#include <span>
#include <vector>

namespace magcald::service {

// Group whose members (besides root) may call SetCalibration and ReloadCalibration.
inline constexpr const char* kPrivilegedGroup = "magcald";

// Whether a caller may use the writing methods: root, or a user whose groups (primary or
// supplementary) include the privileged group. No group (it does not exist here) means root only.
bool may_write(uid_t uid, std::span<const gid_t> group_ids, std::optional<gid_t> privileged_gid);

// The groups of a user in the user database (primary and supplementary); empty when the
// user is unknown.
std::vector<gid_t> group_ids_of_user(uid_t uid);

// The gid of the group called `name` in the group database, nullopt when there is none.
std::optional<gid_t> group_id_named(const char* name);

// The gid of kPrivilegedGroup, nullopt when the group does not exist on this system.
std::optional<gid_t> privileged_group_id();

}  // namespace magcald::service
