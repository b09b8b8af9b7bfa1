// The period of an sd-event timer that fires at a rate: one helper for every timer of the
// service, so that the sample timer and the NMEA output's agree on what a rate means.
#pragma once

#include <cmath>
#include <cstdint>

namespace magcald::service {

// Microseconds between two ticks at rate_hz (> 0, as the config parser guarantees), rounded
// to the nearest: 75 Hz is 13333 us, 3 Hz 333333 us.
inline std::uint64_t period_usec(double rate_hz) { return static_cast<std::uint64_t>(std::llround(1e6 / rate_hz)); }

}  // namespace magcald::service
