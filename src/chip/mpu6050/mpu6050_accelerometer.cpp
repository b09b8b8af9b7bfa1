#include "magcald/chip/mpu6050/mpu6050_accelerometer.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <cmath>

namespace magcald::chip {
namespace {

using std::chrono::microseconds;
using namespace std::chrono_literals;

// After SLEEP clears, the clock configure() selects is the gyro's PLL, which needs the gyro
// running: its start-up time (PS 6.1, 30 ms) comes before the first sample worth reading.
constexpr microseconds kWakeUp = 30ms;

microseconds from_ms(double ms) { return microseconds(static_cast<long long>(std::llround(ms * 1000))); }

std::uint8_t register_of(Mpu6050::Register r) { return static_cast<std::uint8_t>(r); }

std::uint8_t read_one(i2c::Device& device, Mpu6050::Register r) {
    std::array<std::uint8_t, 1> byte{};
    device.read_registers(register_of(r), byte);
    return byte[0];
}

}  // namespace

Mpu6050::Settings Mpu6050Accelerometer::settings_for(const AccelSettings& settings) {
    return settings_for(settings, std::nullopt);
}

Mpu6050::Settings Mpu6050Accelerometer::settings_for(const AccelSettings& accel,
                                                     const std::optional<GyroSettings>& gyro) {
    Mpu6050::Settings out;
    out.range = Mpu6050::range_from_g(accel.range_g);
    if (!gyro) {
        if (accel.filter_hz) out.filter = Mpu6050::filter_for_hz(*accel.filter_hz);
        out.sample_rate_divider = Mpu6050::divider_for(accel.sample_rate_hz, out.filter);
        return out;
    }
    out.gyro = Mpu6050::gyro_range_from_dps(gyro->range_dps);
    const double rate = gyro->sample_rate_hz;
    if (!(rate >= kMinGyroRateHz && rate <= kMaxGyroRateHz))
        throw Error(fmt::format("a gyroscope sample rate of {} Hz is out of range: choose {} to {} Hz (the FIFO "
                                "collects a frame per sample, {} bytes each)",
                                rate, kMinGyroRateHz, kMaxGyroRateHz, Mpu6050::kFrameBytes));
    if (accel.sample_rate_hz > rate)
        throw Error(fmt::format("the accelerometer asks for {} Hz, more than the gyroscope's {} Hz: the MPU6050's "
                                "two share one sample rate; raise the gyroscope's rate or lower the accelerometer's",
                                accel.sample_rate_hz, rate));
    const std::optional<double> filter = gyro->filter_hz ? gyro->filter_hz : accel.filter_hz;
    out.filter = filter ? Mpu6050::filter_for_hz(*filter) : Mpu6050::filter_for_rate(rate);
    out.sample_rate_divider = Mpu6050::divider_for(rate, out.filter);
    return out;
}

Schedule Mpu6050Accelerometer::write(const Mpu6050::Settings& registers) {
    driver_.configure(registers);
    const double rate = Mpu6050::sample_rate_hz(registers);
    const microseconds period = from_ms(1000 / rate);
    // Awake, then the filter settles over a few of its delays before a sample is worth reading.
    return {.first_data = kWakeUp + from_ms(4 * Mpu6050::filter_delay_ms(registers.filter)) + period,
            .period = period};
}

Schedule Mpu6050Accelerometer::configure(const AccelSettings& settings) {
    const Schedule schedule = write(settings_for(settings, gyro_));
    accel_ = settings;
    return schedule;
}

Schedule Mpu6050Accelerometer::configure_gyroscope(const GyroSettings& settings) {
    const Schedule schedule = write(settings_for(accel_, settings));
    gyro_ = settings;
    return schedule;
}

std::string Mpu6050Accelerometer::describe_gyroscope() const {
    const Mpu6050::Settings& s = driver_.settings();
    if (!s.gyro) return "off";
    return fmt::format("+-{} deg/s, {} Hz low-pass, {:.4g} Hz FIFO", Mpu6050::gyro_range_dps(*s.gyro),
                       Mpu6050::gyro_filter_hz(s.filter, driver_.model()), Mpu6050::sample_rate_hz(s));
}

std::optional<AccelMeasurement> Mpu6050Accelerometer::collect() {
    const Mpu6050::Reading reading = driver_.collect();
    return AccelMeasurement{
        .raw = reading.raw, .g = reading.g, .lsb_per_g = reading.lsb_per_g, .saturated = reading.any_saturated()};
}

std::optional<SelfTestReport> Mpu6050Accelerometer::self_test() {
    const Mpu6050::SelfTestResult result = driver_.self_test();
    return SelfTestReport{.passed = result.passed, .details = result.details, .summary = result.summary};
}

std::string Mpu6050Accelerometer::describe_settings() const {
    const Mpu6050::Settings& s = driver_.settings();
    return fmt::format("+-{} g, {} Hz low-pass, {:.4g} Hz", Mpu6050::range_g(s.range), Mpu6050::filter_hz(s.filter),
                       Mpu6050::sample_rate_hz(s));
}

// Wake (no reset: the accelerometer's configuration stays), then the two bits, each by
// read-modify-write so the other bits of USER_CTRL and INT_PIN_CFG keep what they hold.
void enable_mpu_bypass(i2c::Device& mpu) {
    using PM = Mpu6050::PowerManagement1;
    const auto master_enable = static_cast<std::uint8_t>(Mpu6050::UserControl::I2cMasterEnable);
    const auto bypass_enable = static_cast<std::uint8_t>(Mpu6050::IntPinConfig::I2cBypassEnable);
    mpu.write_register(register_of(Mpu6050::Register::PowerManagement1), Mpu6050::kAwake);
    const std::uint8_t user_control = read_one(mpu, Mpu6050::Register::UserControl);
    mpu.write_register(register_of(Mpu6050::Register::UserControl),
                       static_cast<std::uint8_t>(user_control & ~master_enable));
    const std::uint8_t pin_config = read_one(mpu, Mpu6050::Register::IntPinConfig);
    mpu.write_register(register_of(Mpu6050::Register::IntPinConfig),
                       static_cast<std::uint8_t>(pin_config | bypass_enable));

    // All three read back before any verdict, so the words name every register that did not take.
    const std::uint8_t power = read_one(mpu, Mpu6050::Register::PowerManagement1);
    const std::uint8_t user_after = read_one(mpu, Mpu6050::Register::UserControl);
    const std::uint8_t pin_after = read_one(mpu, Mpu6050::Register::IntPinConfig);
    std::string words;
    const auto add = [&words](const std::string& text) { words += (words.empty() ? "" : "; ") + text; };
    if (power & static_cast<std::uint8_t>(PM::Sleep))
        add(fmt::format("PWR_MGMT_1 (0x6b) reads {:#04x} (SLEEP set), written {:#04x}: the chip did not wake", power,
                        Mpu6050::kAwake));
    if (user_after & master_enable)
        add(fmt::format("USER_CTRL (0x6a) reads {:#04x} with I2C_MST_EN (bit 5) still set: its I2C master still owns "
                        "the auxiliary bus",
                        user_after));
    if (!(pin_after & bypass_enable))
        add(fmt::format("INT_PIN_CFG (0x37) reads {:#04x} with I2C_BYPASS_EN (bit 1) clear: the bypass is shut",
                        pin_after));
    if (!words.empty())
        throw Error(fmt::format("the MPU on {} did not open its bypass to the magnetometer behind it: {}; check its "
                                "power and wiring, and that no kernel driver or other program writes to it",
                                mpu.description(), words));
}

}  // namespace magcald::chip
