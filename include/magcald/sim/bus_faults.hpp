// The bus faults a simulated chip can be given (the control channel's `fault`, `unplug` and
// `replug`), checked at the start of each of its transactions: one piece for every simulated
// chip, so that they fail alike and say so in the same words.
#pragma once

#include "magcald/i2c/device.hpp"

#include <cstring>
#include <functional>
#include <string>

namespace magcald::sim {

// "<description>: <what> failed: <strerror> (errno N) (<why>)", as i2c::BusError.
[[noreturn]] inline void fail_transaction(const std::string& description, const std::string& what, int error_number,
                                          const char* why) {
    throw i2c::BusError(description + ": " + what + " failed: " + std::strerror(error_number) + " (errno " +
                            std::to_string(error_number) + ") (" + why + ")",
                        error_number);
}

class BusFaults {
public:
    void fail_next(int transactions, int error_number) {
        failures_left_ = transactions;
        failure_errno_ = error_number;
    }
    void unplug(int error_number) { unplugged_errno_ = error_number; }
    void replug() { unplugged_errno_ = 0; }
    bool plugged() const { return unplugged_errno_ == 0; }

    // Throws for an unplugged chip, or for an injected fault (counted down). `what` describes
    // the transaction; it is only called then, so a healthy transaction formats nothing.
    void check(const std::string& description, const std::function<std::string()>& what) {
        if (unplugged_errno_) fail_transaction(description, what(), unplugged_errno_, "simulated unplug");
        if (failures_left_ > 0) {
            --failures_left_;
            fail_transaction(description, what(), failure_errno_, "injected fault");
        }
    }

private:
    int failures_left_ = 0, failure_errno_ = 0;
    int unplugged_errno_ = 0;
};

}  // namespace magcald::sim
