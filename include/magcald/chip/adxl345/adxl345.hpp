// Analog Devices ADXL345 accelerometer driver over the abstract I2C device (tilt.md section 3;
// "DS" is the ADXL345 data sheet rev. E). The GY-85 carries it at 0x53 beside an HMC5883L.
//
// Layers, as in the magnetometer drivers:
//   - pure functions (static, no bus): settings -> register bytes, an 8-byte block
//     (INT_SOURCE, DATA_FORMAT, X Y Z) -> status / counts / g / saturation;
//   - single transactions: probe() (DEVID), collect() (ONE block read 0x30..0x37);
//   - self_test(), the one part that waits, through an injectable Sleeper.
//
// Always in full resolution: 256 LSB/g (3.9 mg/LSB) in every range, so the scale never
// changes with the range, only how many bits the output uses.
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

class Adxl345 {
public:
    static constexpr std::uint8_t kAddress = 0x53;     // ALT ADDRESS grounded (the GY-85)
    static constexpr std::uint8_t kAltAddress = 0x1D;  // ALT ADDRESS high
    static constexpr std::uint8_t kDeviceId = 0xE5;    // DEVID, DS Register 0x00
    static constexpr double kLsbPerG = 256;            // full resolution, 3.9 mg/LSB (DS Table 1)

    enum class Register : std::uint8_t {
        DeviceId = 0x00,
        BwRate = 0x2C,    // LOW_POWER D4, rate D3:D0
        PowerCtl = 0x2D,  // Measure D3
        IntSource = 0x30,
        DataFormat = 0x31,  // SELF_TEST D7, SPI D6, INT_INVERT D5, FULL_RES D3, Justify D2, Range D1:D0
        DataX0 = 0x32,      // X Y Z little-endian 0x32..0x37
        DataX1 = 0x33,
        DataY0 = 0x34,
        DataY1 = 0x35,
        DataZ0 = 0x36,
        DataZ1 = 0x37,
    };
    enum class PowerCtl : std::uint8_t { Measure = 0x08 };
    enum class DataFormat : std::uint8_t { FullResolution = 0x08, Justify = 0x04, SelfTest = 0x80 };
    // INT_SOURCE: DATA_READY is set whatever INT_ENABLE says, and cleared by reading the data (DS).
    enum class IntSource : std::uint8_t { Overrun = 0x01, DataReady = 0x80 };
    enum class Range : std::uint8_t { G2 = 0, G4 = 1, G8 = 2, G16 = 3 };

    // BW_RATE codes 0x00..0x0F: 0.10 Hz * 2^code, 0x0A = 100 Hz, 0x0F = 3200 Hz; the bandwidth
    // is half the output rate. Above 0x0D (800 Hz) an I2C bus cannot keep up (DS: 400 kHz I2C
    // carries at most 800 Hz, 100 kHz, the Raspberry Pi's default, 200 Hz), so magcald stops there.
    static constexpr std::uint8_t kMaxRateCode = 0x0D;

    struct Settings {
        Range range = Range::G2;
        std::uint8_t rate_code = 0x08;  // 25 Hz, 12.5 Hz bandwidth: the slowest above a 15 Hz sample rate
        bool operator==(const Settings&) const = default;
    };

    struct Reading {
        std::array<std::int16_t, 3> raw{};            // X Y Z as read
        Eigen::Vector3d g = Eigen::Vector3d::Zero();  // raw / 256; NaN on a saturated axis
        std::array<bool, 3> saturated{};              // at the extreme of the range's bits
        bool data_ready = false;                      // INT_SOURCE's DATA_READY for this block
        bool any_saturated() const { return saturated[0] || saturated[1] || saturated[2]; }
    };

    struct SelfTestResult {
        bool passed = false;
        std::array<double, 3> off{}, on{};      // mean counts, self-test off / on (256 LSB/g)
        std::array<double, 3> low{}, high{};    // the pass window of the change, counts
        std::string summary;
        std::string details;
    };

    using Sleeper = std::function<void(std::chrono::microseconds)>;
    static Sleeper real_sleeper();

