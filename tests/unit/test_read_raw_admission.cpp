// The bounds on waiting ReadRaw calls, per caller and in all, and which callers the daemon
// tracks on the bus: only those with a call waiting (issue #22, finding 3).
#include "magcald/service/read_raw_admission.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace magcald::service {
namespace {

using ::testing::HasSubstr;

TEST(ReadRawAdmission, BoundsEachCallerAndTheTotal) {
    ReadRawAdmission admission;
    for (std::uint32_t i = 0; i < kMaxPendingReadRawPerCaller; ++i) {
        ASSERT_EQ(admission.refusal(":1.1"), std::nullopt);
        admission.admit(":1.1");
    }
    EXPECT_THAT(admission.refusal(":1.1").value_or(""), HasSubstr("this caller has 4 ReadRaw calls waiting (at most 4)"));
    for (std::uint32_t c = 2; admission.pending() < kMaxPendingReadRaw; ++c)
        for (std::uint32_t i = 0; i < kMaxPendingReadRawPerCaller; ++i) admission.admit(":1." + std::to_string(c));
    EXPECT_THAT(admission.refusal(":9.9").value_or(""), HasSubstr("64 ReadRaw calls are waiting already (at most 64)"));
    admission.release(":1.1");
    EXPECT_EQ(admission.refusal(":9.9"), std::nullopt) << "a reply frees a place";
}

TEST(ReadRawAdmission, ACallerIsKeptOnlyWhileItHasACallWaiting) {
    ReadRawAdmission admission;
    admission.admit(":1.1");
    admission.admit(":1.1");
    admission.admit(":1.2");
    EXPECT_EQ(admission.callers(), 2u);
    admission.release(":1.1");
    EXPECT_EQ(admission.pending_of(":1.1"), 1u);
    admission.release(":1.1");
    admission.release(":1.2");
    EXPECT_EQ(admission.callers(), 0u) << "a caller with nothing waiting is not tracked";
    EXPECT_EQ(admission.pending(), 0u);
    admission.release(":1.2");  // an unknown caller: nothing happens
    EXPECT_EQ(admission.pending(), 0u);
}

}  // namespace
}  // namespace magcald::service
