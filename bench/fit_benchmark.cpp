// How long the fits take on a typical recording (Google Benchmark).
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_auto.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_hybrid.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <benchmark/benchmark.h>

#include <random>

using namespace magcald;

namespace {

sim::SensorModel make_model() {
    std::mt19937_64 rng(1);
    return sim::SensorModel(sim::WorldField{50.0, 72.0}, sim::random_sensor(sim::RandomSensorSpec{}, rng), 1090.0, 1);
}

Samples record(bool whole_turns, int per_face) {
    sim::SensorModel model = make_model();
    Samples samples;
    for (Face face : kAllFaces)
        for (int i = 0; i < per_face; ++i) {
            const double turn = whole_turns ? 360.0 * i / per_face : (i % 2) * 180.0;
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
            samples.push_back({model.sample_counts(), face, whole_turns ? std::nullopt : std::optional<double>(turn)});
        }
    return samples;
}

void BM_FitSeed(benchmark::State& state) {
    const Samples samples = record(false, static_cast<int>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(fit_seed(samples));
    state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitSeed)->Arg(2)->Arg(40)->Arg(167);  // 167 a face: 1002 readings

void BM_FitSixFaceWholeTurns(benchmark::State& state) {
    const Samples samples = record(true, static_cast<int>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(fit_six_face(samples));
    state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitSixFaceWholeTurns)->Arg(36)->Arg(72)->Arg(167)->Arg(360);

// Readings at random orientations (a hand turning the sensor every way).
Samples record_free(int count) {
    sim::SensorModel model = make_model();
    std::mt19937_64 rng(2);
    std::normal_distribution<double> normal(0.0, 1.0);
    Samples samples;
    for (int i = 0; i < count; ++i) {
        model.set_orientation(Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
        samples.push_back({model.sample_counts(), std::nullopt, std::nullopt});
    }
    return samples;
}

// 1000 readings: free rows plus face rows (whole turns of `per_face`, or two positions).
Samples record_mixed(bool whole_turns, int per_face) {
    Samples faces = record(whole_turns, per_face);
    Samples samples = record_free(1000 - static_cast<int>(faces.size()));
    samples.insert(samples.end(), faces.begin(), faces.end());
    return samples;
}

void BM_FitEllipsoid(benchmark::State& state) {
    const Samples samples = record_free(static_cast<int>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(fit_ellipsoid(samples));
    state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitEllipsoid)->Arg(300)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_FitHybridWholeTurns(benchmark::State& state) {
    const Samples samples = record_mixed(true, 100);  // 400 free + 6 x 100
    for (auto _ : state) benchmark::DoNotOptimize(fit_hybrid(samples));
    state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitHybridWholeTurns)->Unit(benchmark::kMillisecond);

void BM_FitHybridTwoPositions(benchmark::State& state) {
    const Samples samples = record_mixed(false, 40);  // 760 free + 6 x 2 x 20
    for (auto _ : state) benchmark::DoNotOptimize(fit_hybrid(samples));
    state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitHybridTwoPositions)->Unit(benchmark::kMillisecond);

void BM_FitAuto(benchmark::State& state) {
    const Samples samples = record_mixed(true, 100);
    for (auto _ : state) benchmark::DoNotOptimize(fit_auto(samples));
    state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitAuto)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
