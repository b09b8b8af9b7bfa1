// How long the fits take on a typical recording (Google Benchmark).
#include "magcald/core/fit.hpp"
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
BENCHMARK(BM_FitSeed)->Arg(2)->Arg(40);

void BM_FitSixFaceWholeTurns(benchmark::State& state) {
    const Samples samples = record(true, static_cast<int>(state.range(0)));
    for (auto _ : state) benchmark::DoNotOptimize(fit_six_face(samples));
    state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitSixFaceWholeTurns)->Arg(36)->Arg(72)->Arg(360);

}  // namespace

BENCHMARK_MAIN();
