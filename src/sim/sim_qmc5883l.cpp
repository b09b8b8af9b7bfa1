#include "magcald/sim/sim_qmc5883l.hpp"

#include "magcald/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace magcald::sim {
namespace {

using std::chrono::nanoseconds;

// Registers (p.16 Table 13), status bits (p.17), control 2 bits (p.18 Table 19).
constexpr std::uint8_t kDataFirst = 0x00, kDataZMsb = 0x05, kStatus = 0x06, kTemperatureLsb = 0x07,
                       kTemperatureMsb = 0x08, kControl1 = 0x09, kControl2 = 0x0A, kSetResetPeriod = 0x0B,
                       kReserved = 0x0C, kChipIdRegister = 0x0D;
constexpr std::uint8_t kDataReady = 0x01, kOverflow = 0x02, kSkipped = 0x04;
constexpr std::uint8_t kSoftReset = 0x80, kRollOver = 0x40, kInterruptDisable = 0x01;

constexpr std::array<double, 4> kRatesHz{10, 50, 100, 200};
constexpr std::array<double, 2> kLsbPerGauss{12000, 3000};
constexpr std::array<double, 4> kOversampling{512, 256, 128, 64};
constexpr double kMin = -32768, kMax = 32767;
constexpr double kTemperatureLsbPerCelsius = 100;

std::string hex(unsigned value) {
    char text[16];  // "0xffffffff" at most: it cannot fail or truncate
    (void)std::snprintf(text, sizeof text, "0x%02x", value);
    return text;
}

std::int16_t saturate(double value) { return static_cast<std::int16_t>(std::clamp(std::round(value), kMin, kMax)); }

std::uint8_t low_byte(std::int16_t value) {
    return static_cast<std::uint8_t>(static_cast<std::uint16_t>(value) & 0xff);
}
std::uint8_t high_byte(std::int16_t value) { return static_cast<std::uint8_t>(static_cast<std::uint16_t>(value) >> 8); }

}  // namespace

double SimQmc5883l::noise_gauss(int oversampling_code) {
    const double ratio = kOversampling.at(static_cast<std::size_t>(oversampling_code & 3));
    return kNoiseGaussAtOsr512 * std::sqrt(512.0 / ratio);
}

double SimQmc5883l::lsb_per_gauss(int range_code) { return kLsbPerGauss[static_cast<std::size_t>(range_code & 1)]; }

double SimQmc5883l::rate_hz(int rate_code) { return kRatesHz[static_cast<std::size_t>(rate_code & 3)]; }

SimQmc5883l::SimQmc5883l(SensorModel model, Clock clock, std::string description)
    : model_(std::move(model)), clock_(clock ? std::move(clock) : SimHmc5883l::steady_clock()), epoch_(clock_()),
      description_(std::move(description)) {}

// --- motion and truth ----------------------------------------------------------------------

void SimQmc5883l::set_orientation(const Eigen::Quaterniond& body_to_world) {
    advance();  // data sets due so far saw the old pose
    motion_ = nullptr;
    orientation_ = body_to_world.normalized();
}

void SimQmc5883l::set_motion(Motion motion) {
    advance();
    motion_ = std::move(motion);
}

double SimQmc5883l::seconds() const { return std::chrono::duration<double>(now()).count(); }

Eigen::Quaterniond SimQmc5883l::orientation_at(double seconds) const {
    return motion_ ? motion_(seconds).normalized() : orientation_;
}

void SimQmc5883l::set_field_disturbance(FieldDisturbance disturbance) {
    advance();  // measurements due so far saw the old field
    disturbance_ = std::move(disturbance);
}

Eigen::Vector3d SimQmc5883l::disturbance_at(double seconds) const {
    return disturbance_ ? disturbance_(seconds) : Eigen::Vector3d::Zero();
}

