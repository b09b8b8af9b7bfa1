// The accuracy study: how much heading error each calibration method leaves, over a seeded
// population of simulated HMC5883L sensors recorded the way a person would record them.
// Usage: magcald_accuracy_study [sensor_count] [seed]
#include "bench_support.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace magcald;

namespace {

// The study's conditions: a 50 uT field at 72 degrees inclination (horizontal 15.5 uT).
constexpr double kFieldUt = 50.0;
constexpr double kInclinationDeg = 72.0;
constexpr double kGain = 1090.0;
constexpr int kSeedReadingsPerPosition = 20;
constexpr double kSeedSecondTurnErrorDeg = 3.0;  // uniform +-
constexpr int kWholeTurnSamples = 72;
constexpr double kSurfaceTiltDeg = 0.5;   // the surface each face is turned on
constexpr double kOutOfSquareDeg = 0.5;   // faces of the brick itself, for the honest row

using FaceRotations = std::array<Eigen::Quaterniond, 6>;

using bench::random_horizontal;

// One simulated sensor and the imperfections of the session it is calibrated in.
struct Trial {
    sim::SensorModel model;
    std::array<Eigen::Vector3d, 6> surface_tilts;  // world frame, per face
    FaceRotations out_of_square;                   // body frame, per face
    std::array<double, 6> second_turn_error_deg;
};

Trial make_trial(std::uint64_t index, std::uint64_t seed) {
    std::mt19937_64 rng(seed * 1000003ULL + index);
    const sim::SensorErrors errors = sim::random_sensor(sim::RandomSensorSpec{}, rng);
    Trial t{sim::SensorModel(sim::WorldField{kFieldUt, kInclinationDeg}, errors, kGain, rng()), {}, {}, {}};
    std::uniform_real_distribution<double> turn_error(-kSeedSecondTurnErrorDeg, kSeedSecondTurnErrorDeg);
    std::uniform_real_distribution<double> direction(0.0, 2.0 * std::numbers::pi);
    for (std::size_t f = 0; f < 6; ++f) {
        t.surface_tilts[f] = random_horizontal(rng, kSurfaceTiltDeg);
        // A face out of square: the brick rests on it with its named axis off the normal by
        // kOutOfSquareDeg, in a random direction across that axis, always the same for that face.
        const int axis = face_axis(kAllFaces[f]);
        const double a = direction(rng);
        const Eigen::Vector3d across = Eigen::Vector3d::Unit((axis + 1) % 3) * std::cos(a) +
                                       Eigen::Vector3d::Unit((axis + 2) % 3) * std::sin(a);
        t.out_of_square[f] = Eigen::Quaterniond(Eigen::AngleAxisd(kOutOfSquareDeg * std::numbers::pi / 180.0, across));
        t.second_turn_error_deg[f] = turn_error(rng);
    }
    return t;
}

void place(sim::SensorModel& model, const Trial& t, std::size_t face_index, double turn_deg, bool out_of_square) {
    const Face face = kAllFaces[face_index];
    Eigen::Quaterniond q = sim::face_orientation(face_axis(face), face_sign(face), turn_deg, t.surface_tilts[face_index]);
    if (out_of_square) q = q * t.out_of_square[face_index];
    model.set_orientation(q);
}

Samples record_seed(const Trial& t) {
    sim::SensorModel model = t.model;
    Samples samples;
    for (std::size_t f = 0; f < 6; ++f) {
        for (double turn : {0.0, 180.0}) {
            place(model, t, f, turn == 0.0 ? 0.0 : turn + t.second_turn_error_deg[f], false);
            for (int i = 0; i < kSeedReadingsPerPosition; ++i) samples.push_back({model.sample_counts(), kAllFaces[f], turn});
        }
    }
    return samples;
}

Samples record_whole_turns(const Trial& t, bool out_of_square) {
    sim::SensorModel model = t.model;
    Samples samples;
    for (std::size_t f = 0; f < 6; ++f) {
        for (int i = 0; i < kWholeTurnSamples; ++i) {
            place(model, t, f, 360.0 * i / kWholeTurnSamples, out_of_square);
            samples.push_back({model.sample_counts(), kAllFaces[f], std::nullopt});
        }
    }
    return samples;
}

struct Row {
    std::string name;
    std::function<Calibration(const Trial&)> calibrate;
    std::vector<double> calibration_error, with_noise;
    int refused = 0;
    double fit_seconds = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
    const int sensors = argc > 1 ? std::atoi(argv[1]) : 200;
    const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 20261213ULL;
    const auto start = std::chrono::steady_clock::now();

