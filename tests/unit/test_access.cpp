// Who may change the calibration.
#include "magcald/service/access.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace magcald::service {
namespace {

TEST(Access, WritersAreRootOrTheGroup) {
    const std::vector<gid_t> groups{100, 200};
    EXPECT_TRUE(may_write(0, 0, {}, std::nullopt));
    EXPECT_FALSE(may_write(1000, 1000, groups, std::nullopt));
    EXPECT_TRUE(may_write(1000, 1000, groups, 200));
    EXPECT_TRUE(may_write(1000, 300, {}, 300));
    EXPECT_FALSE(may_write(1000, 1000, groups, 300));
    EXPECT_FALSE(may_write(65534, 65534, {}, 300));
}

}  // namespace
}  // namespace magcald::service
