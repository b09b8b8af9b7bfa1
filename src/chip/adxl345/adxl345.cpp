#include "magcald/chip/adxl345/adxl345.hpp"

#include "magcald/chip/probe_read.hpp"
#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <thread>

namespace magcald::chip {
namespace {

using std::chrono::microseconds;

constexpr std::array<int, 4> kRangesG{2, 4, 8, 16};  // DATA_FORMAT range D1:D0
constexpr std::uint8_t kRateMask = 0x0F;
constexpr std::uint8_t kFastestRateCode = 0x0F;  // 3200 Hz
constexpr std::array<const char*, 3> kAxisNames{"X", "Y", "Z"};

// DS Table 15 (2.5 V) lows and Table 14's 3.3 V factors on its highs; see the header.
constexpr std::array<double, 3> kSelfTestLow{50, -540 * 1.77, 75};
constexpr std::array<double, 3> kSelfTestHigh{540 * 1.77, -50, 875 * 1.47};

std::uint8_t reg(Adxl345::Register r) { return static_cast<std::uint8_t>(r); }
template <typename Enum>
std::uint8_t bit(Enum e) { return static_cast<std::uint8_t>(e); }

std::int16_t little_endian(std::uint8_t lsb, std::uint8_t msb) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>((msb << 8) | lsb));
}

constexpr const char* kAddressHint =
    "an ADXL345 answers at 0x53 (ALT ADDRESS low, the GY-85) or 0x1d, an MPU6050 at 0x68 or 0x69; "
    "`i2cdetect -y <bus>` shows which address answers";

std::uint8_t read_device_id(i2c::Device& device) {
    std::array<std::uint8_t, 1> byte{};
    read_probe_registers(device, reg(Adxl345::Register::DeviceId), byte, kAddressHint);
    return byte[0];
}

microseconds period_of(std::uint8_t rate_code) {
    return microseconds(static_cast<long long>(std::llround(1e6 / Adxl345::rate_hz(rate_code))));
}

}  // namespace

Adxl345::Sleeper Adxl345::real_sleeper() {
    return [](microseconds duration) { std::this_thread::sleep_for(duration); };
}

Adxl345::Adxl345(i2c::Device& device, Sleeper sleeper) : device_(&device) { set_sleeper(std::move(sleeper)); }

void Adxl345::set_sleeper(Sleeper sleeper) { sleeper_ = sleeper ? std::move(sleeper) : real_sleeper(); }

// --- tables --------------------------------------------------------------------------------

int Adxl345::range_g(Range range) {
    const auto code = static_cast<std::size_t>(range);
    if (code >= kRangesG.size())
        throw Error(fmt::format("ADXL345 range code {} is not one of 0..3 (2, 4, 8, 16 g)", code));
    return kRangesG[code];
}

Adxl345::Range Adxl345::range_from_g(int g) {
    for (std::size_t i = 0; i < kRangesG.size(); ++i)
        if (g == kRangesG[i]) return static_cast<Range>(i);
    throw Error(fmt::format("the ADXL345 has no +-{} g range: choose 2, 4, 8 or 16 g", g));
}

double Adxl345::rate_hz(std::uint8_t rate_code) {
    if (rate_code > kFastestRateCode)
        throw Error(fmt::format("ADXL345 rate code {:#04x} is not one of 0x00..0x0f", rate_code));
    return 3200.0 / static_cast<double>(1u << (kFastestRateCode - rate_code));
}

std::uint8_t Adxl345::rate_code_for_sample_rate(double sample_rate_hz) {
    if (sample_rate_hz > 0)
        for (std::uint8_t code = 0; code <= kMaxRateCode; ++code)
            if (rate_hz(code) >= sample_rate_hz) return code;
    throw Error(fmt::format("the ADXL345 on I2C delivers at most 800 samples a second (output rates 0.10 Hz doubling "
                            "up to 800 Hz): a sample rate of {} Hz is out of reach",
                            sample_rate_hz));
}

