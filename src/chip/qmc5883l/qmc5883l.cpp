#include "magcald/chip/qmc5883l/qmc5883l.hpp"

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

constexpr std::array<double, 4> kRatesHz{10, 50, 100, 200};        // ODR codes 00..11
constexpr std::array<double, 2> kRangesGauss{2, 8};                // RNG codes 00, 01
constexpr std::array<double, 2> kLsbPerGauss{12000, 3000};         // p.3 Table 2
constexpr std::array<int, 4> kOversamplingRatios{512, 256, 128, 64};  // OSR codes 00..11
constexpr microseconds kSlack = 20ms;
constexpr double kMicroteslaPerGauss = 100.0;

// Control 1 bit positions (p.18 Table 18).
constexpr unsigned kModeShift = 0, kRateShift = 2, kRangeShift = 4, kOversamplingShift = 6;

std::uint8_t reg(Qmc5883l::Register r) { return static_cast<std::uint8_t>(r); }
std::uint8_t bit(Qmc5883l::Status s) { return static_cast<std::uint8_t>(s); }
std::uint8_t bit(Qmc5883l::Control2 c) { return static_cast<std::uint8_t>(c); }
template <typename Enum>
std::size_t code(Enum e) { return static_cast<std::size_t>(e); }

std::int16_t little_endian(std::uint8_t lsb, std::uint8_t msb) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>((msb << 8) | lsb));
}

constexpr const char* kAddressHint =
    "a QMC5883L answers at address 0x0d, a Honeywell HMC5883L at 0x1e and a QMC5883P at 0x2c; "
    "`i2cdetect -y <bus>` shows which address answers";

Qmc5883l::Identity read_identity(i2c::Device& device) {
    std::array<std::uint8_t, 5> bytes{};
    read_probe_registers(device, static_cast<std::uint8_t>(Qmc5883l::Register::Control1), bytes, kAddressHint);
    return {bytes[0], bytes[1], bytes[2], bytes[3], bytes[4]};
}

std::string identity_bytes(const Qmc5883l::Identity& id) {
    return fmt::format("{:02x} {:02x} {:02x} {:02x} {:02x}", id.control1, id.control2, id.set_reset_period,
                       id.reserved, id.chip_id);
}

// MODE and RNG codes 10 and 11 are reserved (p.18 Table 18).
bool holds_reserved_codes(std::uint8_t control1) {
    return ((control1 >> kModeShift) & 3) > 1 || ((control1 >> kRangeShift) & 3) > 1;
}

microseconds period_of(Qmc5883l::OutputRate rate) {
    return microseconds(static_cast<long long>(std::llround(1e6 / Qmc5883l::rate_hz(rate))));
}

}  // namespace

Qmc5883l::Sleeper Qmc5883l::real_sleeper() {
    return [](microseconds duration) { std::this_thread::sleep_for(duration); };
}

Qmc5883l::Qmc5883l(i2c::Device& device, Sleeper sleeper) : device_(&device) { set_sleeper(std::move(sleeper)); }

void Qmc5883l::set_sleeper(Sleeper sleeper) { sleeper_ = sleeper ? std::move(sleeper) : real_sleeper(); }

// --- tables --------------------------------------------------------------------------------

double Qmc5883l::rate_hz(OutputRate rate) {
    if (code(rate) >= kRatesHz.size())
        throw Error(fmt::format("QMC5883L output rate code {} is not one of 0..3 (10, 50, 100, 200 Hz)", code(rate)));
    return kRatesHz[code(rate)];
}

double Qmc5883l::range_gauss(Range range) {
    if (code(range) >= kRangesGauss.size())
        throw Error(fmt::format("QMC5883L range code {} is not one of 0 (2 G) or 1 (8 G); 2 and 3 are reserved",
                                code(range)));
    return kRangesGauss[code(range)];
}

double Qmc5883l::lsb_per_gauss(Range range) {
    range_gauss(range);  // validates
    return kLsbPerGauss[code(range)];
}

