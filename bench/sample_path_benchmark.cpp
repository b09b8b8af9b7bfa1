// The daemon's per-sample path, stage by stage (Google Benchmark): decode (the HMC5883L
// driver's collect(): the one block read the daemon's schedule does per sample, and decoding,
// over an in-memory register file so the bus itself costs nothing), scale (counts to uT), calibrate (M (raw - B), then the mount
// rotation), heading (strength, inclination, heading, true heading), and all of it as the
// daemon runs it (collect() then compute_sample()).
//
// `magcald_sample_path_benchmark --repeat N` runs the whole path N times and nothing else, for
// valgrind --tool=callgrind: bench/floor.sh runs two N and divides the difference, so start-up
// and set-up cancel out and what is left is the instructions of one sample.
#include "magcald/chip/hmc5883l/hmc5883l.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/compass.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/i2c/device.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

using namespace magcald;

namespace {

// An HMC5883L's registers in memory: the ID, always ready, and a data set that changes on
// every block read (so no two samples are the same and nothing can be folded away).
class RegisterFile final : public i2c::Device {
public:
    RegisterFile() {
        registers_[0x09] = 0x01;  // RDY
        registers_[0x0A] = 'H';
        registers_[0x0B] = '4';
        registers_[0x0C] = '3';
    }
    void write_register(std::uint8_t reg, std::uint8_t value) override { registers_.at(reg) = value; }
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override {
        if (first == 0x03) next_data_set();
        std::memcpy(out.data(), registers_.data() + first, out.size());
    }
    std::string description() const override { return "in-memory HMC5883L"; }

private:
    void next_data_set() {
        // A slowly turning level field, about 200 counts horizontal, -400 vertical.
        step_ = (step_ + 1) % 360;
        const double a = step_ * M_PI / 180.0;
        put(0x03, static_cast<std::int16_t>(200 * std::cos(a)));   // X
        put(0x07, static_cast<std::int16_t>(-200 * std::sin(a)));  // Y
        put(0x05, -400);                                           // Z
    }
    void put(std::size_t reg, std::int16_t value) {
        registers_[reg] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(value) >> 8);
        registers_[reg + 1] = static_cast<std::uint8_t>(value & 0xFF);
    }
    std::array<std::uint8_t, 13> registers_{};
    int step_ = 0;
};

// What the daemon holds: a calibration with a real matrix and offset, a mount rotation and a
// declination (identity values would let the compiler skip work the daemon does).
CompassSettings daemon_settings() {
    CompassSettings settings;
    settings.calibration.method = CalibrationMethod::SixFace;
    settings.calibration.matrix << 1.02982, 0.05239, 0.01045, -0.00920, 0.97703, -0.03065, -0.00702, -0.01735, 0.99664;
    settings.calibration.offset_ut << 0.060, -11.396, 7.883;
    settings.mount = (Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(-0.02, Eigen::Vector3d::UnitY()) *
                      Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()))
                         .toRotationMatrix();
    settings.declination_deg = 1.5;
    return settings;
}

struct Driver {
    RegisterFile device;
    chip::Hmc5883l chip = chip::Hmc5883l::open(device, [](std::chrono::microseconds) {});
    Driver() {
        chip.configure(chip::Hmc5883l::continuous_settings(chip::Hmc5883l::kDefaultGain, chip::Hmc5883l::Averaging::X8, 75));
        chip.collect();  // the data set of the old settings
    }
};

RawSample raw_of(const chip::Hmc5883l::Reading& reading) {
    return {.counts = reading.raw, .saturated = reading.saturated,
            .gain_lsb_per_gauss = chip::Hmc5883l::gain_lsb_per_gauss(reading.gain)};
}

void BM_Decode(benchmark::State& state) {
    Driver driver;
    for (auto _ : state) benchmark::DoNotOptimize(driver.chip.collect());
}
BENCHMARK(BM_Decode);

void BM_Scale(benchmark::State& state) {
    Eigen::Vector3d counts(183, -81, -400);
    for (auto _ : state) {
        benchmark::DoNotOptimize(counts);
        benchmark::DoNotOptimize(counts_to_microtesla(counts, kDefaultGainLsbPerGauss));
    }
}
BENCHMARK(BM_Scale);

void BM_Calibrate(benchmark::State& state) {
    const CompassSettings settings = daemon_settings();
    Eigen::Vector3d raw_ut(16.8, -7.4, -36.7);
    for (auto _ : state) {
        benchmark::DoNotOptimize(raw_ut);
        benchmark::DoNotOptimize(Eigen::Vector3d(settings.mount * apply_calibration(settings.calibration, raw_ut)));
    }
}
BENCHMARK(BM_Calibrate);

void BM_Heading(benchmark::State& state) {
    Eigen::Vector3d body(17.1, 3.9, -44.5);
    for (auto _ : state) {
        benchmark::DoNotOptimize(body);
        benchmark::DoNotOptimize(body.norm());
        benchmark::DoNotOptimize(level_inclination_degrees(body.x(), body.y(), body.z()));
        const auto heading = heading_degrees(body.x(), body.y());
        benchmark::DoNotOptimize(true_heading_degrees(*heading, 1.5));
    }
}
BENCHMARK(BM_Heading);

void BM_SamplePath(benchmark::State& state) {
    Driver driver;
    const CompassSettings settings = daemon_settings();
    std::uint64_t timestamp = 1'700'000'000'000'000;
    for (auto _ : state) benchmark::DoNotOptimize(compute_sample(raw_of(driver.chip.collect()), settings, ++timestamp));
}
BENCHMARK(BM_SamplePath);

// --repeat N: the whole path N times, for callgrind.
int repeat(long count) {
    Driver driver;
    const CompassSettings settings = daemon_settings();
    double sum = 0;
    for (long i = 0; i < count; ++i) sum += compute_sample(raw_of(driver.chip.collect()), settings, static_cast<std::uint64_t>(i)).heading_deg;
    std::printf("%ld samples, mean heading %.3f deg\n", count, count > 0 ? sum / static_cast<double>(count) : 0.0);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc == 3 && std::string_view(argv[1]) == "--repeat") {
        char* end = nullptr;
        const long count = std::strtol(argv[2], &end, 10);
        if (*argv[2] == '\0' || *end != '\0' || count < 0) {
            std::fprintf(stderr, "--repeat needs a count of samples (0 or more), not '%s'\n", argv[2]);
            return 2;
        }
        return repeat(count);
    }
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
