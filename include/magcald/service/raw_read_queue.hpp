// The raw samples waiting ReadRaw calls collect, kept once: a ring of the last samples and,
// per call, only where its samples start and how many it wants. A new sample costs the same
// however many calls wait (a push and a look at the earliest completion), and the memory is
// fixed by the ring, not by the callers. Pure: no bus, no clock.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <vector>

namespace magcald::service {

using RawCounts = std::array<std::int16_t, 3>;

class RawReadQueue {
public:
    using Id = std::uint64_t;

    // `max_count`: the most samples one read may ask for (the ring holds that many).
    explicit RawReadQueue(std::uint32_t max_count);

    // A read of `count` (1..max_count) samples, starting with the next one pushed.
    Id start(std::uint32_t count);
    // Forgets a read (done, timed out, or its caller left). Unknown ids are ignored.
    void cancel(Id id);
    // A new sample; the reads it completed are appended to `completed`, oldest first.
    void push(const RawCounts& counts, std::vector<Id>& completed);

    // The samples a read has got so far (all of them once it completed), oldest first.
    std::vector<RawCounts> samples(Id id) const;
    std::uint32_t received(Id id) const;
    std::uint32_t wanted(Id id) const;
    std::size_t pending() const { return reads_.size(); }

private:
    struct Read {
        std::uint64_t first = 0;  // sequence number of its first sample
        std::uint32_t count = 0;
    };

    std::vector<RawCounts> ring_;
    std::uint64_t next_ = 0;  // sequence number of the next sample
    Id next_id_ = 1;
    std::map<Id, Read> reads_;
    std::multimap<std::uint64_t, Id> by_last_;  // sequence number of its last sample -> read
};

}  // namespace magcald::service