SimQmc5883l::Truth SimQmc5883l::truth() const {
    Truth truth;
    truth.seconds = seconds();
    truth.orientation = orientation_at(truth.seconds);
    truth.body_field_ut =
        truth.orientation.conjugate() * (model_.field().vector_ut() + disturbance_at(truth.seconds));
    truth.heading_deg = heading_of(truth.orientation);
    return truth;
}

void SimQmc5883l::set_temperature_c(double celsius) {
    advance();
    temperature_c_ = celsius;
}

void SimQmc5883l::set_temperature_offset_counts(int counts) {
    advance();
    temperature_offset_counts_ = counts;
}

// --- faults and power ----------------------------------------------------------------------

void SimQmc5883l::fail_next(int transactions, int error_number) { faults_.fail_next(transactions, error_number); }

void SimQmc5883l::set_forced_overflow(bool on) {
    advance();
    forced_overflow_ = on;
}

void SimQmc5883l::select_chip(ChipModel chip) {
    if (chip != ChipModel::Qmc5883l)
        throw ParseError("a lone simulated QMC5883L cannot become another chip: use the board (sim, sim:qmc5883l)");
}

void SimQmc5883l::set_id(const std::array<std::uint8_t, 3>&) {
    throw ParseError("the QMC5883L has no HMC5883L identification registers to set");
}

void SimQmc5883l::unplug(int error_number) { faults_.unplug(error_number); }

void SimQmc5883l::replug() {
    faults_.replug();
    power_on_reset();
}

// Power-on and SOFT_RST alike: every register to its default, standby (p.18 Table 19).
void SimQmc5883l::power_on_reset() {
    control1_ = control2_ = set_reset_period_ = 0;
    data_ = {};
    temperature_raw_ = 0;
    ready_ = overflow_ = skipped_ = lock_ = false;
    pointer_ = 0;
    next_measurement_.reset();
    ready_for_bus_at_ = now() + kPowerOnTime;
}

void SimQmc5883l::begin_transaction(const std::string& what) {
    if (before_transaction_) before_transaction_();
    faults_.check(description_, [&] { return what; });
    if (now() < ready_for_bus_at_)
        fail_transaction(description_, what, EREMOTEIO,
                         "still powering up: the power-on reset takes up to 350 us, datasheet p.9");
    advance();
}

// --- measuring -----------------------------------------------------------------------------

nanoseconds SimQmc5883l::period() const {
    return nanoseconds(static_cast<long long>(std::llround(1e9 / rate_hz((control1_ >> 2) & 3))));
}

void SimQmc5883l::restart_measuring() {
    if (continuous())
        next_measurement_ = now() + period();
    else
        next_measurement_.reset();
}

// Lands the data sets due by now. Only the last can be seen; every earlier one was lost
// unread, which is what DOR reports.
void SimQmc5883l::advance() {
    const nanoseconds t = now();
    if (data_held_) return;  // DRDY stays low; on release the sets due meanwhile count as skipped
    if (!next_measurement_ || *next_measurement_ > t) return;
    const nanoseconds p = period();
    const long due = static_cast<long>((t - *next_measurement_) / p) + 1;
    const nanoseconds last = *next_measurement_ + (due - 1) * p;
    if (due > 1) skipped_ = true;
    measurements_ += due - 1;
    land(last);
    next_measurement_ = last + p;
}

Eigen::Vector3d SimQmc5883l::sample_counts() {
    model_.set_gain(lsb_per_gauss(range_code()));
    const SensorErrors own = model_.errors();
    SensorErrors with_chip_noise = own;
    with_chip_noise.noise_counts = noise_gauss(control1_ >> 6) * model_.gain() * noise_scale_;
    model_.set_errors(with_chip_noise);
    Eigen::Vector3d counts = model_.sample_counts();
    model_.set_errors(own);
    return counts;
}