std::uint8_t Adxl345::rate_code_for_filter(double filter_hz) {
    for (int code = kMaxRateCode; code >= 0; --code)
        if (rate_hz(static_cast<std::uint8_t>(code)) / 2 <= filter_hz) return static_cast<std::uint8_t>(code);
    throw Error(fmt::format("the ADXL345 has no low-pass filter of {} Hz or narrower: its bandwidth is half the "
                            "output rate, 0.05 Hz doubling up to 400 Hz (a wider request gets the widest not above "
                            "it)",
                            filter_hz));
}

int Adxl345::output_bits(Range range) {
    range_g(range);  // validates
    return 10 + static_cast<int>(range);  // one more bit per doubling of the range
}

void Adxl345::validate(const Settings& settings) {
    range_g(settings.range);
    if (settings.rate_code > kMaxRateCode)
        throw Error(fmt::format("ADXL345 rate code {:#04x} ({} Hz) is beyond what I2C carries: choose 0x00..0x0d "
                                "(0.10..800 Hz)",
                                settings.rate_code, rate_hz(settings.rate_code & kRateMask)));
}

std::uint8_t Adxl345::data_format_byte(Range range) {
    return static_cast<std::uint8_t>(bit(DataFormat::FullResolution) | static_cast<std::uint8_t>(range));
}

// --- decoding ------------------------------------------------------------------------------

Adxl345::Reading Adxl345::decode(std::span<const std::uint8_t, 8> block, Range range) {
    Reading reading;
    reading.data_ready = (block[0] & bit(IntSource::DataReady)) != 0;
    // Full resolution, right-justified: the value is sign-extended to 16 bits and spans
    // -2^(n-1)..2^(n-1)-1 for n output bits; either end is a rail.
    const int limit = 1 << (output_bits(range) - 1);
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const std::int16_t raw = little_endian(block[2 + 2 * axis], block[3 + 2 * axis]);
        reading.raw[axis] = raw;
        reading.saturated[axis] = raw <= -limit || raw >= limit - 1;
        reading.g[static_cast<Eigen::Index>(axis)] = reading.saturated[axis] ? nan : raw / kLsbPerG;
    }
    return reading;
}

// --- probing -------------------------------------------------------------------------------

std::string Adxl345::describe_device_id_mismatch(const std::string& device_description, std::uint8_t device_id) {
    std::string text = fmt::format("no ADXL345 on {}: DEVID (0x00) reads {:#04x}, expected 0xe5", device_description,
                                   device_id);
    if (device_id == kDeviceId) return text + " (it matches now; the chip may have answered unreliably)";
    return text + "; another chip answers at this address, or nothing drives the bus; " + kAddressHint;
}

std::optional<Adxl345> Adxl345::probe(i2c::Device& device, Sleeper sleeper) {
    if (read_device_id(device) != kDeviceId) return std::nullopt;
    return Adxl345(device, std::move(sleeper));
}

std::string Adxl345::probe_error(i2c::Device& device) {
    return describe_device_id_mismatch(device.description(), read_device_id(device));
}

// --- configuration -------------------------------------------------------------------------

void Adxl345::write(Register r, std::uint8_t value) { device_->write_register(reg(r), value); }

// Standby first: the DS recommends configuring the part there, then entering measurement.
void Adxl345::write_configuration(std::uint8_t rate_code, std::uint8_t data_format) {
    write(Register::PowerCtl, 0x00);
    write(Register::BwRate, rate_code);  // LOW_POWER clear: the lower-noise mode
    write(Register::DataFormat, data_format);
    write(Register::PowerCtl, bit(PowerCtl::Measure));
}

void Adxl345::configure(const Settings& settings) {
    validate(settings);  // before any write
    write_configuration(settings.rate_code, data_format_byte(settings.range));
    settings_ = settings;
    configured_ = true;
}

std::optional<Adxl345::Reading> Adxl345::collect() {
    if (!configured_)
        throw Error(fmt::format("the ADXL345 driver on {} was asked for data before configure()",
                                device_->description()));
    std::array<std::uint8_t, 8> block{};
    device_->read_registers(reg(Register::IntSource), block);
    Reading reading = decode(block, settings_.range);
    if (!reading.data_ready) return std::nullopt;
    return reading;
}

