// GoogleMock stand-in for an I2C device, plus actions that answer block reads.
#pragma once

#include "magcald/i2c/device.hpp"

#include <gmock/gmock.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace magcald::testing {

class MockI2cDevice : public i2c::Device {
public:
    MockI2cDevice() {
        ON_CALL(*this, description()).WillByDefault(::testing::Return(std::string("mock bus address 0x1e")));
    }
    MOCK_METHOD(void, write_register, (std::uint8_t reg, std::uint8_t value), (override));
    MOCK_METHOD(void, read_registers, (std::uint8_t first, std::span<std::uint8_t> out), (override));
    MOCK_METHOD(void, read_stream, (std::uint8_t reg, std::span<std::uint8_t> out), (override));
    MOCK_METHOD(std::string, description, (), (const, override));
};

// Action for read_registers (or read_stream): fills the caller's buffer with `bytes` (sizes must agree).
inline auto FillRegisters(std::vector<std::uint8_t> bytes) {
    return [bytes](std::uint8_t, std::span<std::uint8_t> out) {
        ASSERT_EQ(out.size(), bytes.size()) << "the driver read a different number of registers";
        std::copy(bytes.begin(), bytes.end(), out.begin());
    };
}

// Matches a span argument of exactly `n` bytes.
MATCHER_P(SpanOfSize, n, "a buffer of " + ::testing::PrintToString(n) + " bytes") {
    return arg.size() == static_cast<std::size_t>(n);
}

}  // namespace magcald::testing
