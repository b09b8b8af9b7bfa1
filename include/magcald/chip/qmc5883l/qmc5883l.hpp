// QST QMC5883L driver over the abstract I2C device (see shared qmc5883l.md; page numbers are
// the QST datasheet v1.0, Feb 2016).
//
// The chip sits on most boards sold as "HMC5883L" (GY-271, GY-273, GY-87) at 0x0D. It is
// register-incompatible with the HMC5883L: data X Y Z little-endian at 0x00..0x05, status at
// 0x06 right after them, continuous or standby only (no single shot, no self-test).
//
// Layers, so that a later common chip interface and a non-blocking schedule can reuse them:
//   - pure functions (static, no bus): settings -> control 1 byte, a 7-byte data block ->
//     counts / saturation / status, a temperature pair -> a reading, the scale per range;
//   - single transactions: data_ready() (status read), collect() (ONE block read 0x00..0x06:
//     data and status together), read_temperature();
//   - conveniences that wait through an injectable Sleeper: soft_reset(), read().
// There is nothing to start: in continuous mode the chip measures at the output rate by
// itself, so "start" is configure(); a scheduler polls data_ready() (or waits 1/ODR) and calls
// collect().
//
// State: probe() gives a "probed" driver (identity checked, nothing written); configure()
// makes it "configured" (SET/RESET period and control 1 written, stale data drained); collect()
// and read() need that.
#pragma once

#include "magcald/i2c/device.hpp"

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

namespace magcald::chip {

class Qmc5883l {
public:
    static constexpr std::uint8_t kAddress = 0x0D;  // datasheet p.10; other addresses "contact factory"
    static constexpr std::uint8_t kChipId = 0xFF;   // register 0x0D, p.18
    static constexpr std::uint8_t kRecommendedSetResetPeriod = 0x01;  // p.13, p.18
    static constexpr std::int16_t kSaturatedLow = -32768, kSaturatedHigh = 32767;  // p.16
    static constexpr double kTemperatureLsbPerCelsius = 100.0;                        // p.3

    enum class Register : std::uint8_t {
        DataXLsb = 0x00,  // reading any data register clears DRDY (p.17) and locks the data...
        DataXMsb = 0x01,
        DataYLsb = 0x02,
        DataYMsb = 0x03,
        DataZLsb = 0x04,
        DataZMsb = 0x05,  // ...until this one is read (p.12)
        Status = 0x06,
        TemperatureLsb = 0x07,
        TemperatureMsb = 0x08,
        Control1 = 0x09,  // OSR RNG ODR MODE
        Control2 = 0x0A,  // SOFT_RST ROL_PNT INT_ENB
        SetResetPeriod = 0x0B,
        Reserved = 0x0C,  // undocumented; ArduPilot expects 0x01 here
        ChipId = 0x0D,
    };
    // Status register 0x06 bits (p.17).
    enum class Status : std::uint8_t { DataReady = 0x01, Overflow = 0x02, DataSkipped = 0x04 };
    // Control register 2 bits (p.18 Table 19).
    enum class Control2 : std::uint8_t { InterruptDisable = 0x01, PointerRollOver = 0x40, SoftReset = 0x80 };

    // Control register 1 fields (p.18 Table 18); the enumerators are the field codes.
    enum class Mode : std::uint8_t { Standby = 0, Continuous = 1 };
    enum class OutputRate : std::uint8_t { Hz10 = 0, Hz50 = 1, Hz100 = 2, Hz200 = 3 };
    enum class Range : std::uint8_t { Gauss2 = 0, Gauss8 = 1 };
    enum class Oversampling : std::uint8_t { X512 = 0, X256 = 1, X128 = 2, X64 = 3 };

    struct Settings {
        OutputRate rate = OutputRate::Hz50;
        Range range = Range::Gauss2;               // saturates at 2.73 G: ample for the Earth's field
        Oversampling oversampling = Oversampling::X512;  // the lowest noise (p.17)
        Mode mode = Mode::Continuous;
        bool operator==(const Settings&) const = default;
    };

    // The three status flags, from a status byte.
    struct StatusFlags {
        bool data_ready = false;
        bool overflow = false;
        bool data_skipped = false;
    };

    struct Reading {
        std::array<std::int16_t, 3> raw{};  // X Y Z as read
        // X Y Z counts at `range`; NaN on a saturated axis: a rail is a bound, never a value.
        Eigen::Vector3d counts = Eigen::Vector3d::Zero();
        Eigen::Vector3d field_ut = Eigen::Vector3d::Zero();  // counts scaled by the range; NaN likewise
        // Per axis: at -32768 or +32767, or (when OVL is set but no axis sits on a rail) all three,
        // since OVL does not say which axis over-ranged.
        std::array<bool, 3> saturated{};
        bool overflow = false;      // the chip's OVL bit for this data set
        bool data_skipped = false;  // DOR seen since the previous collect(): a data set was lost
        Range range = Range::Gauss2;
        bool any_saturated() const { return saturated[0] || saturated[1] || saturated[2]; }
    };

    // The die temperature. The gain is factory-calibrated (100 LSB/degC) but the offset is not
    // (p.3, p.17): relative_c is raw / 100, and only DIFFERENCES between readings are degrees C.
    struct Temperature {
        std::int16_t raw = 0;
        double relative_c = 0;
    };

