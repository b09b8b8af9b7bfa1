#include "magcald/service/raw_read_queue.hpp"

#include <algorithm>

namespace magcald::service {

RawReadQueue::RawReadQueue(std::uint32_t max_count) : ring_(max_count) {}

RawReadQueue::Id RawReadQueue::start(std::uint32_t count) {
    count = std::clamp<std::uint32_t>(count, 1, static_cast<std::uint32_t>(ring_.size()));
    const Id id = next_id_++;
    reads_.emplace(id, Read{next_, count});
    by_last_.emplace(next_ + count - 1, id);
    return id;
}

void RawReadQueue::cancel(Id id) {
    const auto read = reads_.find(id);
    if (read == reads_.end()) return;
    const auto [first, last] = by_last_.equal_range(read->second.first + read->second.count - 1);
    for (auto it = first; it != last; ++it) {
        if (it->second == id) {
            by_last_.erase(it);
            break;
        }
    }
    reads_.erase(read);
}

void RawReadQueue::push(const RawCounts& counts, std::vector<Id>& completed) {
    const std::uint64_t seq = next_++;
    ring_[seq % ring_.size()] = counts;
    // Reads end in order of their last sample: only the front can be done.
    while (!by_last_.empty() && by_last_.begin()->first <= seq) {
        completed.push_back(by_last_.begin()->second);
        by_last_.erase(by_last_.begin());
    }
}

std::uint32_t RawReadQueue::received(Id id) const {
    const auto read = reads_.find(id);
    if (read == reads_.end()) return 0;
    return static_cast<std::uint32_t>(std::min<std::uint64_t>(next_ - read->second.first, read->second.count));
}

std::uint32_t RawReadQueue::wanted(Id id) const {
    const auto read = reads_.find(id);
    return read == reads_.end() ? 0 : read->second.count;
}

std::vector<RawCounts> RawReadQueue::samples(Id id) const {
    const auto read = reads_.find(id);
    if (read == reads_.end()) return {};
    const std::uint32_t got = received(id);
    std::vector<RawCounts> out;
    out.reserve(got);
    // The ring holds the last ring_.size() samples, and a read never spans more.
    for (std::uint64_t seq = read->second.first; seq < read->second.first + got; ++seq)
        out.push_back(ring_[seq % ring_.size()]);
    return out;
}

}  // namespace magcald::service
