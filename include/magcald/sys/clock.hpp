// Reading the system clocks, in microseconds (the unit of sd-event and of the D-Bus API).
#pragma once

#include <cstdint>
#include <functional>

namespace magcald::sys {

// CLOCK_MONOTONIC: intervals, timers, backoff.
std::uint64_t monotonic_usec();
// CLOCK_REALTIME: the timestamps users see (samples, the date of a calibration).
std::uint64_t realtime_usec();

// A monotonic clock that code taking time decisions is given, so tests can drive it.
using MonotonicClock = std::function<std::uint64_t()>;

}  // namespace magcald::sys
