// The bounds on waiting ReadRaw calls: per caller, per user, in all, and the places kept for
// root and group magcald (issue #22, finding 2: one user's 16 connections held all 64).
#include "magcald/service/read_raw_admission.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace magcald::service {
namespace {

using ::testing::HasSubstr;

constexpr uid_t kNobody = 65534;

TEST(ReadRawAdmission, OneOrdinaryUserCannotHoldMoreThanItsShareOverManyConnections) {
    ReadRawAdmission admission;
    for (int connection = 0; connection < 2; ++connection)
        for (std::uint32_t i = 0; i < kMaxPendingReadRawPerCaller; ++i) {
            const std::string caller = ":1." + std::to_string(connection);
            ASSERT_EQ(admission.refusal(caller, kNobody, false), std::nullopt);
            admission.admit(caller, kNobody, false);
        }
    const auto refused = admission.refusal(":1.9", kNobody, false);
    ASSERT_TRUE(refused.has_value()) << "a third connection of the same user";
    EXPECT_THAT(*refused, HasSubstr("user 65534 has 8 ReadRaw calls waiting over its connections (at most 8"));
    EXPECT_EQ(admission.refusal(":1.9", 1000, false), std::nullopt) << "another user is not held up";
    admission.release(":1.0");
    EXPECT_EQ(admission.refusal(":1.9", kNobody, false), std::nullopt) << "a reply frees a place";
}

TEST(ReadRawAdmission, OrdinaryUsersTogetherLeaveThePlacesKeptForCalibrations) {
    ReadRawAdmission admission;
    const std::uint32_t others = kMaxPendingReadRaw - kReadRawReservedForWriters;
    for (std::uint32_t i = 0; i < others; ++i) {
        const uid_t uid = 2000 + i / kMaxPendingReadRawPerUser;
        const std::string caller = ":2." + std::to_string(i / kMaxPendingReadRawPerCaller);
        ASSERT_EQ(admission.refusal(caller, uid, false), std::nullopt) << i;
        admission.admit(caller, uid, false);
    }
    const auto refused = admission.refusal(":3.0", 9999, false);
    ASSERT_TRUE(refused.has_value());
    EXPECT_THAT(*refused, HasSubstr("48 ReadRaw calls of users who are not root nor in group magcald are waiting"));
    // Root (or group magcald) still gets its calls in, up to the total.
    for (std::uint32_t i = 0; i < kReadRawReservedForWriters; ++i) {
        const std::string caller = ":4." + std::to_string(i / kMaxPendingReadRawPerCaller);
        ASSERT_EQ(admission.refusal(caller, 0, true), std::nullopt) << i;
        admission.admit(caller, 0, true);
    }
    const auto full = admission.refusal(":4.9", 0, true);
    ASSERT_TRUE(full.has_value());
    EXPECT_THAT(*full, HasSubstr("64 ReadRaw calls are waiting already (at most 64)"));
    EXPECT_EQ(admission.pending(), kMaxPendingReadRaw);
}

TEST(ReadRawAdmission, ACallerIsKeptOnlyWhileItHasACallWaiting) {
    ReadRawAdmission admission;
    admission.admit(":1.1", 0, true);
    admission.admit(":1.1", 0, true);
    admission.admit(":1.2", kNobody, false);
    EXPECT_EQ(admission.callers(), 2u);
    EXPECT_THAT(admission.refusal(":1.1", 0, true).value_or(""), ::testing::IsEmpty());
    admission.release(":1.1");
    EXPECT_EQ(admission.pending_of(":1.1"), 1u);
    admission.release(":1.1");
    admission.release(":1.2");
    EXPECT_EQ(admission.callers(), 0u) << "a caller with nothing waiting is not tracked";
    EXPECT_EQ(admission.pending(), 0u);
    admission.release(":1.2");  // an unknown caller: nothing happens
    EXPECT_EQ(admission.pending(), 0u);
    // Per caller, whoever it is.
    for (std::uint32_t i = 0; i < kMaxPendingReadRawPerCaller; ++i) admission.admit(":1.5", 0, true);
    EXPECT_THAT(admission.refusal(":1.5", 0, true).value_or(""), HasSubstr("this caller has 4 ReadRaw calls waiting"));
}

}  // namespace
}  // namespace magcald::service
