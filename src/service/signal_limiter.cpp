#include "magcald/service/signal_limiter.hpp"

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

}  // namespace magcald::service
