#include "magcald/chip/hmc5883l/hmc5883l.hpp"

#include "magcald/chip/probe_read.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace magcald::chip {
namespace {

using std::chrono::microseconds;
using namespace std::chrono_literals;

constexpr std::array<double, 8> kGainTable{1370, 1090, 820, 660, 440, 390, 330, 230};
constexpr std::array<double, 7> kRateTable{0.75, 1.5, 3, 7.5, 15, 30, 75};
constexpr std::array<Hmc5883l::Gain, 3> kSelfTestGains{Hmc5883l::Gain::Ga4_7, Hmc5883l::Gain::Ga5_6,
                                                        Hmc5883l::Gain::Ga8_1};
// Datasheet p.2 / p.19: limits at GN=5 (390 LSB/G), scaled by gain/390 for the others.
constexpr double kSelfTestLowAt390 = 243.0, kSelfTestHighAt390 = 575.0;
// Single mode: command received -> data ready takes 6 ms (datasheet p.2).
constexpr microseconds kSingleMeasurement = 6ms;
constexpr microseconds kSlack = 20ms;

std::uint8_t reg(Hmc5883l::Register r) { return static_cast<std::uint8_t>(r); }

std::int16_t big_endian(std::uint8_t msb, std::uint8_t lsb) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>((msb << 8) | lsb));
}

microseconds period_of(Hmc5883l::OutputRate rate) {
    return microseconds(static_cast<long long>(std::llround(1e6 / Hmc5883l::rate_hz(rate))));
}

std::string hex_bytes(const std::array<std::uint8_t, 3>& bytes) {
    return fmt::format("{:02x} {:02x} {:02x}", bytes[0], bytes[1], bytes[2]);
}

std::string ascii_bytes(const std::array<std::uint8_t, 3>& bytes) {
    std::string text;
    for (auto b : bytes) text += (b >= 0x20 && b < 0x7f) ? static_cast<char>(b) : '.';
    return text;
}

constexpr const char* kQmcHint =
    "boards sold as HMC5883L (GY-271, GY-273) often carry a QST QMC5883L instead, which answers at "
    "address 0x0d and is register-incompatible; `i2cdetect -y <bus>` shows which address answers";


}  // namespace

Hmc5883l::Sleeper Hmc5883l::real_sleeper() {
    return [](microseconds duration) { std::this_thread::sleep_for(duration); };
}

Hmc5883l::Hmc5883l(i2c::Device& device, Sleeper sleeper) : device_(&device) { set_sleeper(std::move(sleeper)); }

void Hmc5883l::set_sleeper(Sleeper sleeper) { sleeper_ = sleeper ? std::move(sleeper) : real_sleeper(); }

double Hmc5883l::gain_lsb_per_gauss(Gain gain) {
    const auto code = static_cast<std::size_t>(gain);
    if (code >= kGainTable.size()) throw Error(fmt::format("HMC5883L gain code {} is out of range 0..7", code));
    return kGainTable[code];
}

std::optional<Hmc5883l::Gain> Hmc5883l::gain_for_lsb_per_gauss(double lsb_per_gauss) {
    for (std::size_t code = 0; code < kGainTable.size(); ++code)
        if (kGainTable[code] == lsb_per_gauss) return static_cast<Gain>(code);
    return std::nullopt;
}

std::string Hmc5883l::gain_choices() { return fmt::format("{}", fmt::join(kGainTable, " ")); }

std::optional<Hmc5883l::Averaging> Hmc5883l::averaging_for_count(int measurements) {
    switch (measurements) {
        case 1: return Averaging::X1;
        case 2: return Averaging::X2;
        case 4: return Averaging::X4;
        case 8: return Averaging::X8;
        default: return std::nullopt;
    }
}

Hmc5883l::Settings Hmc5883l::continuous_settings(Gain gain, Averaging averaging, double sample_rate_hz) {
    Settings settings{.averaging = averaging, .rate = OutputRate::Hz75, .gain = gain, .mode = Mode::Continuous};
    for (std::size_t code = 0; code < kRateTable.size(); ++code) {
        if (kRateTable[code] >= sample_rate_hz) {
            settings.rate = static_cast<OutputRate>(code);
            break;
        }
    }
    return settings;
}

double Hmc5883l::rate_hz(OutputRate rate) {
    const auto index = static_cast<std::size_t>(rate);
    if (index >= kRateTable.size())
        throw Error(fmt::format("HMC5883L output rate code {} is out of range 0..6", index));
    return kRateTable[index];
}

std::uint8_t Hmc5883l::config_a(Averaging averaging, OutputRate rate, Bias bias) {
    return static_cast<std::uint8_t>((static_cast<unsigned>(averaging) << 5) | (static_cast<unsigned>(rate) << 2) |
                                     static_cast<unsigned>(bias));
}

