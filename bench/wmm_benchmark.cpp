// How long the World Magnetic Model takes: one field evaluation, and parsing the COF file
// (Google Benchmark).
#include "magcald/core/wmm.hpp"
#include "magcald/io/files.hpp"
#include "magcald/io/wmm_file.hpp"

#include <benchmark/benchmark.h>

using namespace magcald;

namespace {

const std::string& cof_text() {
    static const std::string text = io::read_file(magcald::io::source_tree_wmm_file());
    return text;
}

// One evaluate() (field and secular variation), stepping through places so that no two
// calls are the same.
void BM_WmmEvaluate(benchmark::State& state) {
    const WmmModel model = parse_wmm_coefficients(cof_text(), "WMM2025.COF");
    double latitude = -89.0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(evaluate(model, {.latitude_deg = latitude, .longitude_deg = 2.0 * latitude, .altitude_km = 0.1},
                                          2027.5));
        latitude = latitude >= 89.0 ? -89.0 : latitude + 0.37;
    }
}
BENCHMARK(BM_WmmEvaluate);

void BM_WmmParseCoefficients(benchmark::State& state) {
    for (auto _ : state) benchmark::DoNotOptimize(parse_wmm_coefficients(cof_text(), "WMM2025.COF"));
}
BENCHMARK(BM_WmmParseCoefficients);

}  // namespace

BENCHMARK_MAIN();