    // Registers 0x09..0x0D, read in one block by probe() and the reset check.
    struct Identity {
        std::uint8_t control1 = 0, control2 = 0, set_reset_period = 0, reserved = 0, chip_id = 0;
    };

    using Sleeper = std::function<void(std::chrono::microseconds)>;
    static Sleeper real_sleeper();  // std::this_thread::sleep_for

    // Reads 0x09..0x0D in ONE block read; nullopt unless it looks like a QMC5883L. Writes
    // nothing (another chip may live at 0x0D). An ID of 0xFF alone is no proof (Betaflight:
    // idle-high lines read 0xFF everywhere), so control 1 must also hold no reserved MODE/RNG
    // code, which a real chip never does unless written so. ArduPilot also requires 0x0C == 0x01
    // and PX4 reads 0x00 once before the ID; neither is in the datasheet, so neither is required
    // here (0x0C appears in probe_error's words). A NACK (ENXIO / EREMOTEIO) propagates as
    // i2c::BusError with a hint about the address.
    static std::optional<Qmc5883l> probe(i2c::Device& device, Sleeper sleeper = {});
    // Why probe() said no, in words (reads the identity again).
    static std::string probe_error(i2c::Device& device);
    // probe(), throwing magcald::Error with probe_error()'s words on a mismatch.
    static Qmc5883l open(i2c::Device& device, Sleeper sleeper = {});
    static bool looks_like_qmc5883l(const Identity& identity);
    static std::string describe_identity_mismatch(const std::string& device_description, const Identity& identity);

    // Soft reset (p.13): request, wait kResetWait, then check the chip came back in standby
    // with SOFT_RST cleared and the ID in place (throws magcald::Error with the bytes if not).
    // Afterwards the driver is no longer configured.
    static constexpr std::chrono::microseconds kResetWait{10'000};  // POR takes <= 350 us (p.9)
    void soft_reset();
    void request_soft_reset();  // the write alone, for a scheduler that waits elsewhere
    void verify_reset();        // the check alone

    // Writes the SET/RESET period (0x01) then control 1, the datasheet's order (p.13), then
    // reads 0x00..0x06 once and drops it: that clears a DRDY left by a data set taken with the
    // old settings and releases a data lock stranded by a partial read (p.12).
    // Throws magcald::Error, touching nothing, for a setting outside the tables.
    void configure(const Settings& settings);
    const Settings& settings() const { return settings_; }
    bool configured() const { return configured_; }

    // One status read: true when a new data set is loaded (DRDY, bit 0, per the datasheet;
    // ArduPilot tests bit 2, which is DOR). A DOR seen here is kept for the next collect().
    bool data_ready();
    StatusFlags read_status();
    // One block read of 0x00..0x06: X Y Z and the status byte, in ONE transaction. It cannot
    // tell whether the set is new: reading 0x00 clears DRDY before the status byte goes out
    // (p.17), so call it after data_ready() said yes (or once per output period).
    Reading collect();
    // data_ready() polled through the Sleeper, then collect(). Throws magcald::Error when not
    // configured, in standby, or when no data came within two output periods plus slack.
    Reading read();
    // One block read of 0x07..0x08.
    Temperature read_temperature();

    // Sets ROL_PNT in control 2 (p.18): a read that starts at 0x06 then wraps to 0x00, so ONE
    // transaction carries the status byte FIRST (DRDY still valid) and then X Y Z.
    void enable_pointer_roll_over();
    // ONE block read from 0x06 (needs enable_pointer_roll_over()): nullopt when DRDY says no new
    // data set has landed; the data registers are read all the same, which keeps the lock free.
    std::optional<Reading> collect_if_ready();
    // Registers 0x09..0x0D in one block read.
    Identity read_configuration();

    void set_sleeper(Sleeper sleeper);
    i2c::Device& device() const { return *device_; }

    // --- pure parts -----------------------------------------------------------------------
    // Every table lookup throws magcald::Error naming the allowed values for a code outside it.
    static double rate_hz(OutputRate rate);
    static double range_gauss(Range range);
    static double lsb_per_gauss(Range range);  // 12000 (2 G) / 3000 (8 G), p.3 Table 2
    static double microtesla_per_lsb(Range range);
    static int oversampling_ratio(Oversampling oversampling);
    // From numbers (a config file): throw magcald::Error naming the allowed values.
    static OutputRate rate_from_hz(double hz);
    static Range range_from_gauss(double gauss);
    static Oversampling oversampling_from_ratio(int ratio);
    static void validate(const Settings& settings);
    static std::uint8_t control1(const Settings& settings);  // validates
    static StatusFlags decode_status(std::uint8_t status);
    // A block read from 0x00: X Y Z (LSB first) and the status byte.
    static Reading decode(std::span<const std::uint8_t, 7> block, Range range);
    static Temperature decode_temperature(std::uint8_t lsb, std::uint8_t msb);

private:
    Qmc5883l(i2c::Device& device, Sleeper sleeper);

    void write(Register reg, std::uint8_t value);
    std::uint8_t read_one(Register reg);
    void drain();
    std::string standby_hint();

    i2c::Device* device_;
    Sleeper sleeper_;
    Settings settings_{};
    bool configured_ = false;
    bool skipped_since_collect_ = false;
};

}  // namespace magcald::chip
