// The abstract I2C device a chip driver talks to. A driver never sees a file descriptor;
// a backend never knows which chip it talks to.
#pragma once

#include "magcald/core/error.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace magcald::i2c {

// A failed bus transaction. what() names the device, the address, the transaction and errno.
class BusError : public Error {
public:
    BusError(const std::string& message, int error_number) : Error(message, error_number) {}
};

// Ordinary 7-bit addresses: 0x00-0x07 and 0x78-0x7f are reserved by the I2C specification
// (general call, CBUS, high-speed and 10-bit prefixes). One range for every front end.
inline constexpr std::uint8_t kFirstAddress = 0x08;
inline constexpr std::uint8_t kLastAddress = 0x77;
inline constexpr bool is_valid_address(long address) { return address >= kFirstAddress && address <= kLastAddress; }

class Device {
public:
    virtual ~Device() = default;

    // Writes one register (an SMBus "write byte data").
    virtual void write_register(std::uint8_t reg, std::uint8_t value) = 0;

    // Reads out.size() consecutive registers starting at `first` in ONE transaction
    // (an SMBus "read I2C block data"), relying on the chip's pointer auto-increment.
    virtual void read_registers(std::uint8_t first, std::span<std::uint8_t> out) = 0;

    // A register pointer write, then an out.size()-byte read, in ONE combined I2C transaction
    // (a repeated start between them: Linux's I2C_RDWR), with no 32-byte SMBus limit. What the
    // bytes are is the chip's business: consecutive registers where its pointer auto-increments,
    // or one data port read over and over (the MPU6050's FIFO_R_W pops a byte each). The default
    // is read_registers, right for a backend whose block reads already take any size (the
    // simulated chips).
    virtual void read_stream(std::uint8_t reg, std::span<std::uint8_t> out) { read_registers(reg, out); }

    // "/dev/i2c-1 address 0x1e", for messages.
    virtual std::string description() const = 0;
};

}  // namespace magcald::i2c
