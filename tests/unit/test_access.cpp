// Who may change the calibration: root, and users whose groups include magcald.
#include "magcald/service/access.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <unistd.h>
#include <vector>

namespace magcald::service {
namespace {

TEST(Access, WritersAreRootOrMembersOfTheGroup) {
    const std::vector<gid_t> groups{100, 200};
    EXPECT_TRUE(may_write(0, {}, std::nullopt)) << "root, even where the group does not exist";
    EXPECT_FALSE(may_write(1000, groups, std::nullopt));
    EXPECT_TRUE(may_write(1000, groups, 200));
    EXPECT_TRUE(may_write(1000, std::vector<gid_t>{300}, 300));
    EXPECT_FALSE(may_write(1000, groups, 300));
    EXPECT_FALSE(may_write(65534, {}, 300));
}

// The groups come from the user database (as the bus policy's group rules do), not from the
// calling process.
TEST(Access, GroupsOfAUserComeFromTheUserDatabase) {
    const std::vector<gid_t> root = group_ids_of_user(0);
    EXPECT_NE(std::find(root.begin(), root.end(), 0u), root.end()) << "root's primary group";
    EXPECT_TRUE(group_ids_of_user(4'000'000'000u).empty()) << "an unknown user has no groups";
}

// The privileged group is looked up by name in the group database: every system has a group
// root with gid 0, and none has this name (magcald's own group is absent on test machines, so
// the lookup is tested through a name that is there and one that is not).
TEST(Access, AGroupIsFoundByItsNameAndAMissingOneIsNone) {
    EXPECT_EQ(group_id_named("root"), std::optional<gid_t>(0));
    EXPECT_EQ(group_id_named("magcald-test-no-such-group"), std::nullopt);
    EXPECT_EQ(privileged_group_id(), group_id_named(kPrivilegedGroup)) << "the same lookup, for magcald";
}

}  // namespace
}  // namespace magcald::service
