// The bounds on waiting ReadRaw calls, per caller, per user and in all, the places kept for
// root and group magcald (issue #22, finding 2), and which callers the daemon tracks on the bus:
// only those with a call waiting (issue #22, finding 3).
#include "magcald/service/read_raw_admission.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace magcald::service {
namespace {

using ::testing::HasSubstr;

ReadRawCaller ordinary(std::uint32_t connection, uid_t uid = 1000) {
    return {":1." + std::to_string(connection), uid, false};
}
ReadRawCaller writer(std::uint32_t connection, uid_t uid = 0) { return {":2." + std::to_string(connection), uid, true}; }

// Admits `calls` calls of `caller`, each asked first; false at the first refusal.
bool admit_all(ReadRawAdmission& admission, const ReadRawCaller& caller, std::uint32_t calls) {
    for (std::uint32_t i = 0; i < calls; ++i) {
        if (admission.refusal(caller)) return false;
        admission.admit(caller);
    }
    return true;
}

TEST(ReadRawAdmission, BoundsEachCallerAndTheTotal) {
    ReadRawAdmission admission;
    ASSERT_TRUE(admit_all(admission, writer(1), kMaxPendingReadRawPerCaller));
    EXPECT_THAT(admission.refusal(writer(1)).value_or(""), HasSubstr("this caller has 4 ReadRaw calls waiting (at most 4)"));
    for (std::uint32_t c = 2; admission.pending() < kMaxPendingReadRaw; ++c)
        ASSERT_TRUE(admit_all(admission, writer(c), kMaxPendingReadRawPerCaller)) << c;
    EXPECT_THAT(admission.refusal(writer(99)).value_or(""), HasSubstr("64 ReadRaw calls are waiting already (at most 64)"));
    admission.release(":2.1");
    EXPECT_EQ(admission.refusal(writer(99)), std::nullopt) << "a reply frees a place";
}

TEST(ReadRawAdmission, OneOrdinaryUserHoldsSixteenOnAllItsConnections) {
    ReadRawAdmission admission;
    for (std::uint32_t c = 1; c <= 4; ++c) ASSERT_TRUE(admit_all(admission, ordinary(c), 4));
    EXPECT_EQ(admission.pending_of_user(1000), 16u);
    EXPECT_THAT(admission.refusal(ordinary(5)).value_or(""),
                HasSubstr("user 1000 has 16 ReadRaw calls waiting on all its connections (at most 16 a user)"));
    EXPECT_EQ(admission.refusal(ordinary(6, 1001)), std::nullopt) << "another user is not held back by it";
    EXPECT_EQ(admission.refusal(writer(1)), std::nullopt) << "nor root";
    admission.release(":1.2");
    EXPECT_EQ(admission.refusal(ordinary(5)), std::nullopt) << "a reply gives the user a place again";
}

TEST(ReadRawAdmission, OrdinaryUsersTogetherLeaveSixteenPlacesToRootAndGroupMagcald) {
    ReadRawAdmission admission;
    // Twelve users of four calls each: 48, all ordinary users may hold.
    for (std::uint32_t c = 1; c <= 12; ++c) ASSERT_TRUE(admit_all(admission, ordinary(c, 1000 + c), 4)) << c;
    EXPECT_THAT(admission.refusal(ordinary(13, 2000)).value_or(""),
                HasSubstr("48 ReadRaw calls of ordinary users are waiting already (at most 48; the other 16 are kept "
                          "for root and group magcald)"));
    // The writers take the last 16 (a member of group magcald is a writer whatever its uid).
    for (std::uint32_t c = 1; c <= 4; ++c) ASSERT_TRUE(admit_all(admission, writer(c, c == 1 ? 0 : 1100), 4)) << c;
    EXPECT_EQ(admission.pending(), kMaxPendingReadRaw);
    EXPECT_THAT(admission.refusal(writer(5)).value_or(""), HasSubstr("64 ReadRaw calls are waiting already"));
    // A writer's reply frees a place no ordinary user may take; an ordinary one's, one it may.
    admission.release(":2.1");
    EXPECT_TRUE(admission.refusal(ordinary(13, 2000)).has_value());
    admission.release(":1.1");
    EXPECT_EQ(admission.refusal(ordinary(13, 2000)), std::nullopt);
}

TEST(ReadRawAdmission, ACallerIsKeptOnlyWhileItHasACallWaiting) {
    ReadRawAdmission admission;
    admission.admit(ordinary(1));
    admission.admit(ordinary(1));
    admission.admit(ordinary(2));
    EXPECT_EQ(admission.callers(), 2u);
    admission.release(":1.1");
    EXPECT_EQ(admission.pending_of(":1.1"), 1u);
    admission.release(":1.1");
    admission.release(":1.2");
    EXPECT_EQ(admission.callers(), 0u) << "a caller with nothing waiting is not tracked";
    EXPECT_EQ(admission.pending(), 0u);
    EXPECT_EQ(admission.pending_of_user(1000), 0u);
    admission.release(":1.2");  // an unknown caller: nothing happens
    EXPECT_EQ(admission.pending(), 0u);
}

}  // namespace
}  // namespace magcald::service
