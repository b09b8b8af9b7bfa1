#include "magcald/chip/mpu6050/mpu6050.hpp"

#include "magcald/chip/probe_read.hpp"
#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace magcald::chip {
namespace {

using std::chrono::microseconds;

constexpr std::array<int, 4> kRangesG{2, 4, 8, 16};                          // AFS_SEL 0..3
constexpr std::array<double, 4> kLsbPerG{16384, 8192, 4096, 2048};           // PS 6.2
constexpr std::array<double, 7> kFilterHz{260, 184, 94, 44, 21, 10, 5};      // DLPF_CFG 0..6, RM 4.3
constexpr std::array<double, 7> kFilterDelayMs{0, 2.0, 3.0, 4.9, 8.5, 13.8, 19.0};
constexpr double kAccelRateHz = 1000;  // the accelerometer's own output rate (RM 4.2)
constexpr unsigned kMaxDivider = 255;
constexpr std::uint8_t kDlpfMask = 0x07;         // CONFIG's DLPF_CFG, below EXT_SYNC_SET
constexpr std::uint8_t kAccelFilterMask = 0x0F;  // ACCEL_CONFIG2's FCHOICE_B and A_DLPF_CFG
constexpr std::uint8_t kSelfTestAll = 0xE0;  // XA_ST | YA_ST | ZA_ST
constexpr std::array<const char*, 3> kAxisNames{"X", "Y", "Z"};

std::uint8_t reg(Mpu6050::Register r) { return static_cast<std::uint8_t>(r); }
template <typename Enum>
std::size_t code(Enum e) { return static_cast<std::size_t>(e); }

std::int16_t big_endian(std::uint8_t msb, std::uint8_t lsb) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>((msb << 8) | lsb));
}

constexpr const char* kAddressHint =
    "an MPU6050/6500/9250 answers at 0x68 (AD0 low) or 0x69 (AD0 high), an ADXL345 at 0x53 or 0x1d; "
    "`i2cdetect -y <bus>` shows which address answers";

std::uint8_t read_who_am_i(i2c::Device& device) {
    std::array<std::uint8_t, 1> byte{};
    read_probe_registers(device, reg(Mpu6050::Register::WhoAmI), byte, kAddressHint);
    return byte[0];
}

std::string describe_power(std::uint8_t value) {
    if (value & static_cast<std::uint8_t>(Mpu6050::PowerManagement1::Sleep)) return " (asleep)";
    return "";
}

}  // namespace

double Mpu6050::SelfTestAxis::change() const {
    if (factory_trim == 0) return std::numeric_limits<double>::quiet_NaN();
    return (response() - factory_trim) / factory_trim;
}

Mpu6050::Sleeper Mpu6050::real_sleeper() {
    return [](microseconds duration) { std::this_thread::sleep_for(duration); };
}

Mpu6050::Mpu6050(i2c::Device& device, AccelModel model, Sleeper sleeper) : device_(&device), model_(model) {
    set_sleeper(std::move(sleeper));
}

void Mpu6050::set_sleeper(Sleeper sleeper) { sleeper_ = sleeper ? std::move(sleeper) : real_sleeper(); }

// --- tables --------------------------------------------------------------------------------

int Mpu6050::range_g(Range range) {
    if (code(range) >= kRangesG.size())
        throw Error(fmt::format("MPU6050 AFS_SEL code {} is not one of 0..3 (2, 4, 8, 16 g)", code(range)));
    return kRangesG[code(range)];
}

double Mpu6050::lsb_per_g(Range range) {
    range_g(range);  // validates
    return kLsbPerG[code(range)];
}

Mpu6050::Range Mpu6050::range_from_g(int g) {
    for (std::size_t i = 0; i < kRangesG.size(); ++i)
        if (g == kRangesG[i]) return static_cast<Range>(i);
    throw Error(fmt::format("the MPU6050 has no +-{} g range: choose 2, 4, 8 or 16 g", g));
}

