#include "magcald/io/demo_sim.hpp"

#include "magcald/core/error.hpp"
#include "magcald/io/control_file.hpp"
#include "magcald/sim/sim_control.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <random>
#include <string_view>
#include <thread>

namespace magcald::io {
namespace {

constexpr const char* kSensorVariable = "MAGCALD_SIM_SENSOR";

std::string_view trimmed(std::string_view text) {
    const auto first = text.find_first_not_of(" \t");
    if (first == std::string_view::npos) return {};
    return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

// The sim::RandomSensorSpec field a MAGCALD_SIM_SENSOR key names.
double& sensor_field(sim::RandomSensorSpec& spec, std::string_view key) {
    if (key == "gain_mismatch") return spec.gain_mismatch;
    if (key == "nonorthogonality_deg") return spec.nonorthogonality_deg;
    if (key == "mount_error_deg") return spec.mount_error_deg;
    if (key == "soft_iron") return spec.soft_iron;
    if (key == "offset_counts") return spec.offset_counts;
    if (key == "noise_counts") return spec.noise_counts;
    throw ParseError(std::string(kSensorVariable) + ": unknown key \"" + std::string(key) +
                     "\" (known: gain_mismatch, nonorthogonality_deg, mount_error_deg, soft_iron, "
                     "offset_counts, noise_counts)");
}

// The whole of `text` as a finite number, or nothing.
std::optional<double> finite_number(std::string_view text) {
    double value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
        return std::nullopt;
    return value;
}

double sensor_size(std::string_view key, std::string_view text) {
    const std::optional<double> value = finite_number(text);
    if (!value || *value < 0)
        throw ParseError(std::string(kSensorVariable) + ": " + std::string(key) + " must be a number >= 0, not \"" +
                         std::string(text) + "\"");
    return *value;
}

// "key=value,key=value": each pair overrides one of the default sizes.
sim::RandomSensorSpec parse_sensor_spec(std::string_view text) {
    sim::RandomSensorSpec spec;
    while (!text.empty()) {
        const auto comma = text.find(',');
        const std::string_view pair = trimmed(text.substr(0, comma));
        text = comma == std::string_view::npos ? std::string_view{} : text.substr(comma + 1);
        if (pair.empty()) continue;
        const auto equals = pair.find('=');
        if (equals == std::string_view::npos)
            throw ParseError(std::string(kSensorVariable) + ": \"" + std::string(pair) +
                             "\" is not KEY=VALUE (e.g. gain_mismatch=0)");
        const std::string_view key = trimmed(pair.substr(0, equals));
        sensor_field(spec, key) = sensor_size(key, trimmed(pair.substr(equals + 1)));
    }
    return spec;
}

}  // namespace

DemoOptions demo_options_from_environment() {
    DemoOptions options;
    if (const char* sensor = std::getenv(kSensorVariable); sensor && *sensor) options.sensor = parse_sensor_spec(sensor);
    if (const char* seed = std::getenv("MAGCALD_SIM_SEED"); seed && *seed) {
        const std::string_view text(seed);
        std::uint64_t value = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (ec != std::errc() || end != text.data() + text.size())
            throw ParseError("MAGCALD_SIM_SEED must be a whole number, not \"" + std::string(text) + "\"");
        options.seed = value;
    }
    if (const char* control = std::getenv("MAGCALD_SIM_CONTROL"); control && *control) options.control_path = control;
    if (const char* speed = std::getenv("MAGCALD_SIM_SPEED"); speed && *speed) {
        const std::optional<double> value = finite_number(speed);
        if (!value || *value < 1.0 || *value > kMaxSimTimeScale)
            throw ParseError("MAGCALD_SIM_SPEED must be a number from 1 to " + std::to_string(int(kMaxSimTimeScale)) +
                             ", not \"" + std::string(speed) + "\"");
        options.time_scale = *value;
    }
    return options;
}

sim::SimHmc5883l::Clock scaled_steady_clock(double time_scale) {
    if (time_scale == 1.0) return {};
    const auto start = std::chrono::steady_clock::now();
    return [start, time_scale] {
        const auto elapsed = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start);
        return start.time_since_epoch() + std::chrono::nanoseconds(static_cast<std::int64_t>(elapsed.count() * time_scale));
    };
}

Sleeper scaled_sleeper(double time_scale) {
    if (time_scale == 1.0) return {};
    return [time_scale](std::chrono::microseconds wait) {
        std::this_thread::sleep_for(std::chrono::duration<double, std::micro>(static_cast<double>(wait.count()) / time_scale));
    };
}

namespace {

// The control file (if any) applied to `target` before each transaction; bad lines are
// reported on stderr and skipped. The controller holds the spin state, so the hook keeps it.
std::function<void()> control_hook(sim::SimTarget& target, const DemoOptions& options) {
    auto controller = std::make_shared<sim::SimController>(target);
    controller->apply("spin " + std::to_string(options.spin_deg_per_s));
    if (!options.control_path) return [controller] {};
    auto file = std::make_shared<ControlFile>(*options.control_path);
    return [controller, file] {
        for (const auto& line : file->poll()) {
            try {
                controller->apply(line);
            } catch (const ParseError& error) {
                std::cerr << "magcald: " << file->path() << ": " << error.what() << " (ignored)\n";
            }
        }
    };
}

sim::SimHmc5883l::Clock chip_clock(const DemoOptions& options) {
    return options.clock ? options.clock : scaled_steady_clock(options.time_scale);
}

}  // namespace

sim::AccelSensorModel demo_accel_sensor(std::uint64_t seed) {
    // A generator of its own (the magnetometer's draws from `seed` stay as they were), its
    // seed derived from the demo's by a fixed odd constant (the golden ratio's, as splitmix64).
    constexpr std::uint64_t kAccelStream = 0x9E3779B97F4A7C15ull;
    std::mt19937_64 rng(seed ^ kAccelStream);
    const sim::AccelErrors accel = sim::random_accel_errors({}, rng);
    // The gyroscope's errors from one more stream of their own, so the accelerometer's (and every
    // recorded demo reading) stay as they were before the gyroscope had any.
    constexpr std::uint64_t kGyroStream = 0xBF58476D1CE4E5B9ull;
    std::mt19937_64 gyro_rng(seed ^ kGyroStream);
    return sim::AccelSensorModel(accel, (seed ^ kAccelStream) + 1, sim::random_gyro_errors({}, gyro_rng));
}

std::shared_ptr<sim::SimBoard> make_demo_board(const DemoOptions& options, ChipModel chip) {
    return make_demo_board(options, sim::BoardSpec{chip, std::nullopt, false});
}

std::shared_ptr<sim::SimBoard> make_demo_board(const DemoOptions& options, const sim::BoardSpec& spec) {
    std::mt19937_64 rng(options.seed);
    sim::SensorModel model(options.field, sim::random_sensor(options.sensor, rng), 1090.0, options.seed + 1);
    auto board = std::make_shared<sim::SimBoard>(std::move(model), chip_clock(options), spec,
                                                 "sim (simulated board, seed " + std::to_string(options.seed) + ")",
                                                 demo_accel_sensor(options.seed));
    board->set_before_transaction(control_hook(*board, options));
    return board;
}

std::unique_ptr<sim::SimHmc5883l> make_demo_sim(const DemoOptions& options) {
    std::mt19937_64 rng(options.seed);
    sim::SensorModel model(options.field, sim::random_sensor(options.sensor, rng), 1090.0, options.seed + 1);
    auto sim = std::make_unique<sim::SimHmc5883l>(std::move(model), chip_clock(options),
                                             "sim (simulated HMC5883L, seed " + std::to_string(options.seed) + ")");
    sim->set_before_transaction(control_hook(*sim, options));
    return sim;
}

}  // namespace magcald::io
