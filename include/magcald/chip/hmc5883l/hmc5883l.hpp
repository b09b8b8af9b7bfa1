// Honeywell HMC5883L driver over the abstract I2C device (see shared hmc5883l.md).
//
// State, explicitly: a driver comes out of probe() "probed" (the ID matched, nothing written);
// configure() makes it "configured" (CRA, CRB and mode written); read() and the idle check need
// that. Every wait goes through an injectable Sleeper, so tests on a mock or a simulated clock
// run instantly.
//
// The gain caveat: the first measurement after a gain (CRB) change is still taken with the
// OLD gain (datasheet p.13). read() therefore reads that data set, throws it away and returns
// the next one, with Reading::discarded_stale set so callers can see it happened. The first
// configure() of a driver counts as a gain change (the chip's previous gain is unknown).
#pragma once

#include "magcald/i2c/device.hpp"

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace magcald::chip {

class Hmc5883l {
public:
    static constexpr std::uint8_t kAddress = 0x1E;
    static constexpr std::array<std::uint8_t, 3> kId{'H', '4', '3'};
    static constexpr std::int16_t kOverflow = -4096;  // an axis whose ADC over/underflowed

    enum class Register : std::uint8_t {
        ConfigA = 0x00,
        ConfigB = 0x01,
        Mode = 0x02,
        DataXMsb = 0x03,  // X MSB, X LSB, Z MSB, Z LSB, Y MSB, Y LSB
        Status = 0x09,
        IdA = 0x0A,       // 'H'
        IdB = 0x0B,       // '4'
        IdC = 0x0C,       // '3'
    };
    // Status register bits.
    enum class Status : std::uint8_t { Ready = 0x01, Lock = 0x02 };

    enum class Averaging : std::uint8_t { X1 = 0, X2 = 1, X4 = 2, X8 = 3 };
    // CRB GN2:GN0, named by the field range (gauss) of each setting (datasheet table 9).
    enum class Gain : std::uint8_t { Ga0_88 = 0, Ga1_3 = 1, Ga1_9 = 2, Ga2_5 = 3, Ga4_0 = 4, Ga4_7 = 5, Ga5_6 = 6, Ga8_1 = 7 };
    static constexpr Gain kDefaultGain = Gain::Ga1_3;  // 1090 LSB/G, +-1.3 G: suits the Earth's field
    enum class OutputRate : std::uint8_t {
        Hz0_75 = 0, Hz1_5 = 1, Hz3 = 2, Hz7_5 = 3, Hz15 = 4, Hz30 = 5, Hz75 = 6
    };
    // CRA MS1:MS0, the measurement configuration (Normal, or a self-test bias).
    enum class Bias : std::uint8_t { Normal = 0, Positive = 1, Negative = 2 };
    enum class Mode : std::uint8_t { Continuous = 0, Single = 1, Idle = 2 };

    struct Settings {
        Averaging averaging = Averaging::X8;
        OutputRate rate = OutputRate::Hz75;
        Gain gain = kDefaultGain;
        Mode mode = Mode::Continuous;
        bool operator==(const Settings&) const = default;
    };
    // Continuous mode at the slowest output rate that is at least `sample_rate_hz`, so every
    // read at that rate finds a fresh data set (75 Hz above 30).
    static Settings continuous_settings(Gain gain, Averaging averaging, double sample_rate_hz);

    struct Reading {
        // X Y Z counts at `gain`. A saturated axis holds NaN: -4096 is never a value.
        Eigen::Vector3d counts = Eigen::Vector3d::Zero();
        std::array<std::int16_t, 3> raw{};  // X Y Z as read, including -4096
        bool saturated = false;             // an axis read -4096
        bool discarded_stale = false;       // a data set taken with the old gain was thrown away first
        Gain gain = kDefaultGain;           // the gain these counts were taken at
    };

    struct SelfTestAxis { double positive = 0; double negative = 0; };
    struct SelfTestResult {
        bool passed = false;
        bool saturated = false;                 // the last attempt saw -4096 (axes hold NaN there)
        Gain gain = Gain::Ga4_7;                // gain the verdict was reached at
        double low_limit = 0, high_limit = 0;   // counts at that gain (negative bias: -high..-low)
        std::array<SelfTestAxis, 3> axes{};     // X Y Z counts with positive / negative bias
        std::string summary;                    // one line in words
    };

    using Sleeper = std::function<void(std::chrono::microseconds)>;
    // std::this_thread::sleep_for.
    static Sleeper real_sleeper();

    // Reads the identification registers A..C in one block read; nullopt when they are not
    // "H43" (probe_error() gives the words). A bus error propagates as i2c::BusError; when no
    // device acknowledged (ENXIO / EREMOTEIO) its text gains a hint about QMC5883L boards.
    static std::optional<Hmc5883l> probe(i2c::Device& device, Sleeper sleeper = {});
    // The words for why probe() said no: the bytes read (hex and ASCII), and a QMC5883L hint
    // where that is likely. Reads the ID again.
    static std::string probe_error(i2c::Device& device);
    // probe(), throwing magcald::Error with probe_error()'s words when the ID does not match.
    static Hmc5883l open(i2c::Device& device, Sleeper sleeper = {});
    // The mismatch text for ID bytes `id` read from `device_description`.
    static std::string describe_id_mismatch(const std::string& device_description,
                                            const std::array<std::uint8_t, 3>& id);

    // Writes CRA (averaging, rate, normal bias), CRB (gain code << 5) and mode, in that order.
    // Throws magcald::Error for a gain or rate outside the tables. A gain change drops the next data set.
    void configure(const Settings& settings);
    const Settings& settings() const { return settings_; }
    bool configured() const { return configured_; }

    // Waits for new data (single mode: triggers one measurement first; continuous: polls the
    // status RDY bit), then reads the six data bytes in ONE block read (chip order X, Z, Y,
    // big-endian). Throws magcald::Error when not configured, idle, or no data came in time.
    Reading read();
    // ONE block read of the six data bytes, no waiting and no status read: in continuous mode
    // the caller's schedule (a data set every 1/f_DO, the first 2/f_DO after configure) says
    // when one is new. The status register cannot ride along: the pointer wraps from 0x08 back
    // to 0x03 (datasheet p.18), so a 7-byte read from 0x03 re-reads X instead of 0x09.
    Reading collect();
    // CRA, CRB and mode in ONE block read. Reading the mode register sets LOCK, which the next
    // full data read clears (that read may return the data set before the lock).
    std::array<std::uint8_t, 3> read_configuration();
    // What configure() wrote to CRA, CRB and mode.
    std::array<std::uint8_t, 3> expected_configuration() const;

    // The datasheet self-test: positive then negative bias at GN=5, each after a discarded data
    // set, against 243..575 counts scaled by gain/390; on failure retries at GN 6 and 7. Then
    // restores the previous settings (which drops the next reading: the gain changed).
    SelfTestResult self_test();

    void set_sleeper(Sleeper sleeper);
    i2c::Device& device() const { return *device_; }

    // The chip's facts, from the datasheet; other layers ask here instead of keeping copies.
    static double gain_lsb_per_gauss(Gain gain);
    // The setting with exactly this many LSB per gauss; nullopt for any other number.
    static std::optional<Gain> gain_for_lsb_per_gauss(double lsb_per_gauss);
    // "1370 1090 820 660 440 390 330 230": the allowed LSB-per-gauss values, for messages.
    static std::string gain_choices();
    // 1, 2, 4 or 8 measurements averaged per output; nullopt for any other count.
    static std::optional<Averaging> averaging_for_count(int measurements);
    static double rate_hz(OutputRate rate);
    static std::uint8_t config_a(Averaging averaging, OutputRate rate, Bias bias);
    static std::uint8_t config_b(Gain gain) { return static_cast<std::uint8_t>(static_cast<unsigned>(gain) << 5); }
    // The self-test pass limits (counts, positive bias) at a gain.
    static double self_test_low_limit(Gain gain);
    static double self_test_high_limit(Gain gain);

    // A driver talks to one device for its whole life: not copyable (two drivers would keep
    // two ideas of the chip's state), movable (Sensor moves it together with its device).
    Hmc5883l(const Hmc5883l&) = delete;
    Hmc5883l& operator=(const Hmc5883l&) = delete;
    Hmc5883l(Hmc5883l&&) noexcept = default;
    Hmc5883l& operator=(Hmc5883l&&) noexcept = default;

private:
    Hmc5883l(i2c::Device& device, Sleeper sleeper);

    void write(Register reg, std::uint8_t value);
    std::uint8_t read_status();
    void wait_until_ready(std::chrono::microseconds timeout, std::chrono::microseconds poll);
    std::array<std::uint8_t, 6> acquire();
    std::array<std::uint8_t, 6> acquire_continuous(OutputRate rate);
    Reading decode(const std::array<std::uint8_t, 6>& bytes) const;
    SelfTestResult self_test_at(Gain gain);
    Reading bias_reading(Bias bias);

    i2c::Device* device_;
    Sleeper sleeper_;
    Settings settings_{};
    bool configured_ = false;
    bool drop_next_reading_ = false;
};

}  // namespace magcald::chip