void SimQmc5883l::land(nanoseconds at) {
    ++measurements_;
    if (lock_) {  // the data registers are frozen: this set is lost (p.12)
        skipped_ = true;
        return;
    }
    if (ready_) skipped_ = true;  // the previous set was never read
    const double seconds = std::chrono::duration<double>(at).count();
    model_.set_orientation(orientation_at(seconds));
    model_.set_field_disturbance_ut(disturbance_at(seconds));
    Eigen::Vector3d counts = sample_counts();
    if (forced_overflow_)
        for (int i = 0; i < 3; ++i) counts[i] = model_.ideal_counts()[i] < 0 ? 2 * kMin : 2 * kMax;
    overflow_ = false;
    for (int i = 0; i < 3; ++i) {
        overflow_ = overflow_ || counts[i] < kMin || counts[i] > kMax;
        data_[static_cast<std::size_t>(i)] = saturate(counts[i]);
    }
    temperature_raw_ = saturate(kTemperatureLsbPerCelsius * temperature_c_ + temperature_offset_counts_);
    ready_ = true;
}

// --- registers -----------------------------------------------------------------------------

std::uint8_t SimQmc5883l::peek(std::uint8_t reg) const {
    if (reg <= kDataZMsb) {
        const std::int16_t value = data_[reg / 2];
        return reg % 2 == 0 ? low_byte(value) : high_byte(value);
    }
    switch (reg) {
    case kStatus:
        return static_cast<std::uint8_t>((skipped_ ? kSkipped : 0) | (overflow_ ? kOverflow : 0) |
                                         (ready_ ? kDataReady : 0));
    case kTemperatureLsb: return low_byte(temperature_raw_);
    case kTemperatureMsb: return high_byte(temperature_raw_);
    case kControl1: return control1_;
    case kControl2: return control2_;
    case kSetResetPeriod: return set_reset_period_;
    case kReserved: return kReserved0C;
    case kChipIdRegister: return kChipId;
    default: return 0;  // undocumented addresses
    }
}

std::uint8_t SimQmc5883l::read_at_pointer() {
    const std::uint8_t reg = pointer_;
    const std::uint8_t value = peek(reg);
    if (reg <= kDataZMsb) {
        ready_ = false;             // any data register clears DRDY (p.17)
        lock_ = reg != kDataZMsb;   // locked until Z MSB is read (p.12)
    } else if (reg == kStatus) {
        skipped_ = false;           // "accessing 06H" clears DOR (p.12)
    }
    const bool roll_over = (control2_ & kRollOver) && reg == kStatus;
    pointer_ = roll_over ? kDataFirst : static_cast<std::uint8_t>(reg + 1);
    return value;
}

void SimQmc5883l::write_at(std::uint8_t reg, std::uint8_t value) {
    pointer_ = static_cast<std::uint8_t>(reg + 1);
    if (reg == kControl1) {
        control1_ = value;
        restart_measuring();
    } else if (reg == kControl2) {
        if (value & kSoftReset) {
            power_on_reset();
            return;
        }
        control2_ = value & (kRollOver | kInterruptDisable);  // bits 5:1 are read-only blanks
    } else if (reg == kSetResetPeriod) {
        set_reset_period_ = value;
    }
    // Writes to read-only, reserved or undocumented addresses are ignored.
}

void SimQmc5883l::write_register(std::uint8_t reg, std::uint8_t value) {
    begin_transaction("writing " + hex(value) + " to register " + hex(reg));
    write_at(reg, value);
}

void SimQmc5883l::read_registers(std::uint8_t first, std::span<std::uint8_t> out) {
    begin_transaction("reading " + std::to_string(out.size()) + " registers from " + hex(first));
    pointer_ = first;
    for (auto& byte : out) byte = read_at_pointer();
}

void SimQmc5883l::set_pointer(std::uint8_t reg) {
    begin_transaction("pointing at register " + hex(reg));
    pointer_ = reg;
}

std::uint8_t SimQmc5883l::read_byte() {
    begin_transaction("reading one byte");
    return read_at_pointer();
}

}  // namespace magcald::sim
