#include "magcald/sys/clock.hpp"

#include <ctime>

namespace magcald::sys {
namespace {

std::uint64_t read_usec(clockid_t clock) {
    timespec ts{};
    ::clock_gettime(clock, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u + static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

}  // namespace

std::uint64_t monotonic_usec() { return read_usec(CLOCK_MONOTONIC); }
std::uint64_t realtime_usec() { return read_usec(CLOCK_REALTIME); }

}  // namespace magcald::sys