double Qmc5883l::microtesla_per_lsb(Range range) { return kMicroteslaPerGauss / lsb_per_gauss(range); }

int Qmc5883l::oversampling_ratio(Oversampling oversampling) {
    if (code(oversampling) >= kOversamplingRatios.size())
        throw Error(fmt::format("QMC5883L over-sample ratio code {} is not one of 0..3 (512, 256, 128, 64)",
                                code(oversampling)));
    return kOversamplingRatios[code(oversampling)];
}

Qmc5883l::OutputRate Qmc5883l::rate_from_hz(double hz) {
    for (std::size_t i = 0; i < kRatesHz.size(); ++i)
        if (hz == kRatesHz[i]) return static_cast<OutputRate>(i);
    throw Error(fmt::format("QMC5883L output rate {} Hz is not supported: choose 10, 50, 100 or 200 Hz", hz));
}

Qmc5883l::Range Qmc5883l::range_from_gauss(double gauss) {
    for (std::size_t i = 0; i < kRangesGauss.size(); ++i)
        if (gauss == kRangesGauss[i]) return static_cast<Range>(i);
    throw Error(fmt::format("QMC5883L range {} G is not supported: choose 2 G (12000 LSB/G) or 8 G (3000 LSB/G)",
                            gauss));
}

Qmc5883l::Oversampling Qmc5883l::oversampling_from_ratio(int ratio) {
    for (std::size_t i = 0; i < kOversamplingRatios.size(); ++i)
        if (ratio == kOversamplingRatios[i]) return static_cast<Oversampling>(i);
    throw Error(fmt::format("QMC5883L over-sample ratio {} is not supported: choose 64, 128, 256 or 512", ratio));
}

void Qmc5883l::validate(const Settings& settings) {
    rate_hz(settings.rate);
    range_gauss(settings.range);
    oversampling_ratio(settings.oversampling);
    if (code(settings.mode) > 1)
        throw Error(fmt::format("QMC5883L mode code {} is not one of 0 (standby) or 1 (continuous); 2 and 3 are "
                                "reserved (there is no single-measurement mode)",
                                code(settings.mode)));
}

std::uint8_t Qmc5883l::control1(const Settings& settings) {
    validate(settings);
    return static_cast<std::uint8_t>((code(settings.oversampling) << kOversamplingShift) |
                                     (code(settings.range) << kRangeShift) | (code(settings.rate) << kRateShift) |
                                     (code(settings.mode) << kModeShift));
}

// --- decoding ------------------------------------------------------------------------------

Qmc5883l::StatusFlags Qmc5883l::decode_status(std::uint8_t status) {
    return {(status & bit(Status::DataReady)) != 0, (status & bit(Status::Overflow)) != 0,
            (status & bit(Status::DataSkipped)) != 0};
}

Qmc5883l::Reading Qmc5883l::decode(std::span<const std::uint8_t, 7> block, Range range) {
    Reading reading;
    reading.range = range;
    const StatusFlags status = decode_status(block[6]);
    reading.overflow = status.overflow;
    reading.data_skipped = status.data_skipped;
    bool on_a_rail = false;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        reading.raw[axis] = little_endian(block[2 * axis], block[2 * axis + 1]);
        reading.saturated[axis] = reading.raw[axis] == kSaturatedLow || reading.raw[axis] == kSaturatedHigh;
        on_a_rail = on_a_rail || reading.saturated[axis];
    }
    // OVL without a rail: the chip says an axis over-ranged but not which; trust none.
    if (status.overflow && !on_a_rail) reading.saturated = {true, true, true};
    const double scale = microtesla_per_lsb(range);
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const auto i = static_cast<Eigen::Index>(axis);
        reading.counts[i] = reading.saturated[axis] ? nan : reading.raw[axis];
        reading.field_ut[i] = reading.counts[i] * scale;
    }
    return reading;
}

