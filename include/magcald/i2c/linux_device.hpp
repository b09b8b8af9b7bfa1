// The Linux I2C backend: /dev/i2c-N through the kernel's i2c-dev interface and libi2c.
#pragma once

#include "magcald/i2c/device.hpp"
#include "magcald/sys/unique_fd.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace magcald::i2c {

// The bus number of an i2c-dev node ("/dev/i2c-1" -> 1); nullopt for a path not ending in
// "i2c-<digits>".
std::optional<int> bus_number_of(const std::string& path);

// The words for an I2C_SLAVE that failed with EBUSY: a kernel driver owns the address. Reads
// the link <sysfs_root>/bus/i2c/devices/<bus>-00<aa>/driver (sysfs_root is "/sys" outside the
// tests) and names the driver it points at, that `i2cdetect -y <bus>` shows UU there, and the
// ways out: remove the device-tree overlay and reboot, or unbind it until the next reboot.
// Without that link it says no driver is bound at that node itself, without naming one.
std::string kernel_driver_hint(const std::string& sysfs_root, int bus, std::uint8_t address);

// One slave address on one bus. The constructor opens the bus, checks that the adapter
// can do the two SMBus transactions the drivers use (write byte data, read I2C block
// data) and selects the address; every failure is a BusError naming the device path,
// the address, the step and errno in words. The address is never forced (no
// I2C_SLAVE_FORCE): when a kernel driver owns it, the BusError (errno EBUSY) names that
// driver and how to release it (kernel_driver_hint).
class LinuxDevice : public Device {
public:
    LinuxDevice(std::string path, std::uint8_t address);

    void write_register(std::uint8_t reg, std::uint8_t value) override;
    // Short reads are errors. At most 32 bytes (the SMBus block limit).
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override;
    // One I2C_RDWR ioctl: a 1-byte write of `reg` and an out.size()-byte read (I2C_M_RD), up to
    // kMaxStream bytes (i2c-dev's limit per message). An adapter without plain I2C transfers
    // (I2C_FUNC_I2C: an SMBus-only controller) still gets reads of up to 32 bytes as one SMBus
    // block read, the same single transaction; a longer one is refused (BusError, EOPNOTSUPP)
    // rather than split: several block reads from one register mean something else on a data
    // port (each pops more) than on auto-incrementing registers, so no split is right for both.
    void read_stream(std::uint8_t reg, std::span<std::uint8_t> out) override;
    static constexpr std::size_t kMaxStream = 8192;
    std::string description() const override;

    const std::string& path() const { return path_; }
    std::uint8_t address() const { return address_; }

private:
    [[noreturn]] void fail(const std::string& transaction, int error_number) const;

    std::string path_;
    std::uint8_t address_;
    sys::UniqueFd fd_;
    unsigned long functions_ = 0;  // I2C_FUNCS, asked once at open
};

}  // namespace magcald::i2c
