#include "magcald/sim/sim_mpu6050.hpp"

#include "magcald/core/error.hpp"

#include <algorithm>
#include <cmath>

namespace magcald::sim {
namespace {

using std::chrono::nanoseconds;

// Register map (S7).
enum class Reg : std::uint8_t {
    SelfTestX = 0x0D, SelfTestA = 0x10, SmplrtDiv = 0x19, Config = 0x1A, GyroConfig = 0x1B, AccelConfig = 0x1C,
    FifoEn = 0x23, I2cMstStatus = 0x36, IntPinCfg = 0x37, IntStatus = 0x3A, AccelXoutH = 0x3B, GyroZoutL = 0x48,
    ExtSensDataLast = 0x60, UserCtrl = 0x6A, PwrMgmt1 = 0x6B, FifoCountH = 0x72, FifoCountL = 0x73, FifoRw = 0x74,
    WhoAmI = 0x75,
};
constexpr std::uint8_t at(Reg reg) { return static_cast<std::uint8_t>(reg); }

constexpr std::uint8_t kDeviceReset = 0x80, kSleep = 0x40, kTempDisable = 0x08;
constexpr std::uint8_t kI2cMasterEnable = 0x20, kUserCtrlResetBits = 0x07;
constexpr std::uint8_t kUserCtrlFifoEnable = 0x40, kUserCtrlFifoReset = 0x04;
constexpr std::uint8_t kBypassEnable = 0x02, kIntReadClear = 0x10;
constexpr std::uint8_t kDataReady = 0x01, kFifoOverflowInt = 0x10;
// FIFO_EN 0x23: what each sample appends (fusion.md section 1).
constexpr std::uint8_t kFifoTemp = 0x80, kFifoAccel = 0x08;
constexpr std::array<std::uint8_t, 3> kFifoGyroBits{0x40, 0x20, 0x10};  // XG YG ZG
constexpr std::array<std::uint8_t, 3> kAccelSelfTestBits{0x80, 0x40, 0x20};

constexpr std::array<double, 4> kLsbPerG{16384, 8192, 4096, 2048};
constexpr std::array<double, 4> kLsbPerDps{131, 65.5, 32.8, 16.4};
constexpr std::array<double, 8> kBandwidthHz{260, 184, 94, 44, 21, 10, 5, 260};  // 7 reserved
constexpr std::array<double, 8> kGyroBandwidthHz{256, 188, 98, 42, 20, 10, 5, 256};  // 7 reserved
// TEMP_OUT's scale and zero: S7 section 4.18 (MPU6050), fusion.md section 1 (MPU6500 / MPU9250).
constexpr double kMpu6050TempLsbPerC = 340.0, kMpu6050TempZeroC = 36.53;
constexpr double kMpu6500TempLsbPerC = 333.87, kMpu6500TempZeroC = 21.0;
constexpr double kSelfTestLsbPerG = 4096;  // FT is given at the 8 g range

std::int16_t saturate(double value) {
    return static_cast<std::int16_t>(std::clamp(std::round(value), -32768.0, 32767.0));
}

bool read_only(std::uint8_t reg) {
    return (reg >= at(Reg::SelfTestX) && reg <= at(Reg::SelfTestA)) || reg == at(Reg::I2cMstStatus) ||
           (reg >= at(Reg::IntStatus) && reg <= at(Reg::ExtSensDataLast)) || reg == at(Reg::FifoCountH) ||
           reg == at(Reg::FifoCountL) || reg >= at(Reg::WhoAmI);
}

}  // namespace

std::uint8_t SimMpu6050::who_am_i(AccelModel variant) {
    switch (variant) {
    case AccelModel::Mpu6500: return kWhoAmIMpu6500;
    case AccelModel::Mpu9250: return kWhoAmIMpu9250;
    default: return kWhoAmIMpu6050;
    }
}

double SimMpu6050::lsb_per_g(int afs_sel) { return kLsbPerG[static_cast<std::size_t>(afs_sel & 3)]; }
double SimMpu6050::lsb_per_dps(int fs_sel) { return kLsbPerDps[static_cast<std::size_t>(fs_sel & 3)]; }
double SimMpu6050::bandwidth_hz(int dlpf_cfg) { return kBandwidthHz[static_cast<std::size_t>(dlpf_cfg & 7)]; }
double SimMpu6050::gyro_bandwidth_hz(int dlpf_cfg) {
    return kGyroBandwidthHz[static_cast<std::size_t>(dlpf_cfg & 7)];
}

std::int16_t SimMpu6050::temperature_raw(AccelModel variant, double celsius) {
    if (variant == AccelModel::Mpu6050) return saturate((celsius - kMpu6050TempZeroC) * kMpu6050TempLsbPerC);
    return saturate((celsius - kMpu6500TempZeroC) * kMpu6500TempLsbPerC);
}

double SimMpu6050::temperature_of_raw(AccelModel variant, std::int16_t raw) {
    if (variant == AccelModel::Mpu6050) return raw / kMpu6050TempLsbPerC + kMpu6050TempZeroC;
    return raw / kMpu6500TempLsbPerC + kMpu6500TempZeroC;
}

double SimMpu6050::warm_up_temperature_c(double seconds) {
    return kWarmUpEndC - (kWarmUpEndC - kWarmUpStartC) * std::exp(-std::max(seconds, 0.0) / kWarmUpSeconds);
}

double SimMpu6050::factory_trim_counts(int code) {
    if (code <= 0) return 0.0;
    return kSelfTestLsbPerG * 0.34 * std::pow(0.92 / 0.34, (code - 1) / 30.0);
}

SimMpu6050::SimMpu6050(AccelSensorModel model, Clock clock, std::string description, AccelModel variant,
                       std::optional<std::chrono::nanoseconds> epoch)
    : SimAccelerometer(std::move(model), std::move(clock), std::move(description), epoch), variant_(variant) {
    select_variant(variant);
}

void SimMpu6050::select_variant(AccelModel variant) {
    if (variant == AccelModel::Adxl345)
        throw ParseError("a simulated MPU6050 can become an MPU6500 or MPU9250, not an ADXL345 (another chip)");
    variant_ = variant;
    power_on_reset();
}

// --- power and schedule --------------------------------------------------------------------

void SimMpu6050::power_on_reset() {
    registers_.fill(0);
    registers_[at(Reg::PwrMgmt1)] = kSleep;
    registers_[at(Reg::WhoAmI)] = who_am_i(variant_);
    // The factory trim codes: XA_TEST[4:2] in 7:5 and XG_TEST in 4:0 of 0x0D..0x0F; XA_TEST[1:0]
    // YA_TEST[1:0] ZA_TEST[1:0] in 5:4 3:2 1:0 of 0x10.
    std::uint8_t low_bits = 0;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const int accel = kAccelTestCodes[axis], gyro = kGyroTestCodes[axis];
        registers_[at(Reg::SelfTestX) + axis] = static_cast<std::uint8_t>(((accel >> 2) << 5) | (gyro & 0x1F));
        low_bits = static_cast<std::uint8_t>(low_bits | ((accel & 3) << (4 - 2 * axis)));
    }
    registers_[at(Reg::SelfTestA)] = low_bits;
    data_ = {};
    data_ready_ = false;
    schedule_origin_.reset();
    last_sample_.reset();
    fifo_.clear();
    fifo_overflow_ = false;
    fifo_last_read_ = 0;
    fifo_count_latch_.reset();
    pointer_ = 0;
}

