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
    // The slack a waiting signal's timer may take (sd_event_add_time's accuracy): one sample
    // period, so its wake-up is the next sample tick's and costs none of its own (sd-event
    // wakes at the earliest of its timers' latest times; measured: bench/floor.sh, syscalls
    // per sample); at most half the signal interval, so a slow sample rate does not hold
    // signals back; never under 1 ms. A rate of 0 (not known yet) gives the 1 ms.
    std::uint64_t timer_slack_usec(double sample_rate_hz) const;

private:
    std::uint64_t interval_usec_ = 100'000;
    std::optional<std::uint64_t> last_usec_;
};

}  // namespace magcald::service