double Mpu6050::filter_hz(Filter filter) {
    if (code(filter) >= kFilterHz.size())
        throw Error(fmt::format("MPU6050 DLPF_CFG code {} is not one of 0..6 (260, 184, 94, 44, 21, 10, 5 Hz)",
                                code(filter)));
    return kFilterHz[code(filter)];
}

double Mpu6050::filter_delay_ms(Filter filter) {
    filter_hz(filter);  // validates
    return kFilterDelayMs[code(filter)];
}

Mpu6050::Filter Mpu6050::filter_for_hz(double hz) {
    for (std::size_t i = 0; i < kFilterHz.size(); ++i)
        if (hz >= kFilterHz[i]) return static_cast<Filter>(i);
    throw Error(fmt::format("the MPU6050 has no low-pass filter of {} Hz or narrower: its bandwidths are 260, 184, "
                            "94, 44, 21, 10 and 5 Hz (a wider request gets the widest not above it)",
                            hz));
}

double Mpu6050::gyro_rate_hz(Filter filter) { return filter == Filter::Hz260 ? 8000 : 1000; }

std::uint8_t Mpu6050::divider_for(double sample_rate_hz, Filter filter) {
    if (!(sample_rate_hz > 0) || sample_rate_hz > kAccelRateHz)
        throw Error(fmt::format("the MPU6050's accelerometer delivers at most 1000 samples a second: a sample rate "
                                "of {} Hz is out of reach (choose more than 0 and at most 1000 Hz)",
                                sample_rate_hz));
    const double steps = std::floor(gyro_rate_hz(filter) / sample_rate_hz);  // rate / steps >= sample rate
    return static_cast<std::uint8_t>(std::clamp(steps - 1, 0.0, static_cast<double>(kMaxDivider)));
}

double Mpu6050::sample_rate_hz(const Settings& settings) {
    return gyro_rate_hz(settings.filter) / (1.0 + settings.sample_rate_divider);
}

void Mpu6050::validate(const Settings& settings) {
    range_g(settings.range);
    filter_hz(settings.filter);
}

// --- decoding ------------------------------------------------------------------------------

Mpu6050::Reading Mpu6050::decode(std::span<const std::uint8_t, 6> block, Range range) {
    Reading reading;
    reading.lsb_per_g = lsb_per_g(range);
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const std::int16_t raw = big_endian(block[2 * axis], block[2 * axis + 1]);
        reading.raw[axis] = raw;
        // A rail is a bound, not a value: the true acceleration is somewhere beyond it.
        reading.saturated[axis] = raw == kSaturatedLow || raw == kSaturatedHigh;
        reading.g[static_cast<Eigen::Index>(axis)] = reading.saturated[axis] ? nan : raw / reading.lsb_per_g;
    }
    return reading;
}

std::array<int, 3> Mpu6050::accel_trim_codes(std::span<const std::uint8_t, 4> self_test_registers) {
    const auto& r = self_test_registers;
    // The three high bits sit above the gyro's 5-bit code in 0x0D..0x0F; mask them out before
    // joining the two low bits from 0x10 (shifting 0x0D right by 3 alone keeps XG_TEST's top bits).
    const auto high = [](std::uint8_t value) { return ((value >> 5) & 0x07) << 2; };
    return {high(r[0]) | ((r[3] >> 4) & 0x03), high(r[1]) | ((r[3] >> 2) & 0x03), high(r[2]) | (r[3] & 0x03)};
}

double Mpu6050::factory_trim(int code) {
    if (code == 0) return 0;
    return 4096 * 0.34 * std::pow(0.92 / 0.34, (code - 1) / 30.0);
}

// --- probing -------------------------------------------------------------------------------

std::optional<AccelModel> Mpu6050::model_for_who_am_i(std::uint8_t who_am_i) {
    switch (static_cast<WhoAmI>(who_am_i)) {
    case WhoAmI::Mpu6050: return AccelModel::Mpu6050;
    case WhoAmI::Mpu6500: return AccelModel::Mpu6500;
    case WhoAmI::Mpu9250: return AccelModel::Mpu9250;
    }
    return std::nullopt;
}