std::string Adxl345::check_configuration() {
    std::array<std::uint8_t, 2> rate_power{};  // BW_RATE, POWER_CTL
    device_->read_registers(reg(Register::BwRate), rate_power);
    std::array<std::uint8_t, 1> format{};
    device_->read_registers(reg(Register::DataFormat), format);
    const std::uint8_t measure = bit(PowerCtl::Measure), data_format = data_format_byte(settings_.range);
    if (rate_power[0] == settings_.rate_code && rate_power[1] == measure && format[0] == data_format) return {};
    const bool standby = (rate_power[1] & measure) == 0;
    return fmt::format("the ADXL345's configuration reads back BW_RATE {:#04x} POWER_CTL {:#04x} DATA_FORMAT {:#04x}, "
                       "configured {:#04x} {:#04x} {:#04x}{}",
                       rate_power[0], rate_power[1], format[0], settings_.rate_code, measure, data_format,
                       standby ? " (standby, the power-on state: the chip was reset, by a power glitch perhaps; "
                                 "configure it again)"
                               : "");
}

// --- self-test -----------------------------------------------------------------------------

std::array<double, 3> Adxl345::self_test_low() { return kSelfTestLow; }
std::array<double, 3> Adxl345::self_test_high() { return kSelfTestHigh; }

std::array<double, 3> Adxl345::mean_counts() {
    const microseconds period = period_of(kSelfTestRateCode);
    sleeper_(kSelfTestSettleSamples * period);  // the output settles after a switch
    std::array<double, 3> sum{};
    for (int i = 0; i < kSelfTestSamples; ++i) {
        sleeper_(period);
        std::array<std::uint8_t, 6> data{};
        device_->read_registers(reg(Register::DataX0), data);
        for (std::size_t axis = 0; axis < 3; ++axis) sum[axis] += little_endian(data[2 * axis], data[2 * axis + 1]);
    }
    for (double& s : sum) s /= kSelfTestSamples;
    return sum;
}

Adxl345::SelfTestResult Adxl345::measure_self_test() {
    // +-16 g full resolution: room for gravity plus the whole self-test shift (DS).
    const std::uint8_t format = data_format_byte(Range::G16);
    write_configuration(kSelfTestRateCode, format);
    SelfTestResult result;
    result.off = mean_counts();
    write(Register::DataFormat, static_cast<std::uint8_t>(format | bit(DataFormat::SelfTest)));
    result.on = mean_counts();
    result.low = kSelfTestLow;
    result.high = kSelfTestHigh;
    result.passed = true;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const double change = result.on[axis] - result.off[axis];
        result.passed = result.passed && change >= result.low[axis] && change <= result.high[axis];
    }
    return result;
}

Adxl345::SelfTestResult Adxl345::self_test() {
    if (!configured_)
        throw Error(fmt::format("the ADXL345 self-test on {} needs configure() first (it restores that configuration)",
                                device_->description()));
    const std::uint8_t saved_format = data_format_byte(settings_.range);
    SelfTestResult result;
    try {
        result = measure_self_test();
    } catch (...) {
        // Halfway: SELF_TEST may still be on. Put the chip back (best effort: the bus may be what
        // failed), then report the first failure.
        try {
            write_configuration(settings_.rate_code, saved_format);
        } catch (const Error&) {
        }
        throw;
    }
    write_configuration(settings_.rate_code, saved_format);

    result.details = "axis  self-test off   on  change  pass window (counts, 256 LSB/g)\n";
    std::string figures;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const double change = result.on[axis] - result.off[axis];
        result.details += fmt::format("{:>4} {:>14.0f} {:>4.0f} {:>7.0f}  {:.0f}..{:.0f}\n", kAxisNames[axis],
                                      result.off[axis], result.on[axis], change, result.low[axis], result.high[axis]);
        figures += fmt::format("{}{} {:+.0f}", axis == 0 ? "" : ", ", kAxisNames[axis], change);
    }
    result.summary = fmt::format("ADXL345 self-test {}: change {} counts (windows X 50..956, Y -956..-50, Z "
                                 "75..1286: data sheet Tables 14-15, 2.5 to 3.3 V supply)",
                                 result.passed ? "passed" : "FAILED", figures);
    return result;
}

}  // namespace magcald::chip
