#include "magcald/service/signal_limiter.hpp"

#include <algorithm>
#include <cmath>

namespace magcald::service {

void SignalLimiter::set_rate(double max_per_second) {
    // The config allows 0.1 .. 1000 signals a second; round to whole microseconds.
    interval_usec_ = static_cast<std::uint64_t>(std::llround(1e6 / max_per_second));
}

std::uint64_t SignalLimiter::earliest_signal(std::uint64_t now_usec) const {
    if (!last_usec_) return now_usec;
    const std::uint64_t due = *last_usec_ + interval_usec_;
    return now_usec >= due ? now_usec : due;
}

std::uint64_t SignalLimiter::timer_slack_usec(double sample_rate_hz) const {
    constexpr std::uint64_t kMinimumUsec = 1000;
    const std::uint64_t period = sample_rate_hz > 0.0 ? static_cast<std::uint64_t>(1e6 / sample_rate_hz) : kMinimumUsec;
    return std::clamp(period, kMinimumUsec, std::max(interval_usec_ / 2, kMinimumUsec));
}

}  // namespace magcald::service
