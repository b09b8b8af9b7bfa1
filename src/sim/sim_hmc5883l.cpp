#include "magcald/sim/sim_hmc5883l.hpp"

#include "magcald/core/heading.hpp"

#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>

namespace magcald::sim {
namespace {

using namespace std::chrono_literals;
using std::chrono::nanoseconds;

constexpr std::array<double, 8> kGains{1370, 1090, 820, 660, 440, 390, 330, 230};
constexpr std::array<double, 8> kRates{0.75, 1.5, 3, 7.5, 15, 30, 75, 15};  // DO=7 is reserved: 15 Hz here
constexpr nanoseconds kSingleMeasurement = 6ms;
// Self-test strap field (datasheet p.2), gauss, X Y Z.
const Eigen::Vector3d kBiasGauss(1.16, 1.16, 1.08);
constexpr double kMinCount = -2048, kMaxCount = 2047;
constexpr std::int16_t kOverflow = -4096;

enum : std::uint8_t { kConfigA = 0x00, kConfigB = 0x01, kMode = 0x02, kDataFirst = 0x03, kDataLast = 0x08,
                      kStatus = 0x09, kIdA = 0x0A, kIdC = 0x0C };
constexpr std::uint8_t kAllSixRead = 0x3F;
constexpr std::uint8_t kModeIdleAfterSingle = 0x03;

std::string hex(unsigned value) {
    char text[16];  // "0xffffffff" at most: it cannot fail or truncate
    (void)std::snprintf(text, sizeof text, "0x%02x", value);
    return text;
}

bool in_range(double counts) { return counts >= kMinCount && counts <= kMaxCount; }

std::int16_t to_register(double counts) {
    return in_range(counts) ? static_cast<std::int16_t>(counts) : kOverflow;
}

}  // namespace

double sim_gain_lsb_per_gauss(int gain_code) { return kGains.at(static_cast<std::size_t>(gain_code & 7)); }
double sim_rate_hz(int rate_code) { return kRates.at(static_cast<std::size_t>(rate_code & 7)); }

double heading_of(const Eigen::Quaterniond& body_to_world) {
    const Eigen::Vector3d forward = body_to_world * Eigen::Vector3d::UnitX();
    // World x north, y west: clockwise from north is toward -y.
    return wrap_degrees(std::atan2(-forward.y(), forward.x()) * 180.0 / std::numbers::pi);
}

SimHmc5883l::Clock SimHmc5883l::steady_clock() {
    return [] { return std::chrono::steady_clock::now().time_since_epoch(); };
}

SimHmc5883l::SimHmc5883l(SensorModel model, Clock clock, std::string description)
    : model_(std::move(model)), clock_(clock ? std::move(clock) : steady_clock()), epoch_(clock_()),
      description_(std::move(description)),
      // Power-on: the default single-measurement mode takes one measurement, then idles.
      next_measurement_(kSingleMeasurement) {}

// --- motion and truth ----------------------------------------------------------------------

void SimHmc5883l::set_orientation(const Eigen::Quaterniond& body_to_world) {
    advance();  // measurements due so far saw the old pose
    motion_ = nullptr;
    orientation_ = body_to_world.normalized();
}

void SimHmc5883l::set_motion(Motion motion) {
    advance();
    motion_ = std::move(motion);
}

double SimHmc5883l::seconds() const { return std::chrono::duration<double>(now()).count(); }

Eigen::Quaterniond SimHmc5883l::orientation_at(double seconds) const {
    return motion_ ? motion_(seconds).normalized() : orientation_;
}

void SimHmc5883l::set_field_disturbance(FieldDisturbance disturbance) {
    advance();  // measurements due so far saw the old field
    disturbance_ = std::move(disturbance);
}

Eigen::Vector3d SimHmc5883l::disturbance_at(double seconds) const {
    return disturbance_ ? disturbance_(seconds) : Eigen::Vector3d::Zero();
}

SimHmc5883l::Truth SimHmc5883l::truth() const {
    Truth truth;
    truth.seconds = seconds();
    truth.orientation = orientation_at(truth.seconds);
    truth.body_field_ut =
        truth.orientation.conjugate() * (model_.field().vector_ut() + disturbance_at(truth.seconds));
    truth.heading_deg = heading_of(truth.orientation);
    return truth;
}

// --- faults --------------------------------------------------------------------------------

void SimHmc5883l::fail_next(int transactions, int error_number) { faults_.fail_next(transactions, error_number); }

void SimHmc5883l::unplug(int error_number) { faults_.unplug(error_number); }

void SimHmc5883l::replug() {
    faults_.replug();
    // A power cycle: registers back to their defaults.
    config_a_ = 0x10;
    config_b_ = 0x20;
    mode_ = 0x01;
    data_ = {};
    ready_ = lock_ = false;
    data_bytes_read_ = 0;
    measuring_gain_code_ = 1;
    next_measurement_ = now() + kSingleMeasurement;
}

void SimHmc5883l::begin_transaction(const std::function<std::string()>& what) {
    if (before_transaction_) before_transaction_();
    faults_.check(description_, what);
    advance();
}

// --- measuring -----------------------------------------------------------------------------

nanoseconds SimHmc5883l::period() const {
    return nanoseconds(static_cast<long long>(std::llround(1e9 / sim_rate_hz((config_a_ >> 2) & 7))));
}

void SimHmc5883l::restart_measuring() {
    ready_ = false;
    const int mode = mode_ & 3;
    if (mode == 0)
        next_measurement_ = now() + 2 * period();
    else if (mode == 1)
        next_measurement_ = now() + kSingleMeasurement;
    else
        next_measurement_.reset();
}

// Makes the measurements that are due by now. Only the last one can be seen, but every one
// counts for the gain-change rule.
void SimHmc5883l::advance() {
    const nanoseconds t = now();
    if (data_held_) return;  // no data set lands; the ones due meanwhile are made up on release
    if (!next_measurement_ || *next_measurement_ > t) return;
    const int crb_gain = config_b_ >> 5;
    if ((mode_ & 3) == 1) {  // single: one measurement, then idle
        measure(*next_measurement_, measuring_gain_code_);
        measuring_gain_code_ = crb_gain;
        next_measurement_.reset();
        mode_ = kModeIdleAfterSingle;
        return;
    }
    const nanoseconds p = period();
    const long due = static_cast<long>((t - *next_measurement_) / p) + 1;
    const nanoseconds last = *next_measurement_ + (due - 1) * p;
    measure(last, due == 1 ? measuring_gain_code_ : crb_gain);
    measurements_ += due - 1;
    measuring_gain_code_ = crb_gain;
    next_measurement_ = last + p;
}

void SimHmc5883l::measure(nanoseconds at, int gain_code) {
    ++measurements_;
    if (lock_) return;  // LOCK freezes the data registers: this data set is lost
    const double seconds = std::chrono::duration<double>(at).count();
    model_.set_orientation(orientation_at(seconds));
    model_.set_field_disturbance_ut(disturbance_at(seconds));
    model_.set_gain(sim_gain_lsb_per_gauss(gain_code));
    const Eigen::Vector3d noisy = model_.sample_counts();  // X Y Z
    const int bias = config_a_ & 3;
    Eigen::Vector3d out = noisy;
    std::array<bool, 3> overflow{};
    for (int i = 0; i < 3; ++i) overflow[i] = forced_overflow_ || !in_range(noisy[i]);
    if (bias == 1 || bias == 2) {
        // The chip subtracts the plain acquisition from the biased one: the register holds the
        // strap field (as this sensor's element sees it) plus noise; the biased acquisition
        // itself can over-range.
        const double sign = bias == 1 ? 1.0 : -1.0;
        const Eigen::Vector3d strap =
            sign * model_.errors().distortion.diagonal().cwiseProduct(kBiasGauss) * model_.gain();
        const Eigen::Vector3d noise = noisy - model_.ideal_counts();
        for (int i = 0; i < 3; ++i) {
            out[i] = std::round(strap[i] + noise[i]);
            overflow[i] = overflow[i] || !in_range(noisy[i] + strap[i]);
        }
    }
    const auto reg = [&](int i) { return overflow[i] ? kOverflow : to_register(out[i]); };
    data_ = {reg(0), reg(2), reg(1)};  // chip order X, Z, Y
    ready_ = true;
    data_bytes_read_ = 0;
}

// --- registers -----------------------------------------------------------------------------

std::uint8_t SimHmc5883l::peek(std::uint8_t reg) const {
    if (reg == kConfigA) return config_a_;
    if (reg == kConfigB) return config_b_;
    if (reg == kMode) return mode_;
    if (reg >= kDataFirst && reg <= kDataLast) {
        const int offset = reg - kDataFirst;
        const auto value = static_cast<std::uint16_t>(data_[static_cast<std::size_t>(offset / 2)]);
        return static_cast<std::uint8_t>(offset % 2 == 0 ? value >> 8 : value & 0xff);
    }
    if (reg == kStatus) return static_cast<std::uint8_t>((lock_ ? 0x02 : 0) | (ready_ ? 0x01 : 0));
    if (reg >= kIdA && reg <= kIdC) return id_[static_cast<std::size_t>(reg - kIdA)];
    return 0;  // invalid addresses read 0
}

std::uint8_t SimHmc5883l::read_at_pointer() {
    const std::uint8_t reg = pointer_;
    const std::uint8_t value = peek(reg);
    if (reg == kMode) lock_ = true;
    if (reg >= kDataFirst && reg <= kDataLast) {
        data_bytes_read_ |= static_cast<std::uint8_t>(1u << (reg - kDataFirst));
        if (data_bytes_read_ == kAllSixRead) {
            lock_ = false;
            ready_ = false;
            data_bytes_read_ = 0;
        } else {
            lock_ = true;
        }
    }
    pointer_ = reg == kDataLast ? kDataFirst : (reg >= kIdC ? 0 : static_cast<std::uint8_t>(reg + 1));
    return value;
}

void SimHmc5883l::write_at(std::uint8_t reg, std::uint8_t value) {
    if (reg == kConfigA) {
        config_a_ = value & 0x7F;  // bit 7 reserved
        lock_ = false;
        data_bytes_read_ = 0;
        restart_measuring();
    } else if (reg == kConfigB) {
        config_b_ = value & 0xE0;  // bits 4:0 must be 0
        restart_measuring();
    } else if (reg == kMode) {
        mode_ = value & 0x03;  // HS bit and the zeros ignored
        lock_ = false;
        data_bytes_read_ = 0;
        restart_measuring();
    }
    // Writes to read-only or invalid addresses are ignored.
    pointer_ = reg >= kIdC ? 0 : static_cast<std::uint8_t>(reg + 1);
}

void SimHmc5883l::write_register(std::uint8_t reg, std::uint8_t value) {
    begin_transaction([&] { return "writing " + hex(value) + " to register " + hex(reg); });
    write_at(reg, value);
}

void SimHmc5883l::read_registers(std::uint8_t first, std::span<std::uint8_t> out) {
    begin_transaction([&] { return "reading " + std::to_string(out.size()) + " registers from " + hex(first); });
    pointer_ = first;
    for (auto& byte : out) byte = read_at_pointer();
}

void SimHmc5883l::set_pointer(std::uint8_t reg) {
    begin_transaction([&] { return "pointing at register " + hex(reg); });
    pointer_ = reg;
}

std::uint8_t SimHmc5883l::read_byte() {
    begin_transaction([] { return std::string("reading one byte"); });
    return read_at_pointer();
}

}  // namespace magcald::sim
