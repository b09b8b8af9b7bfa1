#include "magcald/chip/adxl345/adxl345_accelerometer.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <cmath>

namespace magcald::chip {
namespace {

using std::chrono::microseconds;

// DS Table 1: turn-on and wake-up take 1.4 ms + 1.1 / ODR.
microseconds first_sample_after(double rate_hz) {
    return microseconds(static_cast<long long>(std::llround(1400 + 1.1e6 / rate_hz)));
}

}  // namespace

Adxl345::Settings Adxl345Accelerometer::settings_for(const AccelSettings& settings) {
    Adxl345::Settings out;
    out.range = Adxl345::range_from_g(settings.range_g);
    out.rate_code = Adxl345::rate_code_for_sample_rate(settings.sample_rate_hz);
    if (!settings.filter_hz) return out;
    // The bandwidth is half the output rate, so a filter is a rate, and it must still keep up.
    const std::uint8_t filtered = Adxl345::rate_code_for_filter(*settings.filter_hz);
    if (filtered < out.rate_code)
        throw Error(fmt::format("the ADXL345's low-pass bandwidth is half its output rate: a {} Hz filter means a {} "
                                "Hz output rate, slower than the {} Hz sample rate; choose a filter of at least {} Hz "
                                "or a lower sample rate",
                                *settings.filter_hz, Adxl345::rate_hz(filtered), settings.sample_rate_hz,
                                Adxl345::rate_hz(out.rate_code) / 2));
    out.rate_code = filtered;
    return out;
}

Schedule Adxl345Accelerometer::configure(const AccelSettings& settings) {
    const Adxl345::Settings registers = settings_for(settings);
    driver_.configure(registers);
    const double rate = Adxl345::rate_hz(registers.rate_code);
    return {.first_data = first_sample_after(rate),
            .period = microseconds(static_cast<long long>(std::llround(1e6 / rate)))};
}

std::optional<AccelMeasurement> Adxl345Accelerometer::collect() {
    const std::optional<Adxl345::Reading> reading = driver_.collect();
    if (!reading) return std::nullopt;
    return AccelMeasurement{
        .raw = reading->raw, .g = reading->g, .lsb_per_g = Adxl345::kLsbPerG, .saturated = reading->any_saturated()};
}

std::optional<SelfTestReport> Adxl345Accelerometer::self_test() {
    const Adxl345::SelfTestResult result = driver_.self_test();
    return SelfTestReport{.passed = result.passed, .details = result.details, .summary = result.summary};
}

std::string Adxl345Accelerometer::describe_settings() const {
    const Adxl345::Settings& s = driver_.settings();
    const double rate = Adxl345::rate_hz(s.rate_code);
    return fmt::format("+-{} g, {:g} Hz low-pass, {:g} Hz", Adxl345::range_g(s.range), rate / 2, rate);
}

}  // namespace magcald::chip