Qmc5883l::Temperature Qmc5883l::decode_temperature(std::uint8_t lsb, std::uint8_t msb) {
    const std::int16_t raw = little_endian(lsb, msb);
    return {raw, raw / kTemperatureLsbPerCelsius};
}

// --- probing -------------------------------------------------------------------------------

bool Qmc5883l::looks_like_qmc5883l(const Identity& identity) {
    return identity.chip_id == kChipId && !holds_reserved_codes(identity.control1);
}

std::string Qmc5883l::describe_identity_mismatch(const std::string& device_description, const Identity& identity) {
    std::string text = fmt::format("no QMC5883L on {}: registers 0x09..0x0d read {}", device_description,
                                   identity_bytes(identity));
    if (identity.chip_id != kChipId)
        return text + fmt::format("; the chip ID (0x0d) is {:#04x}, expected 0xff; {}", identity.chip_id, kAddressHint);
    if (holds_reserved_codes(identity.control1))
        return text + fmt::format(
                          "; the chip ID is right but control 1 ({:#04x}) holds reserved MODE/RNG codes, which a "
                          "QMC5883L never does: the bus may read 0xff with nothing driving it, or another chip "
                          "answers at 0x0d",
                          identity.control1);
    return text + " (they match now; the chip may have answered unreliably)";
}

std::optional<Qmc5883l> Qmc5883l::probe(i2c::Device& device, Sleeper sleeper) {
    if (!looks_like_qmc5883l(read_identity(device))) return std::nullopt;
    return Qmc5883l(device, std::move(sleeper));
}

std::string Qmc5883l::probe_error(i2c::Device& device) {
    return describe_identity_mismatch(device.description(), read_identity(device));
}

Qmc5883l Qmc5883l::open(i2c::Device& device, Sleeper sleeper) {
    const Identity identity = read_identity(device);
    if (!looks_like_qmc5883l(identity)) throw Error(describe_identity_mismatch(device.description(), identity));
    return Qmc5883l(device, std::move(sleeper));
}

// --- reset and configuration ---------------------------------------------------------------

void Qmc5883l::write(Register r, std::uint8_t value) { device_->write_register(reg(r), value); }

std::uint8_t Qmc5883l::read_one(Register r) {
    std::array<std::uint8_t, 1> byte{};
    device_->read_registers(reg(r), byte);
    return byte[0];
}

void Qmc5883l::request_soft_reset() {
    write(Register::Control2, bit(Control2::SoftReset));  // p.13: 0x0A = 0x80
    configured_ = false;
    skipped_since_collect_ = false;
}

void Qmc5883l::verify_reset() {
    const Identity identity = read_identity(*device_);
    const bool standby = identity.control1 == 0x00;
    const bool reset_done = (identity.control2 & bit(Control2::SoftReset)) == 0;  // self-clearing (PX4)
    if (identity.chip_id == kChipId && standby && reset_done) return;
    throw Error(fmt::format(
        "the QMC5883L on {} did not come back from its soft reset: registers 0x09..0x0d read {} (expected control 1 "
        "0x00 = standby, SOFT_RST clear, chip ID 0xff)",
        device_->description(), identity_bytes(identity)));
}

void Qmc5883l::soft_reset() {
    request_soft_reset();
    sleeper_(kResetWait);
    verify_reset();
}

void Qmc5883l::configure(const Settings& settings) {
    const std::uint8_t control = control1(settings);  // validates before any write
    write(Register::SetResetPeriod, kRecommendedSetResetPeriod);
    write(Register::Control1, control);
    settings_ = settings;
    configured_ = true;
    drain();
}

// One block read 0x00..0x06, thrown away: it clears a DRDY left by a data set taken with the
// old settings, and releases a data lock stranded by someone's partial read (reading 0x05
// does, p.12), which would otherwise freeze the data registers for good.
void Qmc5883l::drain() {
    std::array<std::uint8_t, 7> block{};
    device_->read_registers(reg(Register::DataXLsb), block);
    skipped_since_collect_ = false;
}