std::string Mpu6050::describe_who_am_i_mismatch(const std::string& device_description, std::uint8_t who_am_i) {
    std::string text = fmt::format("no MPU6050 on {}: WHO_AM_I (0x75) reads {:#04x}, expected 0x68 (MPU6050), 0x70 "
                                   "(MPU6500) or 0x71 (MPU9250)",
                                   device_description, who_am_i);
    if (model_for_who_am_i(who_am_i)) return text + " (it matches now; the chip may have answered unreliably)";
    if (who_am_i == 0x00 || who_am_i == 0xFF)
        return text + fmt::format("; {:#04x} is what a bus reads with nothing driving it, or another chip answers "
                                  "there; {}",
                                  who_am_i, kAddressHint);
    return text + "; another chip answers at this address (some MPU clones report other values, which magcald "
                  "does not drive)";
}

std::optional<Mpu6050> Mpu6050::probe(i2c::Device& device, Sleeper sleeper) {
    const std::optional<AccelModel> model = model_for_who_am_i(read_who_am_i(device));
    if (!model) return std::nullopt;
    return Mpu6050(device, *model, std::move(sleeper));
}

std::string Mpu6050::probe_error(i2c::Device& device) {
    return describe_who_am_i_mismatch(device.description(), read_who_am_i(device));
}

// --- configuration -------------------------------------------------------------------------

void Mpu6050::write(Register r, std::uint8_t value) { device_->write_register(reg(r), value); }

// PWR_MGMT_1 first: registers written while asleep keep their values, but the chip only
// measures once awake, and 0x01 clears SLEEP without DEVICE_RESET (which would close the
// bypass a magnetometer may depend on). CONFIG before SMPLRT_DIV: the divider counts the
// rate DLPF_CFG selects.
void Mpu6050::write_configuration(const Settings& settings) {
    write(Register::PowerManagement1, kAwake);
    write(Register::Config, config_byte(settings));
    write(Register::SampleRateDivider, settings.sample_rate_divider);
    write(Register::AccelConfig, accel_config_byte(settings.range));
    if (has_accel_config2(model_)) write(Register::AccelConfig2, accel_config2_byte(settings));
    if (settings.gyro) {
        write(Register::GyroConfig, gyro_config_byte(*settings.gyro));
        reset_fifo();  // the frames collected at the old rate and range would read wrong
    }
}

void Mpu6050::configure(const Settings& settings) {
    validate(settings);  // before any write
    write_configuration(settings);
    settings_ = settings;
    configured_ = true;
}

Mpu6050::Reading Mpu6050::collect() {
    if (!configured_)
        throw Error(fmt::format("the {} driver on {} was asked for data before configure()", accel_name(model_),
                                device_->description()));
    std::array<std::uint8_t, 6> block{};
    device_->read_registers(reg(Register::AccelXHigh), block);
    return decode(block, settings_.range);
}

