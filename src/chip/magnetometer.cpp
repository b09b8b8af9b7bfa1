#include "magcald/chip/magnetometer.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <thread>

namespace magcald::chip {

Measurement Magnetometer::read(const Sleeper& sleeper) {
    const Sleeper sleep = sleeper ? sleeper : Sleeper([](std::chrono::microseconds d) { std::this_thread::sleep_for(d); });
    if (!configured())
        throw Error(fmt::format("the {} on {} was asked for a reading before it was configured", chip_name(model()),
                                device().description()));
    sleep(waited_first_ ? schedule_.period : schedule_.first_data);
    waited_first_ = true;
    // A chip that can say "nothing new" gets a few more quarter periods before it is an error.
    constexpr int kAttempts = 12;
    for (int attempt = 0; attempt < kAttempts; ++attempt) {
        if (std::optional<Measurement> measurement = collect()) return *measurement;
        sleep(schedule_.period / 4);
    }
    throw Error(fmt::format("the {} on {} had no new data after {} ms ({})", chip_name(model()),
                            device().description(),
                            (schedule_.period.count() + kAttempts * schedule_.period.count() / 4) / 1000,
                            describe_settings()));
}

}  // namespace magcald::chip