void SimMpu6050::set_temperature(Temperature temperature) {
    advance();  // samples due so far saw the old temperature
    temperature_ = std::move(temperature);
}

void SimMpu6050::set_temperature_c(double celsius) {
    set_temperature([celsius](double) { return celsius; });
}

double SimMpu6050::temperature_c_at(double seconds) const {
    return temperature_ ? temperature_(seconds) : warm_up_temperature_c(seconds);
}

bool SimMpu6050::asleep() const { return (registers_[at(Reg::PwrMgmt1)] & kSleep) != 0; }

bool SimMpu6050::bypass_open() const {
    return plugged() && !asleep() && (registers_[at(Reg::IntPinCfg)] & kBypassEnable) &&
           !(registers_[at(Reg::UserCtrl)] & kI2cMasterEnable);
}

nanoseconds SimMpu6050::sample_period() const {
    const int dlpf = registers_[at(Reg::Config)] & 7;
    const double gyro_rate_hz = dlpf == 0 || dlpf == 7 ? 8000.0 : 1000.0;
    const double rate_hz = gyro_rate_hz / (1.0 + registers_[at(Reg::SmplrtDiv)]);
    return nanoseconds(std::llround(1e9 / rate_hz));
}

void SimMpu6050::restart_sampling() {
    if (asleep())
        schedule_origin_.reset();
    else
        schedule_origin_ = now();
    last_sample_.reset();
}

