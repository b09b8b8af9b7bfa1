// The Linux I2C backend: /dev/i2c-N through the kernel's i2c-dev interface and libi2c.
#pragma once

#include "magcald/i2c/device.hpp"
#include "magcald/sys/unique_fd.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace magcald::i2c {

// One slave address on one bus. The constructor opens the bus, checks that the adapter
// can do the two SMBus transactions the drivers use (write byte data, read I2C block
// data) and selects the address; every failure is a BusError naming the device path,
// the address, the step and errno in words.
class LinuxDevice : public Device {
public:
    LinuxDevice(std::string path, std::uint8_t address);

    void write_register(std::uint8_t reg, std::uint8_t value) override;
    // Short reads are errors. At most 32 bytes (the SMBus block limit).
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override;
    std::string description() const override;

    const std::string& path() const { return path_; }
    std::uint8_t address() const { return address_; }

private:
    [[noreturn]] void fail(const std::string& transaction, int error_number) const;

    std::string path_;
    std::uint8_t address_;
    sys::UniqueFd fd_;
};

}  // namespace magcald::i2c
