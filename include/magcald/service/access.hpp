// Who may change the daemon's calibration: root, and members of group magcald.
#pragma once

#include <sys/types.h>

#include <optional>
#include <span>

namespace magcald::service {

// Group whose members (besides root) may call SetCalibration and ReloadCalibration.
inline constexpr const char* kPrivilegedGroup = "magcald";

// Whether a caller may use the writing methods: root, or a member of the group
// (primary or supplementary). No group (it does not exist here) means root only.
bool may_write(uid_t euid, gid_t egid, std::span<const gid_t> supplementary_gids,
               std::optional<gid_t> privileged_gid);

// The gid of kPrivilegedGroup, nullopt when the group does not exist on this system.
std::optional<gid_t> privileged_group_id();

}  // namespace magcald::service