std::string Mpu6050::check_configuration() {
    // SMPLRT_DIV CONFIG GYRO_CONFIG ACCEL_CONFIG, and ACCEL_CONFIG2 where the chip has it; with the
    // gyro on to FIFO_EN (0x23), and USER_CTRL beside PWR_MGMT_1: still two transactions.
    constexpr std::size_t kFifoEnableAt = 0x23 - 0x19;
    std::array<std::uint8_t, kFifoEnableAt + 1> block{};
    const bool config2 = has_accel_config2(model_);
    const bool gyro = settings_.gyro.has_value();
    const std::size_t length = gyro ? block.size() : (config2 ? 5 : 4);
    device_->read_registers(reg(Register::SampleRateDivider), std::span(block).first(length));
    std::array<std::uint8_t, 2> control{};  // USER_CTRL, PWR_MGMT_1
    if (gyro) device_->read_registers(reg(Register::UserControl), control);
    else device_->read_registers(reg(Register::PowerManagement1), std::span(control).last(1));
    const std::uint8_t power = control[1];
    std::string words;
    const auto compare = [&words](const char* name, std::uint8_t found, std::uint8_t expected, const std::string& why) {
        if (found == expected) return;
        words += fmt::format("{}{} reads {:#04x}{}, configured {:#04x}", words.empty() ? "" : "; ", name, found,
                             why, expected);
    };
    compare("PWR_MGMT_1", power, kAwake, describe_power(power));
    compare("SMPLRT_DIV", block[0], settings_.sample_rate_divider, "");
    compare("CONFIG DLPF_CFG", block[1] & kDlpfMask, config_byte(settings_), "");
    compare("ACCEL_CONFIG", block[3], accel_config_byte(settings_.range), "");
    if (config2) compare("ACCEL_CONFIG2 A_DLPF_CFG", block[4] & kAccelFilterMask, accel_config2_byte(settings_), "");
    if (gyro) {
        const std::string gyro_words = compare_gyro(block, control[0]);
        if (!gyro_words.empty()) words += (words.empty() ? "" : "; ") + gyro_words;
    }
    if (words.empty()) return {};
    const bool reset = (power & static_cast<std::uint8_t>(PowerManagement1::Sleep)) != 0;
    return fmt::format("the {}'s configuration differs: {}{}", accel_name(model_), words,
                       reset ? " (the power-on state: the chip was reset, by a power glitch perhaps, which also shut "
                               "the bypass to any magnetometer behind it; configure it again)"
                             : "");
}

// --- self-test -----------------------------------------------------------------------------

Eigen::Vector3d Mpu6050::mean_counts(microseconds spacing) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i = 0; i < kSelfTestSamples; ++i) {
        sleeper_(spacing);  // a new sample each time
        std::array<std::uint8_t, 6> block{};
        device_->read_registers(reg(Register::AccelXHigh), block);
        for (std::size_t axis = 0; axis < 3; ++axis)
            sum[static_cast<Eigen::Index>(axis)] += big_endian(block[2 * axis], block[2 * axis + 1]);
    }
    return sum / kSelfTestSamples;
}

// Self-test off, then on, each after a settle, at the range `accel_config` selects.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Mpu6050::self_test_means(std::uint8_t accel_config, microseconds spacing) {
    write(Register::AccelConfig, accel_config);
    sleeper_(kSelfTestSettle);
    const Eigen::Vector3d off = mean_counts(spacing);
    write(Register::AccelConfig, static_cast<std::uint8_t>(accel_config | kSelfTestAll));
    sleeper_(kSelfTestSettle);
    return {off, mean_counts(spacing)};
}

// RM-MPU-6000A 4.1: at +-8 g, against FT from the 5-bit codes, within +-14 %.
Mpu6050::SelfTestResult Mpu6050::measure_self_test_mpu6050() {
    const microseconds period(static_cast<long long>(std::llround(1e6 / sample_rate_hz(settings_))));
    const auto [off, on] = self_test_means(accel_config_byte(Range::G8), period);
    std::array<std::uint8_t, 4> trims{};
    device_->read_registers(reg(Register::SelfTestX), trims);
    const std::array<int, 3> codes = accel_trim_codes(trims);

    SelfTestResult result;
    result.passed = true;
    result.range_g = 8;
    result.tolerance = kSelfTestTolerance;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        SelfTestAxis& a = result.axes[axis];
        const auto i = static_cast<Eigen::Index>(axis);
        a = {.trim_code = codes[axis], .factory_trim = factory_trim(codes[axis]), .off = off[i], .on = on[i]};
        // No trim stored (code 0) gives nothing to compare with: NaN fails the test.
        result.passed = result.passed && std::abs(a.change()) <= result.tolerance;
    }
    return result;
}

