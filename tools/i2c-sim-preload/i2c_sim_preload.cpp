// LD_PRELOAD library that emulates the kernel's i2c-dev interface for one bus, served by the
// demo simulated board (an HMC5883L at 0x1e or a QMC5883L at 0x0d), so the shipped magcald
// binary runs unmodified without hardware:
//
//   LD_PRELOAD=libmagcald_i2c_sim_preload.so MAGCALD_PRELOAD_I2C_BUS=7 magcald read --device /dev/i2c-7
//
// Interposed: open, open64, openat, openat64, __open_2, __open64_2 (only the path
// /dev/i2c-N, N from MAGCALD_PRELOAD_I2C_BUS, default 1, is emulated: it gets a real memfd so
// the descriptor is an honest one), ioctl (I2C_SLAVE, I2C_SLAVE_FORCE, I2C_FUNCS, I2C_SMBUS with
// quick, byte, byte data and I2C block data, I2C_RDWR with the one combined transaction magcald
// uses: a 1-byte register write then an N-byte read from the same address; anything else fails
// like the kernel would), and close. Every other call goes to the next definition (libc, or a sanitizer's interceptor).
// The board carries the chip MAGCALD_SIM_CHIP names (hmc5883l, the default, or qmc5883l), and
// is the board MAGCALD_SIM_BOARD names (gy271, the default: the magnetometer alone; gy87: an
// MPU6050 at 0x68 with the magnetometer behind its I2C bypass; gy85: an ADXL345 at 0x53 beside
// it); only the chips' addresses answer (a GY-87's magnetometer only with the MPU's bypass
// open), every other fails with EREMOTEIO, like a NACK on a Raspberry Pi. MAGCALD_SIM_SEED and
// MAGCALD_SIM_CONTROL work as for --device sim; the control file's `chip`, `accel` and `board`
// commands swap chips while running.
#include "magcald/io/demo_sim.hpp"

#include <cerrno>
#include <cstdarg>
#include <cstdlib>
#include <cstring>
#include <dlfcn.h>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <sys/mman.h>
#include <unistd.h>