// --- reading -------------------------------------------------------------------------------

Qmc5883l::StatusFlags Qmc5883l::read_status() {
    const StatusFlags flags = decode_status(read_one(Register::Status));
    skipped_since_collect_ = skipped_since_collect_ || flags.data_skipped;
    return flags;
}

bool Qmc5883l::data_ready() { return read_status().data_ready; }

Qmc5883l::Reading Qmc5883l::collect() {
    if (!configured_)
        throw Error(fmt::format("the QMC5883L driver on {} was asked for data before configure()",
                                device_->description()));
    std::array<std::uint8_t, 7> block{};
    device_->read_registers(reg(Register::DataXLsb), block);
    Reading reading = decode(block, settings_.range);
    reading.data_skipped = reading.data_skipped || skipped_since_collect_;
    skipped_since_collect_ = false;
    return reading;
}

// Words for a read that timed out: what control 1 holds now says whether the chip reset.
std::string Qmc5883l::standby_hint() {
    try {
        const std::uint8_t control = read_one(Register::Control1);
        if (control == control1(settings_)) return fmt::format("control 1 still reads {:#04x} as configured", control);
        if (control == 0x00)
            return "control 1 reads 0x00 (standby, the power-on default): the chip has probably been reset by a "
                   "power glitch; configure it again";
        return fmt::format("control 1 reads {:#04x}, configured {:#04x}", control, control1(settings_));
    } catch (const i2c::BusError& error) {
        return std::string("control 1 could not be read either: ") + error.what();
    }
}

Qmc5883l::Reading Qmc5883l::read() {
    if (!configured_)
        throw Error(fmt::format("the QMC5883L driver on {} was asked for a reading before configure()",
                                device_->description()));
    if (settings_.mode == Mode::Standby)
        throw Error(fmt::format("the QMC5883L on {} is configured in standby; choose continuous mode to measure",
                                device_->description()));
    const microseconds period = period_of(settings_.rate);
    const microseconds poll = std::clamp(period / 4, microseconds(1ms), microseconds(10ms));
    const microseconds timeout = 2 * period + kSlack;
    for (microseconds waited{0}; !data_ready(); waited += poll) {
        if (waited >= timeout)
            throw Error(fmt::format("the QMC5883L on {} had no new data after {} ms at {} Hz (DRDY never set); {}",
                                    device_->description(), waited.count() / 1000, rate_hz(settings_.rate),
                                    standby_hint()));
        sleeper_(poll);
    }
    return collect();
}

void Qmc5883l::enable_pointer_roll_over() { write(Register::Control2, bit(Control2::PointerRollOver)); }

Qmc5883l::Identity Qmc5883l::read_configuration() { return read_identity(*device_); }

std::optional<Qmc5883l::Reading> Qmc5883l::collect_if_ready() {
    if (!configured_)
        throw Error(fmt::format("the QMC5883L driver on {} was asked for data before configure()",
                                device_->description()));
    std::array<std::uint8_t, 7> wrapped{};  // status, X LSB ... Z MSB
    device_->read_registers(reg(Register::Status), wrapped);
    std::array<std::uint8_t, 7> block{wrapped[1], wrapped[2], wrapped[3], wrapped[4], wrapped[5], wrapped[6],
                                      wrapped[0]};
    const StatusFlags status = decode_status(wrapped[0]);
    skipped_since_collect_ = skipped_since_collect_ || status.data_skipped;
    if (!status.data_ready) return std::nullopt;
    Reading reading = decode(block, settings_.range);
    reading.data_skipped = reading.data_skipped || skipped_since_collect_;
    skipped_since_collect_ = false;
    return reading;
}

Qmc5883l::Temperature Qmc5883l::read_temperature() {
    std::array<std::uint8_t, 2> bytes{};
    device_->read_registers(reg(Register::TemperatureLsb), bytes);
    return decode_temperature(bytes[0], bytes[1]);
}

}  // namespace magcald::chip