// Lands the samples due by now. With the FIFO off only the latest (the earlier ones were
// overwritten unread); with it on every one, each at its own instant, but no more than the FIFO
// can hold: the older ones would have been pushed out.
void SimMpu6050::advance() {
    if (!schedule_origin_) return;
    const nanoseconds t = now(), p = sample_period();
    const long boundaries = static_cast<long>((t - *schedule_origin_) / p);
    if (boundaries < 1) return;
    const nanoseconds latest = *schedule_origin_ + boundaries * p;
    if (last_sample_ && *last_sample_ >= latest) return;
    const long due = last_sample_ ? static_cast<long>((latest - *last_sample_) / p) : boundaries;
    if (!fifo_writing()) {
        samples_ += due - 1;
        land(latest);
        return;
    }
    const std::size_t frame = fifo_frame_bytes();
    const auto fill = static_cast<long>((fifo_capacity() + frame - 1) / frame);  // frames that reach every byte
    long computed = due;
    if (due > fill) {
        // The newest `fill` frames push out everything before them.
        samples_ += due - fill;
        computed = fill;
        fifo_.clear();
        fifo_overflow_ = true;
    }
    for (long k = computed - 1; k >= 0; --k) land(latest - k * p);
}

void SimMpu6050::land(nanoseconds at_time) {
    const double s = seconds_of(at_time);
    const std::uint8_t accel_config = registers_[at(Reg::AccelConfig)];
    Eigen::Vector3d self_test = Eigen::Vector3d::Zero();
    for (std::size_t axis = 0; axis < 3; ++axis)
        if (accel_config & kAccelSelfTestBits[axis])
            self_test[static_cast<int>(axis)] = factory_trim_counts(kAccelTestCodes[axis]) / kSelfTestLsbPerG;
    const Eigen::Vector3d g = sample_g(s, self_test, bandwidth_hz(registers_[at(Reg::Config)] & 7));
    const double accel_lsb = lsb_per_g((accel_config >> 3) & 3);
    const double temperature_c = temperature_c_at(s);
    const Eigen::Vector3d rate = sample_dps(s, temperature_c, gyro_bandwidth_hz(registers_[at(Reg::Config)] & 7));
    const double gyro_lsb = lsb_per_dps((registers_[at(Reg::GyroConfig)] >> 3) & 3);
    for (std::size_t i = 0; i < 3; ++i) {
        data_[i] = saturate(g[static_cast<int>(i)] * accel_lsb);
        data_[4 + i] = saturate(rate[static_cast<int>(i)] * gyro_lsb);
    }
    if (!(registers_[at(Reg::PwrMgmt1)] & kTempDisable)) data_[3] = temperature_raw(variant_, temperature_c);
    data_ready_ = true;
    last_sample_ = at_time;
    if (fifo_writing()) push_fifo_frame();
}

// --- FIFO ----------------------------------------------------------------------------------

std::size_t SimMpu6050::fifo_capacity() const {
    return variant_ == AccelModel::Mpu6050 ? kFifoBytesMpu6050 : kFifoBytesMpu6500;
}

std::size_t SimMpu6050::fifo_frame_bytes() const {
    const std::uint8_t enabled = registers_[at(Reg::FifoEn)];
    std::size_t bytes = ((enabled & kFifoAccel) != 0 ? 6 : 0) + ((enabled & kFifoTemp) != 0 ? 2 : 0);
    for (std::uint8_t bit : kFifoGyroBits) bytes += (enabled & bit) != 0 ? 2 : 0;
    return bytes;
}

bool SimMpu6050::fifo_writing() const {
    return !asleep() && (registers_[at(Reg::UserCtrl)] & kUserCtrlFifoEnable) && fifo_frame_bytes() > 0;
}

// The enabled data of the sample just landed, in register order (accel, temperature, gyro x y z).
void SimMpu6050::push_fifo_frame() {
    const std::uint8_t enabled = registers_[at(Reg::FifoEn)];
    const auto push_word = [this](std::int16_t word) {
        const auto bits = static_cast<std::uint16_t>(word);
        push_fifo(static_cast<std::uint8_t>(bits >> 8));
        push_fifo(static_cast<std::uint8_t>(bits & 0xFF));
    };
    if (enabled & kFifoAccel)
        for (std::size_t i = 0; i < 3; ++i) push_word(data_[i]);
    if (enabled & kFifoTemp) push_word(data_[3]);
    for (std::size_t i = 0; i < 3; ++i)
        if (enabled & kFifoGyroBits[i]) push_word(data_[4 + i]);
}