double Hmc5883l::self_test_low_limit(Gain gain) { return kSelfTestLowAt390 * gain_lsb_per_gauss(gain) / 390.0; }

double Hmc5883l::self_test_high_limit(Gain gain) { return kSelfTestHighAt390 * gain_lsb_per_gauss(gain) / 390.0; }

// --- probing -------------------------------------------------------------------------------

namespace {
std::array<std::uint8_t, 3> read_id(i2c::Device& device) {
    std::array<std::uint8_t, 3> id{};
    read_probe_registers(device, static_cast<std::uint8_t>(Hmc5883l::Register::IdA), id, kQmcHint);
    return id;
}
}  // namespace

std::optional<Hmc5883l> Hmc5883l::probe(i2c::Device& device, Sleeper sleeper) {
    if (read_id(device) != kId) return std::nullopt;
    return Hmc5883l(device, std::move(sleeper));
}

std::string Hmc5883l::describe_id_mismatch(const std::string& device_description,
                                           const std::array<std::uint8_t, 3>& id) {
    std::string text = fmt::format(
        "no HMC5883L on {}: identification registers 0x0a..0x0c read {} (\"{}\"), expected {} (\"H43\")",
        device_description, hex_bytes(id), ascii_bytes(id), hex_bytes(kId));
    if (id == kId) return text + " (they match now; the chip may have answered unreliably)";
    if (id[0] == 'H') return text + "; the 'H' suggests another Honeywell part, which magcald does not drive";
    return text + "; " + kQmcHint;
}

std::string Hmc5883l::probe_error(i2c::Device& device) {
    return describe_id_mismatch(device.description(), read_id(device));
}

Hmc5883l Hmc5883l::open(i2c::Device& device, Sleeper sleeper) {
    const auto id = read_id(device);
    if (id != kId) throw Error(describe_id_mismatch(device.description(), id));
    return Hmc5883l(device, std::move(sleeper));
}

// --- configuration -------------------------------------------------------------------------

void Hmc5883l::write(Register r, std::uint8_t value) { device_->write_register(reg(r), value); }

void Hmc5883l::configure(const Settings& settings) {
    gain_lsb_per_gauss(settings.gain);  // validates
    rate_hz(settings.rate);
    write(Register::ConfigA, config_a(settings.averaging, settings.rate, Bias::Normal));
    write(Register::ConfigB, config_b(settings.gain));
    write(Register::Mode, static_cast<std::uint8_t>(settings.mode));
    if (!configured_ || settings.gain != settings_.gain) drop_next_reading_ = true;
    settings_ = settings;
    configured_ = true;
}

// --- reading -------------------------------------------------------------------------------

std::uint8_t Hmc5883l::read_status() {
    std::array<std::uint8_t, 1> status{};
    device_->read_registers(reg(Register::Status), status);
    return status[0];
}

// Polls RDY every `poll` until `timeout` worth of sleeping has passed.
void Hmc5883l::wait_until_ready(microseconds timeout, microseconds poll) {
    microseconds waited{0};
    for (;;) {
        const std::uint8_t status = read_status();
        if (status & static_cast<std::uint8_t>(Status::Ready)) return;
        if (waited >= timeout)
            throw Error(fmt::format("the HMC5883L on {} had no new data after {} ms (status register {:#04x})",
                                    device_->description(), waited.count() / 1000, status));
        sleeper_(poll);
        waited += poll;
    }
}

std::array<std::uint8_t, 6> Hmc5883l::acquire_continuous(OutputRate rate) {
    // The first set after a mode/config write takes 2/f_DO; allow three periods and slack.
    const microseconds period = period_of(rate);
    const microseconds poll = std::clamp(period / 8, microseconds(1ms), microseconds(10ms));
    wait_until_ready(3 * period + kSlack, poll);
    std::array<std::uint8_t, 6> bytes{};
    device_->read_registers(reg(Register::DataXMsb), bytes);
    return bytes;
}

std::array<std::uint8_t, 6> Hmc5883l::acquire() {
    switch (settings_.mode) {
    case Mode::Continuous:
        return acquire_continuous(settings_.rate);
    case Mode::Single: {
        write(Register::Mode, static_cast<std::uint8_t>(Mode::Single));
        sleeper_(kSingleMeasurement);
        wait_until_ready(kSlack, 1ms);
        std::array<std::uint8_t, 6> bytes{};
        device_->read_registers(reg(Register::DataXMsb), bytes);
        return bytes;
    }
    case Mode::Idle:
        break;
    }
    throw Error(fmt::format("the HMC5883L on {} is configured idle; choose continuous or single mode to measure",
                            device_->description()));
}