    // Reads DEVID only and writes nothing; nullopt unless it is 0xE5. A NACK propagates as
    // i2c::BusError with the address hint.
    static std::optional<Adxl345> probe(i2c::Device& device, Sleeper sleeper = {});
    static std::string probe_error(i2c::Device& device);
    static std::string describe_device_id_mismatch(const std::string& device_description, std::uint8_t device_id);

    // Standby, BW_RATE, DATA_FORMAT, then Measure: the DS recommends configuring in standby.
    void configure(const Settings& settings);
    const Settings& settings() const { return settings_; }
    bool configured() const { return configured_; }

    // ONE block read 0x30..0x37: INT_SOURCE first, so DATA_READY still says whether the data
    // behind it is new (reading the data clears it). nullopt when it is not.
    std::optional<Reading> collect();
    // Empty when BW_RATE, POWER_CTL and DATA_FORMAT hold what configure() wrote, else the words.
    std::string check_configuration();

    // DS "Self-Test": at +-16 g full resolution and 100 Hz, the mean of kSelfTestSamples with
    // SELF_TEST off and on; the change must lie in the window below. Restores the
    // configuration afterwards, also when something throws halfway. Needs configure() first.
    //
    // The window: DS Table 15 gives the change at a 2.5 V supply (X 50..540, Y -540..-50,
    // Z 75..875 LSB) and Table 14 scales it with the supply (3.3 V: X/Y x1.77, Z x1.47). The
    // driver cannot know the supply (GY-85 boards regulate to 3.3 V; others run at 2.5 V), so it
    // accepts from the 2.5 V minimum to the 3.3 V maximum: X 50..956, Y -956..-50, Z 75..1286.
    SelfTestResult self_test();
    static constexpr int kSelfTestSamples = 10;
    static constexpr std::uint8_t kSelfTestRateCode = 0x0A;  // 100 Hz, as the DS's procedure
    static constexpr int kSelfTestSettleSamples = 4;         // samples dropped after each switch
    static std::array<double, 3> self_test_low();
    static std::array<double, 3> self_test_high();

    void set_sleeper(Sleeper sleeper);
    i2c::Device& device() const { return *device_; }

    // --- pure parts -----------------------------------------------------------------------
    static int range_g(Range range);
    static Range range_from_g(int g);  // Error naming 2, 4, 8, 16
    static double rate_hz(std::uint8_t rate_code);
    // The slowest output rate >= sample_rate_hz; Error beyond 800 Hz or for <= 0.
    static std::uint8_t rate_code_for_sample_rate(double sample_rate_hz);
    // The output rate whose bandwidth (rate / 2) is the widest not above filter_hz; Error below
    // 0.05 Hz (the slowest rate's bandwidth) or, above 400 Hz, the widest (800 Hz rate) is taken.
    static std::uint8_t rate_code_for_filter(double filter_hz);
    // Full resolution: 10 bits at +-2 g up to 13 bits at +-16 g (DS Table 1 / Register 0x31).
    static int output_bits(Range range);
    static void validate(const Settings& settings);
    static std::uint8_t data_format_byte(Range range);  // FULL_RES | range, right-justified
    // A block read from 0x30: INT_SOURCE, DATA_FORMAT, then X Y Z least significant byte first.
    static Reading decode(std::span<const std::uint8_t, 8> block, Range range);

    Adxl345(const Adxl345&) = delete;
    Adxl345& operator=(const Adxl345&) = delete;
    Adxl345(Adxl345&&) noexcept = default;
    Adxl345& operator=(Adxl345&&) noexcept = default;

private:
    Adxl345(i2c::Device& device, Sleeper sleeper);

    void write(Register reg, std::uint8_t value);
    void write_configuration(std::uint8_t rate_code, std::uint8_t data_format);
    std::array<double, 3> mean_counts();
    SelfTestResult measure_self_test();

    i2c::Device* device_;
    Sleeper sleeper_;
    Settings settings_{};
    bool configured_ = false;
};

}  // namespace magcald::chip