    FitOptions midpoints;  // the paper's offset and no refinement: the six-face geometry alone
    midpoints.six_face_offset = SixFaceOffset::Midpoints;
    midpoints.refine_axis_scales = false;
    std::vector<Row> rows;
    rows.push_back({"uncalibrated", [](const Trial&) { return Calibration{}; }, {}, {}, 0, 0.0});
    rows.push_back({"seed (paper, 0/180 x 20 readings)", [](const Trial& t) { return fit_seed(record_seed(t)); }, {}, {}, 0, 0.0});
    rows.push_back({"six-face, eq. 2.3 midpoint offset",
                    [&](const Trial& t) { return fit_six_face(record_whole_turns(t, false), midpoints); }, {}, {}, 0, 0.0});
    FitOptions no_refine;
    no_refine.refine_axis_scales = false;
    rows.push_back({"six-face, no column-scale refinement",
                    [&](const Trial& t) { return fit_six_face(record_whole_turns(t, false), no_refine); }, {}, {}, 0, 0.0});
    rows.push_back({"six-face (whole turns x 72)", [](const Trial& t) { return fit_six_face(record_whole_turns(t, false)); },
                    {}, {}, 0, 0.0});
    rows.push_back({"six-face, faces 0.5 deg out of square",
                    [](const Trial& t) { return fit_six_face(record_whole_turns(t, true)); }, {}, {}, 0, 0.0});

    for (int i = 0; i < sensors; ++i) {
        const Trial trial = make_trial(static_cast<std::uint64_t>(i), seed);
        for (Row& row : rows) {
            try {
                const auto fit_start = std::chrono::steady_clock::now();
                const Calibration cal = row.calibrate(trial);
                row.fit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - fit_start).count();
                row.calibration_error.push_back(bench::level_heading_rms_error(cal, trial.model, false));
                row.with_noise.push_back(bench::level_heading_rms_error(cal, trial.model, true));
            } catch (const Error& e) {
                ++row.refused;
                std::fprintf(stderr, "sensor %d, %s: refused: %s\n", i, row.name.c_str(), e.what());
            }
        }
    }

    std::printf("Accuracy study: %d simulated HMC5883L sensors (seed %llu), field %.0f uT at %.0f deg inclination\n",
                sensors, static_cast<unsigned long long>(seed), kFieldUt, kInclinationDeg);
    std::printf("errors: 5 %% gain mismatch, 2 deg non-orthogonality, 1 deg mount, 5 %% soft iron, offsets <= 150 counts,\n"
                "2 counts noise; surfaces tilted %.1f deg per face; seed's second position off by up to +-%.0f deg\n\n",
                kSurfaceTiltDeg, kSeedSecondTurnErrorDeg);
    std::printf("RMS heading error over level headings (degrees)\n\n");
    std::printf("| method | calibration error, median | 90th pct | with 2-count noise, median | 90th pct | refused |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (const Row& row : rows)
        std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %d |\n", row.name.c_str(), bench::percentile(row.calibration_error, 0.5),
                    bench::percentile(row.calibration_error, 0.9), bench::percentile(row.with_noise, 0.5), bench::percentile(row.with_noise, 0.9),
                    row.refused);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("\nrun time %.2f s (fits incl. recording: seed %.1f ms, six-face %.1f ms per sensor)\n", total,
                1e3 * rows[1].fit_seconds / sensors, 1e3 * rows[4].fit_seconds / sensors);
    return 0;
}
