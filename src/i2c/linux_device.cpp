#include "magcald/i2c/linux_device.hpp"

#include <fmt/format.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <system_error>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

// <i2c/smbus.h> (i2c-tools) has no extern "C" guard of its own.
extern "C" {
#include <i2c/smbus.h>
}

namespace magcald::i2c {
namespace {

constexpr std::size_t kMaxBlock = I2C_SMBUS_BLOCK_MAX;  // 32

std::string errno_words(int error_number) {
    return fmt::format("{} (errno {})", std::strerror(error_number), error_number);
}

// What a user can do about a failed open, by errno.
std::string open_hint(const std::string& path, int error_number) {
    if (error_number == ENOENT)
        return fmt::format("; {} does not exist: load the i2c-dev module (sudo modprobe i2c-dev) and "
                           "enable I2C (Raspberry Pi: sudo raspi-config, Interface Options > I2C, or "
                           "dtparam=i2c_arm=on in /boot/config.txt); `ls /dev/i2c-*` lists the buses",
                           path);
    if (error_number == EACCES || error_number == EPERM)
        return "; the user needs read/write access to the bus (add it to the i2c group, or run as root)";
    return "";
}

// Kernel drivers magcald may meet on its addresses, for the words: what each one is, and the
// Raspberry Pi overlay that creates its device where the overlay's name is known.
struct KnownDriver {
    std::string_view name;
    std::string_view what;
    std::string_view overlay;  // empty: not known
    std::string_view note = {};
};
constexpr std::array<KnownDriver, 6> kKnownDrivers{{
    {"inv-mpu6050-i2c", "the kernel's IIO driver for the MPU6050 family", "mpu6050",
     " (That driver opens the MPU's bypass itself: a magnetometer behind it, as on a GY-86/87, stays reachable at its "
     "own address while the driver keeps the MPU.)"},
    {"hmc5843", "the kernel's IIO driver for the HMC5843/5883/5883L magnetometers", ""},
    {"hmc5843_i2c", "the kernel's IIO driver for the HMC5843/5883/5883L magnetometers", ""},
    {"adxl345_i2c", "the kernel's IIO driver for the ADXL345", ""},
    {"adxl34x", "the kernel's input-device driver for the ADXL34x", ""},
    {"qmc5883l", "the kernel's IIO driver for the QMC5883L", ""},
}};

const KnownDriver* known_driver(std::string_view name) {
    for (const KnownDriver& driver : kKnownDrivers)
        if (driver.name == name) return &driver;
    return nullptr;
}

std::string overlay_words(const KnownDriver* known) {
    if (known && !known->overlay.empty())
        return fmt::format("the dtoverlay={} line (with or without parameters after it)", known->overlay);
    return "the dtoverlay= line that declares this device";
}

}  // namespace

std::optional<int> bus_number_of(const std::string& path) {
    const std::size_t at = path.rfind("i2c-");
    if (at == std::string::npos) return std::nullopt;
    const char* first = path.data() + at + 4;
    const char* last = path.data() + path.size();
    int bus = -1;
    const auto [end, error] = std::from_chars(first, last, bus);
    if (error != std::errc() || end != last || bus < 0) return std::nullopt;
    return bus;
}

std::string kernel_driver_hint(const std::string& sysfs_root, int bus, std::uint8_t address) {
    namespace fs = std::filesystem;
    const std::string node = fmt::format("{}-{:04x}", bus, address);
    const fs::path device = fs::path(sysfs_root) / "bus/i2c/devices" / node;
    std::error_code error;
    const fs::path target = fs::read_symlink(device / "driver", error);
    if (error || target.filename().empty())
        return fmt::format("the kernel refused the address as busy, but no driver is bound at {} itself; a driver on "
                           "an I2C multiplexer's bus above or below this one may own it (`ls -l {}/*-{:04x}/driver` "
                           "lists the drivers bound at this address on any bus; `i2cdetect -y {}` shows UU where one "
                           "is)",
                           device.string(), (fs::path(sysfs_root) / "bus/i2c/devices").string(), address, bus);
    const std::string driver = target.filename().string();
    const KnownDriver* known = known_driver(driver);
    return fmt::format("a kernel driver owns address {:#04x} on bus {}: {} is bound to {}{}; `i2cdetect -y {}` shows "
                       "UU there. magcald does not take an address from a driver: either remove {} from "
                       "/boot/firmware/config.txt (or /boot/config.txt on older systems) and reboot, or unbind the "
                       "driver until the next reboot: echo {} | sudo tee /sys/bus/i2c/drivers/{}/unbind{}",
                       address, bus, device.string(), driver, known ? fmt::format(", {}", known->what) : "", bus,
                       overlay_words(known), node, driver, known ? known->note : "");
}

LinuxDevice::LinuxDevice(std::string path, std::uint8_t address) : path_(std::move(path)), address_(address) {
    fd_.reset(::open(path_.c_str(), O_RDWR | O_CLOEXEC));
    if (!fd_.valid()) {
        const int error_number = errno;
        throw BusError(fmt::format("opening {} for address {:#04x} failed: {}{}", path_, address_,
                                   errno_words(error_number), open_hint(path_, error_number)),
                       error_number);
    }

    unsigned long& funcs = functions_;
    if (::ioctl(fd_.get(), I2C_FUNCS, &funcs) < 0)
        fail(fmt::format("asking {} for its I2C functions (is it an i2c-dev node?)", path_), errno);
    const unsigned long needed = I2C_FUNC_SMBUS_WRITE_BYTE_DATA | I2C_FUNC_SMBUS_READ_I2C_BLOCK;
    if ((funcs & needed) != needed)
        throw BusError(fmt::format("the I2C adapter behind {} lacks {}{}(functions {:#x}); magcald needs "
                                   "SMBus write-byte-data and read-I2C-block-data",
                                   path_,
                                   (funcs & I2C_FUNC_SMBUS_WRITE_BYTE_DATA) ? "" : "SMBus write byte data ",
                                   (funcs & I2C_FUNC_SMBUS_READ_I2C_BLOCK) ? "" : "SMBus read I2C block data ",
                                   funcs),
                       EOPNOTSUPP);

    if (::ioctl(fd_.get(), I2C_SLAVE, static_cast<unsigned long>(address_)) < 0) {
        const int error_number = errno;
        const std::optional<int> bus = bus_number_of(path_);
        if (error_number != EBUSY) fail("selecting the slave address", error_number);
        if (!bus)
            throw BusError(fmt::format("selecting the slave address on {} failed: {}; a kernel driver owns the address "
                                       "(`i2cdetect` shows UU there)",
                                       description(), errno_words(error_number)),
                           error_number);
        throw BusError(fmt::format("selecting the slave address on {} failed: {}; {}", description(),
                                   errno_words(error_number), kernel_driver_hint("/sys", *bus, address_)),
                       error_number);
    }
}

void LinuxDevice::write_register(std::uint8_t reg, std::uint8_t value) {
    const int result = i2c_smbus_write_byte_data(fd_.get(), reg, value);
    if (result < 0) fail(fmt::format("writing {:#04x} to register {:#04x}", value, reg), -result);
}

// The words for a transaction are only formatted when it fails: on the per-sample path a
// format per transaction was an eighth of the daemon's own instructions (bench/gyro_floor.sh).
void LinuxDevice::read_registers(std::uint8_t first, std::span<std::uint8_t> out) {
    const auto transaction = [&] { return fmt::format("reading {} registers from {:#04x}", out.size(), first); };
    if (out.empty() || out.size() > kMaxBlock)
        throw BusError(fmt::format("{} on {}: an SMBus block read moves 1..{} bytes", transaction(),
                                   description(), kMaxBlock),
                       EINVAL);
    const int result =
        i2c_smbus_read_i2c_block_data(fd_.get(), first, static_cast<std::uint8_t>(out.size()), out.data());
    if (result < 0) fail(transaction(), -result);
    if (static_cast<std::size_t>(result) != out.size())
        throw BusError(fmt::format("{} on {} failed: short read, got {} of {} bytes", transaction(),
                                   description(), result, out.size()),
                       EIO);
}

void LinuxDevice::read_stream(std::uint8_t reg, std::span<std::uint8_t> out) {
    const auto transaction = [&] {
        return fmt::format("reading {} bytes from register {:#04x} in one I2C_RDWR transaction", out.size(), reg);
    };
    if (out.empty() || out.size() > kMaxStream)
        throw BusError(fmt::format("{} on {}: a combined read moves 1..{} bytes", transaction(), description(), kMaxStream),
                       EINVAL);
    if (!(functions_ & I2C_FUNC_I2C)) {
        if (out.size() <= kMaxBlock) return read_registers(reg, out);  // one SMBus block read is one transaction too
        throw BusError(fmt::format("{} on {}: the adapter does plain I2C transfers not at all (no I2C_FUNC_I2C, "
                                   "functions {:#x}), only SMBus, whose block reads stop at {} bytes",
                                   transaction(), description(), functions_, kMaxBlock),
                       EOPNOTSUPP);
    }
    std::uint8_t pointer = reg;
    std::array<i2c_msg, 2> messages{{
        {.addr = address_, .flags = 0, .len = 1, .buf = &pointer},
        {.addr = address_, .flags = I2C_M_RD, .len = static_cast<std::uint16_t>(out.size()), .buf = out.data()},
    }};
    i2c_rdwr_ioctl_data request{.msgs = messages.data(), .nmsgs = static_cast<std::uint32_t>(messages.size())};
    const int result = ::ioctl(fd_.get(), I2C_RDWR, &request);
    if (result < 0) {
        const int error_number = errno;  // before the words are formatted (an allocation may touch errno)
        fail(transaction(), error_number);
    }
    // The kernel answers with the number of messages it moved; fewer is a transfer cut short.
    if (static_cast<std::size_t>(result) != messages.size())
        throw BusError(fmt::format("{} on {} failed: the adapter moved {} of its 2 messages", transaction(),
                                   description(), result),
                       EIO);
}

std::string LinuxDevice::description() const { return fmt::format("{} address {:#04x}", path_, address_); }

void LinuxDevice::fail(const std::string& transaction, int error_number) const {
    throw BusError(fmt::format("{} on {} failed: {}", transaction, description(), errno_words(error_number)),
                   error_number);
}

}  // namespace magcald::i2c
