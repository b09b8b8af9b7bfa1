// The ReadRaw samples: one ring, reads as start and count; completions in order; a cancel
// forgets a read; the work per sample does not grow with the waiting reads.
#include "magcald/service/raw_read_queue.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace magcald::service {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

RawCounts sample(int i) { return {static_cast<std::int16_t>(i), static_cast<std::int16_t>(-i), 7}; }

TEST(RawReadQueue, AReadGetsTheNextCountSamplesInOrder) {
    RawReadQueue queue(100);
    std::vector<RawReadQueue::Id> done;
    queue.push(sample(0), done);  // before the read: not its sample
    const auto id = queue.start(3);
    queue.push(sample(1), done);
    queue.push(sample(2), done);
    EXPECT_THAT(done, IsEmpty());
    EXPECT_EQ(queue.received(id), 2u);
    queue.push(sample(3), done);
    EXPECT_THAT(done, ElementsAre(id));
    EXPECT_THAT(queue.samples(id), ElementsAre(sample(1), sample(2), sample(3)));
    queue.cancel(id);
    EXPECT_EQ(queue.pending(), 0u);
}

TEST(RawReadQueue, ReadsOfDifferentLengthsCompleteWhenTheirLastSampleArrives) {
    RawReadQueue queue(1000);
    std::vector<RawReadQueue::Id> done;
    const auto long_read = queue.start(1000);
    const auto short_read = queue.start(2);
    queue.push(sample(1), done);
    const auto later = queue.start(1);
    queue.push(sample(2), done);
    EXPECT_THAT(done, ElementsAre(short_read, later));
    for (const auto id : done) queue.cancel(id);
    done.clear();
    for (int i = 3; i <= 1000; ++i) queue.push(sample(i), done);
    EXPECT_THAT(done, ElementsAre(long_read));
    const auto all = queue.samples(long_read);
    ASSERT_EQ(all.size(), 1000u);
    EXPECT_EQ(all.front(), sample(1));
    EXPECT_EQ(all.back(), sample(1000)) << "the ring holds exactly a longest read";
}

TEST(RawReadQueue, ACancelledReadNeverCompletesAndUnknownIdsAreIgnored) {
    RawReadQueue queue(10);
    std::vector<RawReadQueue::Id> done;
    const auto gone = queue.start(1);
    const auto kept = queue.start(1);
    queue.cancel(gone);
    queue.cancel(gone);
    queue.cancel(12345);
    queue.push(sample(1), done);
    EXPECT_THAT(done, ElementsAre(kept));
    EXPECT_THAT(queue.samples(gone), IsEmpty());
    EXPECT_EQ(queue.received(gone), 0u) << "a sample arrived, but not for a cancelled read";
    EXPECT_EQ(queue.received(12345), 0u);
    EXPECT_EQ(queue.received(kept), 1u);
    EXPECT_EQ(queue.wanted(gone), 0u);
    EXPECT_EQ(queue.wanted(kept), 1u);
}

TEST(RawReadQueue, CountsAreClampedToTheRing) {
    RawReadQueue queue(5);
    const auto id = queue.start(500);
    EXPECT_EQ(queue.wanted(id), 5u);
    EXPECT_EQ(queue.wanted(queue.start(0)), 1u);
}

}  // namespace
}  // namespace magcald::service