namespace {

struct Handle {
    unsigned address = 0;  // selected by I2C_SLAVE; 0 = none yet
};

struct Emulation {
    std::mutex mutex;
    std::map<int, Handle> handles;
    std::shared_ptr<magcald::sim::SimBoard> board;  // made on the first open
};

Emulation& emulation() {
    static Emulation* instance = new Emulation;  // never destroyed: close() may run at exit
    return *instance;
}

template <typename F>
F next(const char* name) {
    return reinterpret_cast<F>(::dlsym(RTLD_NEXT, name));
}

std::string emulated_path() {
    const char* bus = std::getenv("MAGCALD_PRELOAD_I2C_BUS");
    return std::string("/dev/i2c-") + (bus && *bus ? bus : "1");
}

bool is_emulated(const char* path) { return path && emulated_path() == path; }

magcald::ChipModel initial_chip() {
    const char* name = std::getenv("MAGCALD_SIM_CHIP");
    if (!name || !*name) return magcald::ChipModel::Hmc5883l;
    const auto chip = magcald::parse_chip_name(name);
    if (!chip) throw magcald::ParseError(std::string("MAGCALD_SIM_CHIP must be hmc5883l or qmc5883l, not \"") + name + "\"");
    return *chip;
}

// The board MAGCALD_SIM_BOARD names, carrying MAGCALD_SIM_CHIP's magnetometer.
magcald::sim::BoardSpec initial_board() {
    const char* name = std::getenv("MAGCALD_SIM_BOARD");
    magcald::sim::BoardSpec spec;
    if (name && *name) {
        const std::string board(name);
        const bool known = board == "gy271" || board == "gy87" || board == "gy85";
        if (!known)
            throw magcald::ParseError("MAGCALD_SIM_BOARD must be gy271, gy87 or gy85, not \"" + board + "\"");
        spec = *magcald::sim::simulated_board("sim:" + board);
    }
    spec.chip = initial_chip();
    return spec;
}

int open_emulated(int flags) {
    const int fd = ::memfd_create("magcald-i2c-sim", (flags & O_CLOEXEC) ? MFD_CLOEXEC : 0);
    if (fd < 0) return -1;
    auto& e = emulation();
    std::lock_guard lock(e.mutex);
    try {
        if (!e.board)
            e.board = magcald::io::make_demo_board(magcald::io::demo_options_from_environment(), initial_board());
    } catch (const std::exception& error) {
        ::close(fd);
        std::fprintf(stderr, "i2c-sim-preload: %s\n", error.what());
        errno = EINVAL;
        return -1;
    }
    e.handles[fd] = Handle{};
    return fd;
}

mode_t mode_argument(int flags, va_list args) {
    return (flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE ? static_cast<mode_t>(va_arg(args, int)) : 0;
}

// --- SMBus ---------------------------------------------------------------------------------

int fail(int error_number) {
    errno = error_number;
    return -1;
}

template <typename Sim>
int smbus(Sim& sim, const i2c_smbus_ioctl_data& request) {
    const bool reading = request.read_write == I2C_SMBUS_READ;
    i2c_smbus_data* data = request.data;
    switch (request.size) {
    case I2C_SMBUS_QUICK:
        sim.set_pointer(0);  // an address-only transaction: just needs an acknowledge
        return 0;
    case I2C_SMBUS_BYTE:
        if (reading) data->byte = sim.read_byte();
        else sim.set_pointer(request.command);
        return 0;
    case I2C_SMBUS_BYTE_DATA:
        if (reading) {
            std::uint8_t byte = 0;
            sim.read_registers(request.command, std::span<std::uint8_t>(&byte, 1));
            data->byte = byte;
        } else {
            sim.write_register(request.command, data->byte);
        }
        return 0;
    case I2C_SMBUS_I2C_BLOCK_BROKEN:
    case I2C_SMBUS_I2C_BLOCK_DATA: {
        if (!reading) return fail(EOPNOTSUPP);  // magcald never writes blocks
        const std::size_t length = request.size == I2C_SMBUS_I2C_BLOCK_BROKEN ? I2C_SMBUS_BLOCK_MAX : data->block[0];
        if (length < 1 || length > I2C_SMBUS_BLOCK_MAX) return fail(EINVAL);
        sim.read_registers(request.command, std::span<std::uint8_t>(&data->block[1], length));
        data->block[0] = static_cast<std::uint8_t>(length);
        return 0;
    }
    default:
        return fail(EOPNOTSUPP);
    }
}

// I2C_RDWR: the register pointer write and the read after a repeated start, served as one
// read_registers of any length (the simulated chips take any size; a data port such as the
// MPU6050's FIFO_R_W pops a byte each). i2c-dev's own limits: at most 42 messages of 8192 bytes.
template <typename Sim>
int combined(Sim& sim, const i2c_rdwr_ioctl_data& request) {
    const i2c_msg& pointer = request.msgs[0];
    const i2c_msg& read = request.msgs[1];
    sim.read_registers(pointer.buf[0], std::span<std::uint8_t>(read.buf, read.len));
    return static_cast<int>(request.nmsgs);  // the kernel answers with the messages moved
}

// The shape combined() serves; EINVAL for what i2c-dev itself refuses, EOPNOTSUPP for a
// transaction it would carry but the emulation does not.
int check_combined(const i2c_rdwr_ioctl_data& request) {
    constexpr unsigned kMaxMessages = 42, kMaxLength = 8192;  // I2C_RDWR_IOCTL_MAX_MSGS, i2c-dev's 8192
    if (!request.msgs || request.nmsgs == 0 || request.nmsgs > kMaxMessages) return EINVAL;
    for (unsigned i = 0; i < request.nmsgs; ++i)
        if (request.msgs[i].len > kMaxLength || (request.msgs[i].len > 0 && !request.msgs[i].buf)) return EINVAL;
    if (request.nmsgs != 2) return EOPNOTSUPP;
    const i2c_msg& pointer = request.msgs[0];
    const i2c_msg& read = request.msgs[1];
    const bool shape = !(pointer.flags & I2C_M_RD) && pointer.len == 1 && (read.flags & I2C_M_RD) && read.len > 0 &&
                       pointer.addr == read.addr && (pointer.flags & ~I2C_M_RD) == 0 && (read.flags & ~I2C_M_RD) == 0;
    return shape ? 0 : EOPNOTSUPP;
}

// The chip answering at `address` now, handed to `serve` (a GY-87's magnetometer only
// through the MPU's bypass); EREMOTEIO, like a NACK, where nobody does.
template <typename Serve>
int with_chip(magcald::sim::SimBoard& board, unsigned address, Serve serve) {
    try {
        board.before_transaction();  // the control file, also for an address nobody answers at
        const auto at = static_cast<std::uint8_t>(address);
        const magcald::i2c::Device* chip = board.chip_at(at);
        if (!chip) return fail(EREMOTEIO);
        if (chip == &board.hmc()) return serve(board.hmc());
        if (chip == &board.qmc()) return serve(board.qmc());
        if (auto* accel = board.accelerometer_at(at)) return serve(*accel);
        return fail(EREMOTEIO);
    } catch (const magcald::i2c::BusError& error) {
        return fail(error.error_number());
    } catch (const std::exception&) {
        return fail(EIO);
    }
}

int emulated_ioctl(Handle& handle, unsigned long request, void* argument) {
    auto& e = emulation();
    switch (request) {
    case I2C_SLAVE:
    case I2C_SLAVE_FORCE: {
        const auto address = reinterpret_cast<unsigned long>(argument);
        if (address > 0x7F) return fail(EINVAL);
        handle.address = static_cast<unsigned>(address);
        return 0;
    }
    case I2C_FUNCS:
        *static_cast<unsigned long*>(argument) = I2C_FUNC_I2C | I2C_FUNC_SMBUS_QUICK | I2C_FUNC_SMBUS_BYTE |
                                                 I2C_FUNC_SMBUS_BYTE_DATA | I2C_FUNC_SMBUS_READ_I2C_BLOCK;
        return 0;
    case I2C_SMBUS: {
        const auto& data = *static_cast<i2c_smbus_ioctl_data*>(argument);
        return with_chip(*e.board, handle.address, [&data](auto& chip) { return smbus(chip, data); });
    }
    case I2C_RDWR: {
        const auto& data = *static_cast<i2c_rdwr_ioctl_data*>(argument);
        if (const int refused = check_combined(data)) return fail(refused);
        // The messages carry their own address; I2C_SLAVE's does not apply (as in the kernel).
        return with_chip(*e.board, data.msgs[0].addr, [&data](auto& chip) { return combined(chip, data); });
    }
    default:
        return fail(ENOTTY);
    }
}

}  // namespace

extern "C" {

int open(const char* path, int flags, ...) {
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_argument(flags, args);
    va_end(args);
    if (is_emulated(path)) return open_emulated(flags);
    return next<int (*)(const char*, int, ...)>("open")(path, flags, mode);
}

int open64(const char* path, int flags, ...) {
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_argument(flags, args);
    va_end(args);
    if (is_emulated(path)) return open_emulated(flags);
    return next<int (*)(const char*, int, ...)>("open64")(path, flags, mode);
}

int openat(int dirfd, const char* path, int flags, ...) {
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_argument(flags, args);
    va_end(args);
    if (is_emulated(path)) return open_emulated(flags);
    return next<int (*)(int, const char*, int, ...)>("openat")(dirfd, path, flags, mode);
}

int openat64(int dirfd, const char* path, int flags, ...) {
    va_list args;
    va_start(args, flags);
    const mode_t mode = mode_argument(flags, args);
    va_end(args);
    if (is_emulated(path)) return open_emulated(flags);
    return next<int (*)(int, const char*, int, ...)>("openat64")(dirfd, path, flags, mode);
}

// _FORTIFY_SOURCE builds call these when the flags are not known at compile time.
int __open_2(const char* path, int flags) {
    if (is_emulated(path)) return open_emulated(flags);
    return next<int (*)(const char*, int)>("__open_2")(path, flags);
}

int __open64_2(const char* path, int flags) {
    if (is_emulated(path)) return open_emulated(flags);
    return next<int (*)(const char*, int)>("__open64_2")(path, flags);
}

int ioctl(int fd, unsigned long request, ...) noexcept {
    va_list args;
    va_start(args, request);
    void* argument = va_arg(args, void*);
    va_end(args);
    {
        auto& e = emulation();
        std::lock_guard lock(e.mutex);
        const auto found = e.handles.find(fd);
        if (found != e.handles.end()) return emulated_ioctl(found->second, request, argument);
    }
    return next<int (*)(int, unsigned long, ...)>("ioctl")(fd, request, argument);
}

int close(int fd) {
    {
        auto& e = emulation();
        std::lock_guard lock(e.mutex);
        e.handles.erase(fd);
    }
    return next<int (*)(int)>("close")(fd);
}

}  // extern "C"