void SimMpu6050::push_fifo(std::uint8_t byte) {
    fifo_.push_back(byte);
    if (fifo_.size() <= fifo_capacity()) return;
    fifo_.pop_front();  // the oldest byte is lost
    fifo_overflow_ = true;
}

std::uint8_t SimMpu6050::pop_fifo() {
    if (fifo_.empty()) return fifo_last_read_;  // S7 section 4.31: the last byte read, again
    fifo_last_read_ = fifo_.front();
    fifo_.pop_front();
    return fifo_last_read_;
}

// Reading the high byte latches the count, so a count read in two transactions stays whole.
std::uint8_t SimMpu6050::read_fifo_count(bool high) {
    if (high) {
        fifo_count_latch_ = static_cast<std::uint16_t>(fifo_.size());
        return static_cast<std::uint8_t>(*fifo_count_latch_ >> 8);
    }
    const std::uint16_t count = fifo_count_latch_.value_or(static_cast<std::uint16_t>(fifo_.size()));
    fifo_count_latch_.reset();
    return static_cast<std::uint8_t>(count & 0xFF);
}

void SimMpu6050::force_fifo_overflow() {
    advance();  // the samples due so far go in first
    if (!fifo_writing()) return;
    // Frames until at least one byte more than the room left went in: the oldest is lost.
    const std::size_t room = fifo_capacity() - fifo_.size(), frame = fifo_frame_bytes();
    for (std::size_t pushed = 0; pushed <= room; pushed += frame) push_fifo_frame();
}

// --- registers -----------------------------------------------------------------------------

std::uint8_t SimMpu6050::peek(std::uint8_t reg) const {
    if (reg >= at(Reg::AccelXoutH) && reg <= at(Reg::GyroZoutL)) {
        const auto value = static_cast<std::uint16_t>(data_[(reg - at(Reg::AccelXoutH)) / 2]);
        return static_cast<std::uint8_t>((reg - at(Reg::AccelXoutH)) % 2 == 0 ? value >> 8 : value & 0xFF);
    }
    if (reg == at(Reg::IntStatus))
        return static_cast<std::uint8_t>((data_ready_ ? kDataReady : 0) | (fifo_overflow_ ? kFifoOverflowInt : 0));
    if (reg == at(Reg::FifoCountH)) return static_cast<std::uint8_t>(fifo_.size() >> 8);
    if (reg == at(Reg::FifoCountL)) return static_cast<std::uint8_t>(fifo_.size() & 0xFF);
    if (reg == at(Reg::FifoRw)) return fifo_.empty() ? fifo_last_read_ : fifo_.front();
    if (reg > at(Reg::WhoAmI)) return 0;
    return registers_[reg];
}

std::uint8_t SimMpu6050::read_at(std::uint8_t reg) {
    std::uint8_t value = 0;
    if (reg == at(Reg::FifoRw))
        value = pop_fifo();
    else if (reg == at(Reg::FifoCountH) || reg == at(Reg::FifoCountL))
        value = read_fifo_count(reg == at(Reg::FifoCountH));
    else
        value = peek(reg);
    if (reg == at(Reg::IntStatus) || (registers_[at(Reg::IntPinCfg)] & kIntReadClear)) {
        data_ready_ = false;
        fifo_overflow_ = false;
    }
    return value;
}

// The FIFO's port holds the pointer: a burst read from it keeps reading the FIFO.
std::uint8_t SimMpu6050::next_register(std::uint8_t reg) const {
    return reg == at(Reg::FifoRw) ? reg : static_cast<std::uint8_t>(reg + 1);
}

void SimMpu6050::write_at(std::uint8_t reg, std::uint8_t value) {
    if (read_only(reg)) return;  // factory, status and data registers; beyond the map
    if (reg == at(Reg::PwrMgmt1)) {
        if (value & kDeviceReset) {
            power_on_reset();
            return;
        }
        const bool wakes_or_sleeps = asleep() != ((value & kSleep) != 0);
        registers_[reg] = value;
        if (wakes_or_sleeps) restart_sampling();
        return;
    }
    if (reg == at(Reg::FifoRw)) {
        push_fifo(value);
        return;
    }
    if (reg == at(Reg::UserCtrl)) {
        if (value & kUserCtrlFifoReset) {
            fifo_.clear();
            fifo_count_latch_.reset();
        }
        value &= static_cast<std::uint8_t>(~kUserCtrlResetBits);
    }
    registers_[reg] = value;
    if (reg == at(Reg::SmplrtDiv) || reg == at(Reg::Config)) restart_sampling();
}

}  // namespace magcald::sim
