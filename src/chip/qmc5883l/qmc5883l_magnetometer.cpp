#include "magcald/chip/qmc5883l/qmc5883l_magnetometer.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <cmath>

namespace magcald::chip {
namespace {

using std::chrono::microseconds;

microseconds periods(double count, double rate_hz) {
    return microseconds(static_cast<long long>(std::llround(count * 1e6 / rate_hz)));
}

constexpr std::array<double, 4> kRatesHz{10, 50, 100, 200};

}  // namespace

Qmc5883l::Settings Qmc5883lMagnetometer::settings_for(const MeasurementSettings& settings) {
    if (settings.averaging)
        throw Error(fmt::format("the QMC5883L has no on-chip averaging (Averaging={}); its over-sample ratio "
                                "(Oversampling=) is 64, 128, 256 or 512",
                                *settings.averaging));
    Qmc5883l::Settings out;
    if (settings.gain_lsb_per_gauss) {
        if (*settings.gain_lsb_per_gauss == 12000)
            out.range = Qmc5883l::Range::Gauss2;
        else if (*settings.gain_lsb_per_gauss == 3000)
            out.range = Qmc5883l::Range::Gauss8;
        else
            throw Error(fmt::format("the QMC5883L has no gain {} LSB/gauss: choose 12000 (2 G range) or 3000 (8 G "
                                    "range)",
                                    *settings.gain_lsb_per_gauss));
    }
    if (settings.oversampling) {
        try {
            out.oversampling = Qmc5883l::oversampling_from_ratio(*settings.oversampling);
        } catch (const Error&) {
            throw Error(fmt::format("the QMC5883L has no over-sample ratio {}: choose 64, 128, 256 or 512",
                                    *settings.oversampling));
        }
    }
    if (!(settings.sample_rate_hz > 0) || settings.sample_rate_hz > kMaxSampleRateHz)
        throw Error(fmt::format("the QMC5883L measures at most 200 times a second (output rates 10, 50, 100, 200 "
                                "Hz): a sample rate of {} Hz is out of reach",
                                settings.sample_rate_hz));
    // The slowest output rate that keeps up: every collect at the sample rate finds a new set.
    for (std::size_t code = 0; code < kRatesHz.size(); ++code) {
        if (kRatesHz[code] >= settings.sample_rate_hz) {
            out.rate = static_cast<Qmc5883l::OutputRate>(code);
            break;
        }
    }
    out.mode = Qmc5883l::Mode::Continuous;
    return out;
}

Schedule Qmc5883lMagnetometer::configure(const MeasurementSettings& settings) {
    const Qmc5883l::Settings registers = settings_for(settings);
    driver_.enable_pointer_roll_over();
    driver_.configure(registers);
    const double rate = Qmc5883l::rate_hz(registers.rate);
    // The first data set lands one period after control 1 is written (DRDY tells exactly).
    schedule_ = {.first_data = periods(1.1, rate), .period = periods(1, rate)};
    waited_first_ = false;
    return schedule_;
}

std::optional<Measurement> Qmc5883lMagnetometer::collect() {
    const std::optional<Qmc5883l::Reading> reading = driver_.collect_if_ready();
    if (!reading) return std::nullopt;
    return Measurement{.raw = reading->raw,
                       .counts = reading->counts,
                       .gain_lsb_per_gauss = Qmc5883l::lsb_per_gauss(reading->range),
                       .saturated = reading->any_saturated(),
                       .data_skipped = reading->data_skipped};
}

std::optional<Temperature> Qmc5883lMagnetometer::read_temperature() {
    return Temperature{.relative_c = driver_.read_temperature().relative_c};
}

std::string Qmc5883lMagnetometer::check_configuration() {
    const Qmc5883l::Identity found = driver_.read_configuration();
    const std::uint8_t control1 = Qmc5883l::control1(driver_.settings());
    const std::uint8_t control2 = static_cast<std::uint8_t>(Qmc5883l::Control2::PointerRollOver);
    if (found.control1 == control1 && found.control2 == control2 &&
        found.set_reset_period == Qmc5883l::kRecommendedSetResetPeriod)
        return {};
    return fmt::format("the QMC5883L's configuration reads back control 1 {:#04x} control 2 {:#04x} SET/RESET "
                       "period {:#04x}, configured {:#04x} {:#04x} {:#04x}{}",
                       found.control1, found.control2, found.set_reset_period, control1, control2,
                       Qmc5883l::kRecommendedSetResetPeriod,
                       found.control1 == 0 ? " (standby, the power-on default: the chip was reset)" : "");
}

std::string Qmc5883lMagnetometer::describe_settings() const {
    const Qmc5883l::Settings& s = driver_.settings();
    return fmt::format("range {} G ({} LSB/G), over-sample ratio {}, output rate {} Hz",
                       Qmc5883l::range_gauss(s.range), Qmc5883l::lsb_per_gauss(s.range),
                       Qmc5883l::oversampling_ratio(s.oversampling), Qmc5883l::rate_hz(s.rate));
}

}  // namespace magcald::chip
