// At most N PropertiesChanged signals a second: when a change may be announced. Pure (times
// are given), so its rule is tested with made-up clocks; the D-Bus object feeds it sd-event's.
#pragma once

#include <cstdint>
#include <optional>

namespace magcald::service {

class SignalLimiter {
public:
    explicit SignalLimiter(double max_per_second) { set_rate(max_per_second); }
    void set_rate(double max_per_second);

    // When a change seen at `now_usec` may be announced: `now_usec` itself when the last
    // signal is at least one interval ago (or there was none), else the time it will be.
    std::uint64_t earliest_signal(std::uint64_t now_usec) const;
    // A signal went out at `now_usec`.
    void signalled(std::uint64_t now_usec) { last_usec_ = now_usec; }
    std::uint64_t interval_usec() const { return interval_usec_; }

private:
    std::uint64_t interval_usec_ = 100'000;
    std::optional<std::uint64_t> last_usec_;
};

}  // namespace magcald::service
