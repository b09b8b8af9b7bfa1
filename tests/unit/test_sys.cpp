// The sys layer: the one file-descriptor owner and the clocks.
#include "magcald/sys/clock.hpp"
#include "magcald/sys/unique_fd.hpp"

#include <gtest/gtest.h>

#include <cerrno>
#include <fcntl.h>
#include <unistd.h>

namespace magcald::sys {
namespace {

TEST(UniqueFd, ClosesOnceAndMovesOwnership) {
    int raw = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    ASSERT_GE(raw, 0);
    {
        UniqueFd first(raw);
        UniqueFd second(std::move(first));
        EXPECT_FALSE(first.valid());
        EXPECT_EQ(second.get(), raw);
        UniqueFd third;
        third = std::move(second);
        EXPECT_EQ(third.get(), raw);
        EXPECT_NE(::fcntl(raw, F_GETFD), -1) << "still open while owned";
    }
    EXPECT_EQ(::fcntl(raw, F_GETFD), -1) << "closed when the owner went away";
    EXPECT_EQ(errno, EBADF);
}

TEST(UniqueFd, ResetClosesTheOldDescriptorAndReleaseGivesItUp) {
    const int a = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    const int b = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    UniqueFd fd(a);
    fd.reset(b);
    EXPECT_EQ(::fcntl(a, F_GETFD), -1) << "reset closed the old one";
    EXPECT_EQ(fd.release(), b);
    EXPECT_FALSE(fd);
    EXPECT_NE(::fcntl(b, F_GETFD), -1) << "release did not close";
    UniqueFd again(b);
    EXPECT_EQ(again.close_checked(), 0);
    EXPECT_FALSE(again);
    EXPECT_EQ(::fcntl(b, F_GETFD), -1);
}

TEST(Clock, MonotonicNeverGoesBackAndRealtimeIsAfter2025) {
    const std::uint64_t first = monotonic_usec();
    const std::uint64_t second = monotonic_usec();
    EXPECT_LE(first, second);
    EXPECT_GT(realtime_usec(), 1'735'689'600'000'000u);  // 2025-01-01T00:00:00Z
}

}  // namespace
}  // namespace magcald::sys
