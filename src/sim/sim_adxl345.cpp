#include "magcald/sim/sim_adxl345.hpp"

#include <algorithm>
#include <cmath>

namespace magcald::sim {
namespace {

using std::chrono::nanoseconds;

// Register map (data sheet Table 19).
enum class Reg : std::uint8_t {
    DevId = 0x00, ThreshTap = 0x1D, OfsX = 0x1E, ActTapStatus = 0x2B, BwRate = 0x2C, PowerCtl = 0x2D,
    IntSource = 0x30, DataFormat = 0x31, DataX0 = 0x32, DataZ1 = 0x37, FifoStatus = 0x39,
};
constexpr std::uint8_t at(Reg reg) { return static_cast<std::uint8_t>(reg); }

constexpr std::uint8_t kMeasure = 0x08;
constexpr std::uint8_t kDataReady = 0x80, kWatermark = 0x02;
constexpr std::uint8_t kSelfTest = 0x80, kFullResolution = 0x08, kJustify = 0x04, kRangeMask = 0x03;
constexpr std::uint8_t kBwRateReset = 0x0A;

bool stored(std::uint8_t reg) { return reg >= at(Reg::ThreshTap) && reg <= at(Reg::FifoStatus); }

bool read_only(std::uint8_t reg) {
    return reg == at(Reg::ActTapStatus) || reg == at(Reg::IntSource) ||
           (reg >= at(Reg::DataX0) && reg <= at(Reg::DataZ1)) || reg == at(Reg::FifoStatus);
}

}  // namespace

double SimAdxl345::rate_hz(int rate_code) { return 3200.0 / std::pow(2.0, 15 - (rate_code & 0x0F)); }

double SimAdxl345::lsb_per_g(std::uint8_t data_format) {
    if (data_format & kFullResolution) return 256.0;
    return 256.0 / static_cast<double>(1 << (data_format & kRangeMask));
}

int SimAdxl345::bits(std::uint8_t data_format) {
    return (data_format & kFullResolution) ? 10 + (data_format & kRangeMask) : 10;
}

SimAdxl345::SimAdxl345(AccelSensorModel model, Clock clock, std::string description,
                       std::optional<std::chrono::nanoseconds> epoch)
    : SimAccelerometer(std::move(model), std::move(clock), std::move(description), epoch) {
    power_on_reset();
}

// --- power and schedule --------------------------------------------------------------------

void SimAdxl345::power_on_reset() {
    registers_.fill(0);
    registers_[at(Reg::BwRate)] = kBwRateReset;
    data_ = {};
    data_ready_ = false;
    schedule_origin_.reset();
    last_sample_.reset();
    pointer_ = 0;
}

bool SimAdxl345::measuring() const { return (registers_[at(Reg::PowerCtl)] & kMeasure) != 0; }

nanoseconds SimAdxl345::sample_period() const {
    return nanoseconds(std::llround(1e9 / rate_hz(registers_[at(Reg::BwRate)])));
}

void SimAdxl345::restart_sampling() {
    if (measuring())
        schedule_origin_ = now();
    else
        schedule_origin_.reset();
    last_sample_.reset();
}

void SimAdxl345::advance() {
    if (!schedule_origin_) return;
    const nanoseconds t = now(), p = sample_period();
    const long periods = static_cast<long>((t - *schedule_origin_) / p);
    if (periods < 1) return;
    const nanoseconds latest = *schedule_origin_ + periods * p;
    if (last_sample_ && *last_sample_ >= latest) return;
    samples_ += last_sample_ ? static_cast<long>((latest - *last_sample_) / p) - 1 : periods - 1;
    land(latest);
}

void SimAdxl345::land(nanoseconds at_time) {
    const std::uint8_t format = registers_[at(Reg::DataFormat)];
    Eigen::Vector3d self_test = Eigen::Vector3d::Zero();
    if (format & kSelfTest) self_test = Eigen::Vector3d(kSelfTestG[0], kSelfTestG[1], kSelfTestG[2]);
    const double bandwidth = rate_hz(registers_[at(Reg::BwRate)]) / 2.0;
    Eigen::Vector3d g = sample_g(seconds_of(at_time), self_test, bandwidth);
    for (int i = 0; i < 3; ++i)
        g[i] += static_cast<std::int8_t>(registers_[at(Reg::OfsX) + static_cast<std::size_t>(i)]) * kOffsetGPerLsb;
    const int width = bits(format);
    const double rail = static_cast<double>(1 << (width - 1));
    for (std::size_t i = 0; i < 3; ++i) {
        const double counts = std::clamp(std::round(g[static_cast<int>(i)] * lsb_per_g(format)), -rail, rail - 1);
        const int value = static_cast<int>(counts);
        // Left-justified: the value's top bit in bit 15 (a multiplication: shifting a negative
        // int is not portable).
        data_[i] = static_cast<std::int16_t>((format & kJustify) ? value * (1 << (16 - width)) : value);
    }
    data_ready_ = true;
    last_sample_ = at_time;
}

// --- registers -----------------------------------------------------------------------------

std::uint8_t SimAdxl345::peek(std::uint8_t reg) const {
    if (reg == at(Reg::DevId)) return kDevId;
    if (reg >= at(Reg::DataX0) && reg <= at(Reg::DataZ1)) {
        const auto value = static_cast<std::uint16_t>(data_[(reg - at(Reg::DataX0)) / 2]);
        return static_cast<std::uint8_t>((reg - at(Reg::DataX0)) % 2 == 0 ? value & 0xFF : value >> 8);
    }
    if (reg == at(Reg::IntSource)) return static_cast<std::uint8_t>((data_ready_ ? kDataReady : 0) | kWatermark);
    if (!stored(reg)) return 0;
    return registers_[reg];
}

std::uint8_t SimAdxl345::read_at(std::uint8_t reg) {
    const std::uint8_t value = peek(reg);
    if (reg >= at(Reg::DataX0) && reg <= at(Reg::DataZ1)) data_ready_ = false;
    return value;
}

void SimAdxl345::write_at(std::uint8_t reg, std::uint8_t value) {
    if (!stored(reg) || read_only(reg)) return;
    const bool starts_or_stops = reg == at(Reg::PowerCtl) && measuring() != ((value & kMeasure) != 0);
    registers_[reg] = value;
    if (reg == at(Reg::BwRate) || starts_or_stops) restart_sampling();
}

}  // namespace magcald::sim