// The MPU6500/9250 self-test application notes (AN-MPU-6500A-02, AN-MPU-9250A-03): at +-2 g
// with a 1 kHz sample rate and the 99 Hz accelerometer filter, the response must be 50 %..150 %
// of ST_OTP from the 8-bit codes in 0x0D..0x0F, or 225..675 mg where a code is 0.
Mpu6050::SelfTestResult Mpu6050::measure_self_test_mpu6500() {
    write(Register::SampleRateDivider, 0);
    write(Register::AccelConfig2, kMpu6500SelfTestFilter);
    const auto [off, on] = self_test_means(accel_config_byte(Range::G2), kMpu6500SelfTestSpacing);
    std::array<std::uint8_t, 3> codes{};
    device_->read_registers(reg(Register::SelfTestX), codes);

    SelfTestResult result;
    result.passed = true;
    result.range_g = 2;
    result.tolerance = kMpu6500SelfTestTolerance;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        SelfTestAxis& a = result.axes[axis];
        const auto i = static_cast<Eigen::Index>(axis);
        a = {.trim_code = codes[axis], .factory_trim = mpu6500_factory_trim(codes[axis]), .off = off[i], .on = on[i]};
        const bool inside = a.trim_code == 0
                                ? std::abs(a.response()) >= kMpu6500NoTrimLowG * kLsbPerG[0] &&
                                      std::abs(a.response()) <= kMpu6500NoTrimHighG * kLsbPerG[0]
                                : std::abs(a.change()) < result.tolerance;
        result.passed = result.passed && inside;
    }
    return result;
}

double Mpu6050::mpu6500_factory_trim(int code) {
    if (code == 0) return 0;
    return 2620 * std::pow(1.01, code - 1);
}

Mpu6050::SelfTestResult Mpu6050::self_test() {
    if (!configured_)
        throw Error(fmt::format("the {} self-test on {} needs configure() first (it restores that configuration)",
                                accel_name(model_), device_->description()));
    SelfTestResult result;
    try {
        result = has_accel_config2(model_) ? measure_self_test_mpu6500() : measure_self_test_mpu6050();
    } catch (...) {
        // Halfway: ACCEL_CONFIG may still hold the self-test bits. Put the chip back (best
        // effort: the bus may be what failed), then report the first failure.
        try {
            write_configuration(settings_);
        } catch (const Error&) {
        }
        throw;
    }
    write_configuration(settings_);
    describe(result);
    return result;
}

void Mpu6050::describe(SelfTestResult& result) const {
    const double limit = 100 * result.tolerance;
    result.details = fmt::format("axis  code  factory trim  self-test off   on  response  change (limit +-{:.0f} %, "
                                 "counts at +-{} g)\n",
                                 limit, result.range_g);
    std::string figures;
    bool untrimmed = false;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const SelfTestAxis& a = result.axes[axis];
        result.details += fmt::format("{:>4} {:>5} {:>13.0f} {:>14.0f} {:>4.0f} {:>9.0f} {:>+7.1f} %\n",
                                      kAxisNames[axis], a.trim_code, a.factory_trim, a.off, a.on, a.response(),
                                      100 * a.change());
        const double lsb = lsb_per_g(range_from_g(result.range_g));
        figures += a.trim_code == 0 ? fmt::format("{}{} {:+.0f} mg (no trim)", axis == 0 ? "" : ", ", kAxisNames[axis],
                                                  1000 * a.response() / lsb)
                                    : fmt::format("{}{} {:+.1f} %", axis == 0 ? "" : ", ", kAxisNames[axis],
                                                  100 * a.change());
        untrimmed = untrimmed || a.trim_code == 0;
    }
    std::string no_trim;
    if (untrimmed)
        no_trim = has_accel_config2(model_)
                      ? "; where a factory trim code is 0 the response itself must be 225..675 mg"
                      : "; a factory trim code of 0 means no trim was stored to compare with";
    result.summary = fmt::format("{} self-test {} at +-{} g: self-test response against factory trim {} (limit "
                                 "+-{:.0f} %){}",
                                 accel_name(model_), result.passed ? "passed" : "FAILED", result.range_g, figures,
                                 limit, no_trim);
}

}  // namespace magcald::chip