Hmc5883l::Reading Hmc5883l::decode(const std::array<std::uint8_t, 6>& bytes) const {
    Reading reading;
    // Chip order X, Z, Y; sensor order X, Y, Z.
    reading.raw = {big_endian(bytes[0], bytes[1]), big_endian(bytes[4], bytes[5]), big_endian(bytes[2], bytes[3])};
    reading.gain = settings_.gain;
    for (int axis = 0; axis < 3; ++axis) {
        const bool overflow = reading.raw[axis] == kOverflow;
        reading.saturated = reading.saturated || overflow;
        reading.counts[axis] = overflow ? std::numeric_limits<double>::quiet_NaN() : reading.raw[axis];
    }
    return reading;
}

Hmc5883l::Reading Hmc5883l::read() {
    if (!configured_)
        throw Error(fmt::format("the HMC5883L driver on {} was asked for a reading before configure()",
                                device_->description()));
    bool discarded = false;
    if (drop_next_reading_) {
        acquire();  // still measured with the previous gain (datasheet p.13)
        drop_next_reading_ = false;
        discarded = true;
    }
    Reading reading = decode(acquire());
    reading.discarded_stale = discarded;
    return reading;
}

Hmc5883l::Reading Hmc5883l::collect() {
    if (!configured_)
        throw Error(fmt::format("the HMC5883L driver on {} was asked for data before configure()",
                                device_->description()));
    std::array<std::uint8_t, 6> bytes{};
    device_->read_registers(reg(Register::DataXMsb), bytes);
    drop_next_reading_ = false;  // the caller's schedule waited the old gain's data set out
    return decode(bytes);
}

std::array<std::uint8_t, 3> Hmc5883l::read_configuration() {
    std::array<std::uint8_t, 3> bytes{};
    device_->read_registers(reg(Register::ConfigA), bytes);
    return bytes;
}

std::array<std::uint8_t, 3> Hmc5883l::expected_configuration() const {
    return {config_a(settings_.averaging, settings_.rate, Bias::Normal), config_b(settings_.gain),
            static_cast<std::uint8_t>(settings_.mode)};
}

// --- self-test -----------------------------------------------------------------------------

// One bias direction: switch CRA, throw away the data set the switch interrupted, keep the next.
Hmc5883l::Reading Hmc5883l::bias_reading(Bias bias) {
    write(Register::ConfigA, config_a(settings_.averaging, OutputRate::Hz15, bias));
    acquire_continuous(OutputRate::Hz15);
    return decode(acquire_continuous(OutputRate::Hz15));
}

Hmc5883l::SelfTestResult Hmc5883l::self_test_at(Gain gain) {
    SelfTestResult result;
    result.gain = gain;
    result.low_limit = self_test_low_limit(gain);
    result.high_limit = self_test_high_limit(gain);

    // Datasheet order: CRA (positive bias), CRB (gain), mode (continuous).
    write(Register::ConfigA, config_a(settings_.averaging, OutputRate::Hz15, Bias::Positive));
    write(Register::ConfigB, config_b(gain));
    write(Register::Mode, static_cast<std::uint8_t>(Mode::Continuous));
    settings_.gain = gain;  // decode() labels readings with it
    acquire_continuous(OutputRate::Hz15);  // the old gain's data set
    const Reading positive = decode(acquire_continuous(OutputRate::Hz15));
    const Reading negative = bias_reading(Bias::Negative);

    result.saturated = positive.saturated || negative.saturated;
    result.passed = !result.saturated;
    for (int axis = 0; axis < 3; ++axis) {
        const double p = positive.counts[axis], n = negative.counts[axis];
        result.axes[axis] = {p, n};
        const bool inside = p >= result.low_limit && p <= result.high_limit && n <= -result.low_limit &&
                            n >= -result.high_limit;
        result.passed = result.passed && inside;
    }
    return result;
}

Hmc5883l::SelfTestResult Hmc5883l::self_test() {
    const Settings saved = settings_;
    SelfTestResult result;
    for (Gain gain : kSelfTestGains) {
        result = self_test_at(gain);
        if (result.passed) break;
    }
    settings_.gain = result.gain;
    configure(saved);

    const auto& a = result.axes;
    result.summary = fmt::format(
        "self-test {} at gain code {} ({} LSB/G): X {:+.0f}/{:+.0f}, Y {:+.0f}/{:+.0f}, Z {:+.0f}/{:+.0f} counts "
        "(positive/negative bias), limits {:.0f}..{:.0f}{}",
        result.passed ? "passed" : "FAILED", static_cast<unsigned>(result.gain), gain_lsb_per_gauss(result.gain), a[0].positive,
        a[0].negative, a[1].positive, a[1].negative, a[2].positive, a[2].negative, result.low_limit,
        result.high_limit, result.saturated ? "; an axis saturated (-4096) even at the lowest gain" : "");
    return result;
}

}  // namespace magcald::chip
