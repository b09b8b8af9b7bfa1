#include "magcald/chip/hmc5883l/hmc5883l_magnetometer.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <cmath>

namespace magcald::chip {
namespace {

using std::chrono::microseconds;

microseconds periods(double count, double rate_hz) {
    return microseconds(static_cast<long long>(std::llround(count * 1e6 / rate_hz)));
}

std::string format_count(double counts) { return std::isnan(counts) ? "-4096" : fmt::format("{:.0f}", counts); }

std::string self_test_table(const Hmc5883l::SelfTestResult& result) {
    std::string text = fmt::format(
        "self-test at gain code {} ({} LSB/G): pass limits {:.0f}..{:.0f} counts (positive bias), "
        "-{:.0f}..-{:.0f} (negative bias)\n",
        static_cast<unsigned>(result.gain), Hmc5883l::gain_lsb_per_gauss(result.gain), result.low_limit,
        result.high_limit, result.high_limit, result.low_limit);
    text += fmt::format("{:>4} {:>9} {:>9}\n", "axis", "positive", "negative");
    constexpr std::array<const char*, 3> kAxisNames{"X", "Y", "Z"};
    for (std::size_t axis = 0; axis < 3; ++axis)
        text += fmt::format("{:>4} {:>9} {:>9}\n", kAxisNames[axis], format_count(result.axes[axis].positive),
                            format_count(result.axes[axis].negative));
    return text;
}

}  // namespace

Hmc5883l::Settings Hmc5883lMagnetometer::settings_for(const MeasurementSettings& settings) {
    if (settings.oversampling)
        throw Error(fmt::format("the HMC5883L has no over-sample ratio (Oversampling={}); it averages 1, 2, 4 or 8 "
                                "measurements on chip (Averaging=)",
                                *settings.oversampling));
    Hmc5883l::Gain gain = Hmc5883l::kDefaultGain;
    if (settings.gain_lsb_per_gauss) {
        const auto found = Hmc5883l::gain_for_lsb_per_gauss(*settings.gain_lsb_per_gauss);
        if (!found)
            throw Error(fmt::format("the HMC5883L has no gain {} LSB/gauss: choose one of {}",
                                    *settings.gain_lsb_per_gauss, Hmc5883l::gain_choices()));
        gain = *found;
    }
    Hmc5883l::Averaging averaging = Hmc5883l::Averaging::X8;
    if (settings.averaging) {
        const auto found = Hmc5883l::averaging_for_count(*settings.averaging);
        if (!found)
            throw Error(fmt::format("the HMC5883L cannot average {} measurements: choose 1, 2, 4 or 8",
                                    *settings.averaging));
        averaging = *found;
    }
    if (!(settings.sample_rate_hz > 0) || settings.sample_rate_hz > kMaxSampleRateHz)
        throw Error(fmt::format("the HMC5883L measures at most 75 times a second (output rates 0.75, 1.5, 3, 7.5, "
                                "15, 30, 75 Hz): a sample rate of {} Hz is out of reach",
                                settings.sample_rate_hz));
    return Hmc5883l::continuous_settings(gain, averaging, settings.sample_rate_hz);
}

Schedule Hmc5883lMagnetometer::configure(const MeasurementSettings& settings) {
    const Hmc5883l::Settings registers = settings_for(settings);
    driver_.configure(registers);
    const double rate = Hmc5883l::rate_hz(registers.rate);
    // The first data set lands 2/f_DO after the configuration writes and is still taken at the
    // old gain (datasheet p.13); the next one, a period later, is the first worth reading.
    schedule_ = {.first_data = periods(3.2, rate), .period = periods(1, rate)};
    waited_first_ = false;
    return schedule_;
}

std::optional<Measurement> Hmc5883lMagnetometer::collect() {
    const Hmc5883l::Reading reading = driver_.collect();
    return Measurement{.raw = reading.raw,
                       .counts = reading.counts,
                       .gain_lsb_per_gauss = Hmc5883l::gain_lsb_per_gauss(reading.gain),
                       .saturated = reading.saturated,
                       .data_skipped = false};
}

std::string Hmc5883lMagnetometer::check_configuration() {
    const auto found = driver_.read_configuration();
    const auto expected = driver_.expected_configuration();
    if (found == expected) return {};
    return fmt::format("the HMC5883L's configuration reads back CRA {:#04x} CRB {:#04x} mode {:#04x}, configured "
                       "{:#04x} {:#04x} {:#04x}{}",
                       found[0], found[1], found[2], expected[0], expected[1], expected[2],
                       found == std::array<std::uint8_t, 3>{0x10, 0x20, 0x01} || found[2] == 0x03
                           ? " (the power-on defaults: the chip was reset)"
                           : "");
}

std::optional<SelfTestReport> Hmc5883lMagnetometer::self_test() {
    const Hmc5883l::Settings saved = driver_.settings();
    try {
        const Hmc5883l::SelfTestResult result = driver_.self_test();  // restores `saved` itself on success
        return SelfTestReport{.passed = result.passed, .details = self_test_table(result), .summary = result.summary};
    } catch (...) {
        // Halfway: bias and gain may still be the self-test's. Put the chip back as it was
        // (best effort: the bus may be what failed), then report the first failure.
        try {
            driver_.configure(saved);
        } catch (const Error&) {
        }
        throw;
    }
}

std::string Hmc5883lMagnetometer::describe_settings() const {
    const Hmc5883l::Settings& s = driver_.settings();
    return fmt::format("gain {} LSB/G, {}x averaging, output rate {} Hz", Hmc5883l::gain_lsb_per_gauss(s.gain),
                       1 << static_cast<unsigned>(s.averaging), Hmc5883l::rate_hz(s.rate));
}

}  // namespace magcald::chip
