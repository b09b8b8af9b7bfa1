// The estimate study: does the expected heading error a calibration reports tell the truth
// when the person calibrating was sloppy? Seeded simulated sensors are recorded with one
// mistake each (the list: half-turns off by up to 30 degrees, tips, a brick moved near
// steel, a magnet near one face, a pair of faces swapped), fitted as `magcald calibrate` fits
// them (the place's field known, as from the World Magnetic Model), and the estimate is set
// against the true RMS heading error over level headings.
//
// A run is told the truth when its fit refuses the data, or the estimate is at least half the
// true error. The estimate is useful when the median of estimate / true error is at most 3.
//
// Usage: magcald_estimate_study [runs_per_scenario] [seed] [inclination_deg]
#include "bench_support.hpp"
#include "magcald/cli/calibrate_report.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

using namespace magcald;

namespace {

constexpr double kFieldUt = 50.0;
double kInclinationDeg = 65.0;  // argv[3] sets another
constexpr double kGain = 1090.0;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr int kReadingsPerPosition = 20;  // the seed's two positions, as calibrate takes them
constexpr int kTurnReadings = 300;        // a whole turn of about 4 s at 75 Hz
constexpr int kFreeReadings = 600;
constexpr double kMaxTurnTiltUt = 3.0;    // calibrate's tilt limit (CalibrateOptions::max_turn_tilt_ut)

double uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

using bench::random_direction;

Eigen::Quaterniond rotation_deg(const Eigen::Vector3d& axis, double degrees) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(degrees * kDegToRad, axis.normalized()));
}

using bench::random_orientation;

// The person's mistakes, one scenario's worth.
struct Mistakes {
    std::array<double, 6> second_position_error_deg{};  // seed: the half-turn made 180 + this
    std::array<double, 6> tip_deg{};                     // a tip during part of each face's turn
    double rock_deg = 0.0;     // every reading of a turn tipped at random, up to this, about a random level axis
    double wobble_deg = 0.0;   // a hand's slow wobble through each turn: this amplitude at 0.5-1.5 Hz
    std::array<Eigen::Vector3d, 6> stray_ut{};           // a world-frame field added while on a face
    std::optional<int> swapped_axis;                     // that axis's two faces recorded under each other's label
};

struct Session {
    sim::SensorModel model;  // the true sensor, untouched by the session
    Mistakes mistakes;
    std::uint64_t seed;
};

// The sensor on face f: the Earth's field plus any stray field near that face.
sim::StrayFieldSensor model_on_face(const Session& s, std::size_t f) {
    if (s.mistakes.stray_ut[f].isZero()) return {s.model};
    return sim::with_stray_field(s.model, s.mistakes.stray_ut[f], s.seed + f);
}

Face label_of(const Session& s, Face face) {
    if (!s.mistakes.swapped_axis || face_axis(face) != *s.mistakes.swapped_axis) return face;
    return kAllFaces[static_cast<std::size_t>(face) ^ 1U];
}

// The sensor put down with `face` up, turned by `turn_deg`, perhaps tipped.
void place(sim::StrayFieldSensor& on, Face face, double turn_deg, const Eigen::Quaterniond& tip = Eigen::Quaterniond::Identity()) {
    on.model.set_orientation(on.world_turn * tip * sim::face_orientation(face_axis(face), face_sign(face), turn_deg));
}

Samples record_seed(const Session& s) {
    Samples samples;
    for (std::size_t f = 0; f < 6; ++f) {
        sim::StrayFieldSensor on = model_on_face(s, f);
        const Face face = kAllFaces[f];
        for (double turn : {0.0, 180.0}) {
            place(on, face, turn == 0.0 ? 0.0 : turn + s.mistakes.second_position_error_deg[f]);
            for (int i = 0; i < kReadingsPerPosition; ++i)
                samples.push_back({on.model.sample_counts(), label_of(s, face), turn});
        }
    }
    return samples;
}

// One whole turn of face f with a tip of tip_deg over a fifth of it about a random level axis.
// Calibrate refuses a turn whose face-axis reading wanders more than its tilt limit; the
// person then turns that face again, without the tip.
Samples record_turn(const Session& s, std::size_t f, std::mt19937_64& rng) {
    const Face face = kAllFaces[f];
    const int axis = face_axis(face);
    sim::StrayFieldSensor on = model_on_face(s, f);
    const double tip = s.mistakes.tip_deg[f];
    const double tip_start = uniform(rng, 0.0, 0.8);
    const double tip_direction = uniform(rng, 0.0, 2.0 * std::numbers::pi);
    const Eigen::Vector3d tip_axis(std::cos(tip_direction), std::sin(tip_direction), 0.0);
    const double start = uniform(rng, 0.0, 360.0);
    const double wobble_hz = uniform(rng, 0.5, 1.5), wobble_phase = uniform(rng, 0.0, 2.0 * std::numbers::pi);
    const double wobble_direction = uniform(rng, 0.0, 2.0 * std::numbers::pi);
    Samples turn;
    double level_reading = NAN;
    bool wandered = false;
    for (int i = 0; i < kTurnReadings; ++i) {
        const double share = static_cast<double>(i) / kTurnReadings;
        const bool tipped = tip > 0.0 && share >= tip_start && share < tip_start + 0.2;
        Eigen::Quaterniond tilt = tipped ? rotation_deg(tip_axis, tip) : Eigen::Quaterniond::Identity();
        if (s.mistakes.rock_deg > 0.0) {
            const double direction = uniform(rng, 0.0, 2.0 * std::numbers::pi);
            tilt = rotation_deg({std::cos(direction), std::sin(direction), 0.0}, uniform(rng, 0.0, s.mistakes.rock_deg)) * tilt;
        }
        if (s.mistakes.wobble_deg > 0.0) {
            // 300 readings are about 4 s at 75 Hz
            const double t = share * 4.0;
            const double angle = s.mistakes.wobble_deg * std::sin(2.0 * std::numbers::pi * wobble_hz * t + wobble_phase);
            tilt = rotation_deg({std::cos(wobble_direction), std::sin(wobble_direction), 0.0}, angle) * tilt;
        }
        place(on, face, start + 360.0 * share, tilt);
        const double along = on.model.body_field_ut()[axis];
        if (std::isnan(level_reading)) level_reading = along;
        wandered = wandered || std::abs(along - level_reading) > kMaxTurnTiltUt;
        turn.push_back({on.model.sample_counts(), label_of(s, face), std::nullopt});
    }
    if (!wandered) return turn;
    // The person turns that face again, more carefully: without the tip, with half the rocking.
    Session again = s;
    again.mistakes.tip_deg[f] = 0.0;
    again.mistakes.rock_deg /= 2.0;
    again.mistakes.wobble_deg /= 2.0;
    return record_turn(again, f, rng);
}

Samples record_turns(const Session& s, bool free_rows) {
    std::mt19937_64 rng(s.seed);
    Samples samples;
    if (free_rows) {
        sim::SensorModel m = s.model;
        for (int i = 0; i < kFreeReadings; ++i) {
            m.set_orientation(random_orientation(rng));
            samples.push_back({m.sample_counts(), std::nullopt, std::nullopt});
        }
    }
    for (std::size_t f = 0; f < 6; ++f) {
        const Samples turn = record_turn(s, f, rng);
        samples.insert(samples.end(), turn.begin(), turn.end());
    }
    return samples;
}

constexpr const char* kSwapped = "a pair of faces swapped";

struct Scenario {
    std::string name;
    CalibrationMethod method;
    std::function<void(Mistakes&, std::mt19937_64&)> mistake;
};

struct Tally {
    int runs = 0, refused = 0, truthful = 0, redo = 0;
    std::vector<double> ratio, truth, estimate, uncertainty, distortion, faces;
    void add(const Tally& t) {
        runs += t.runs, refused += t.refused, truthful += t.truthful, redo += t.redo;
        ratio.insert(ratio.end(), t.ratio.begin(), t.ratio.end());
        truth.insert(truth.end(), t.truth.begin(), t.truth.end());
        estimate.insert(estimate.end(), t.estimate.begin(), t.estimate.end());
    }
};

void one_face(std::array<double, 6>& values, std::mt19937_64& rng, double lo, double hi) {
    values[std::uniform_int_distribution<std::size_t>(0, 5)(rng)] = uniform(rng, lo, hi) * (rng() % 2 ? 1.0 : -1.0);
}

std::vector<Scenario> scenarios() {
    const auto careful = [](Mistakes&, std::mt19937_64&) {};
    const auto half_turns = [](Mistakes& m, std::mt19937_64& rng) {
        for (double& e : m.second_position_error_deg) e = uniform(rng, -30.0, 30.0);
    };
    const auto one_half_turn = [](Mistakes& m, std::mt19937_64& rng) { one_face(m.second_position_error_deg, rng, 5.0, 30.0); };
    const auto tips = [](Mistakes& m, std::mt19937_64& rng) {
        for (double& t : m.tip_deg) t = uniform(rng, 0.0, 15.0);
    };
    const auto rocking = [](Mistakes& m, std::mt19937_64& rng) { m.rock_deg = uniform(rng, 2.0, 6.0); };
    const auto wobble = [](Mistakes& m, std::mt19937_64& rng) { m.wobble_deg = uniform(rng, 1.0, 5.0); };
    const auto steel = [](Mistakes& m, std::mt19937_64& rng) {
        const Eigen::Vector3d stray = random_direction(rng) * uniform(rng, 0.02, 0.15) * kFieldUt;
        m.stray_ut[2] = m.stray_ut[3] = stray;  // the +y and -y faces
    };
    const auto magnet = [](Mistakes& m, std::mt19937_64& rng) {
        m.stray_ut[std::uniform_int_distribution<std::size_t>(0, 5)(rng)] =
            random_direction(rng) * uniform(rng, 0.02, 0.2) * kFieldUt;
    };
    const auto swapped = [](Mistakes& m, std::mt19937_64& rng) {
        m.swapped_axis = std::uniform_int_distribution<int>(0, 2)(rng);
    };
    std::vector<Scenario> list;
    list.push_back({"careful", CalibrationMethod::Seed, careful});
    list.push_back({"half-turns off by up to 30 deg", CalibrationMethod::Seed, half_turns});
    list.push_back({"one half-turn off by 5-30 deg", CalibrationMethod::Seed, one_half_turn});
    list.push_back({"brick near steel for +-y (2-15 %)", CalibrationMethod::Seed, steel});
    list.push_back({"magnet near one face (2-20 %)", CalibrationMethod::Seed, magnet});
    for (CalibrationMethod method : {CalibrationMethod::SixFace, CalibrationMethod::Hybrid}) {
        list.push_back({"careful", method, careful});
        list.push_back({"tips up to 15 deg", method, tips});
        list.push_back({"rocking: every reading tipped up to 2-6 deg", method, rocking});
        list.push_back({"a hand's wobble of 1-5 deg at 0.5-1.5 Hz", method, wobble});
        list.push_back({"brick near steel for +-y (2-15 %)", method, steel});
        list.push_back({"magnet near one face (2-20 %)", method, magnet});
        list.push_back({kSwapped, method, swapped});
    }
    return list;
}

Tally run_scenario(const Scenario& scenario, int runs, std::uint64_t seed) {
    Tally tally;
    for (int i = 0; i < runs; ++i) {
        std::mt19937_64 rng(seed * 1000003ULL + static_cast<std::uint64_t>(i));
        const sim::SensorErrors errors = sim::random_sensor(sim::RandomSensorSpec{}, rng);
        Session s{sim::SensorModel(sim::WorldField{kFieldUt, kInclinationDeg}, errors, kGain, rng()), {}, rng()};
        scenario.mistake(s.mistakes, rng);
        const bool seed_method = scenario.method == CalibrationMethod::Seed;
        const Samples samples = seed_method ? record_seed(s) : record_turns(s, scenario.method == CalibrationMethod::Hybrid);
        FitOptions options;
        options.expected_field_ut = kFieldUt;
        options.expected_inclination_deg = kInclinationDeg;
        ++tally.runs;
        try {
            const Calibration cal = fit(scenario.method, samples, options);
            const cli::Verdict verdict = cli::judge_calibration(cal);
            const double truth = bench::level_heading_rms_error(cal, s.model);
            const double estimate = verdict.predicted_heading_rms_deg;
            tally.truth.push_back(truth);
            tally.estimate.push_back(estimate);
            tally.uncertainty.push_back(cal.quality.estimate_parts.uncertainty_deg);
            tally.distortion.push_back(cal.quality.estimate_parts.distortion_deg);
            tally.faces.push_back(cal.quality.estimate_parts.faces_deg);
            tally.ratio.push_back(estimate / std::max(truth, 1e-6));
            if (estimate >= 0.5 * truth) ++tally.truthful;
            if (verdict.level == cli::Verdict::Level::Redo) ++tally.redo;
        } catch (const Error&) {
            ++tally.refused;
            ++tally.truthful;
        }
    }
    return tally;
}

void print_row(const std::string& method, const std::string& name, const Tally& t) {
    std::printf("| %s | %s | %d | %d | %.2f | %.2f | %.2f (%.2f, %.2f, %.2f) | %d | %.0f %% | %.2f |\n", method.c_str(),
                name.c_str(), t.runs, t.refused, bench::percentile(t.truth, 0.5), bench::percentile(t.truth, 0.9),
                bench::percentile(t.estimate, 0.5), bench::percentile(t.uncertainty, 0.5), bench::percentile(t.distortion, 0.5),
                bench::percentile(t.faces, 0.5), t.redo, 100.0 * t.truthful / std::max(t.runs, 1), bench::percentile(t.ratio, 0.5));
}

}  // namespace

int main(int argc, char** argv) {
    const int runs = argc > 1 ? std::atoi(argv[1]) : 100;
    const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 20261218ULL;
    if (argc > 3) kInclinationDeg = std::atof(argv[3]);
    const auto start = std::chrono::steady_clock::now();
    std::printf("Estimate study: %d runs per scenario (seed %llu), field %.0f uT at %.0f deg inclination, known to the fit\n\n",
                runs, static_cast<unsigned long long>(seed), kFieldUt, kInclinationDeg);
    std::printf("| method | mistake | runs | refused | true error, median | 90th pct | estimate, median (its parts: uncertainty, strength spread, faces) | REDO | "
                "estimate >= half the true error | median estimate / true |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    Tally sloppy, unmirrored;
    std::uint64_t scenario_seed = seed;
    for (const Scenario& scenario : scenarios()) {
        const Tally t = run_scenario(scenario, runs, scenario_seed++);
        print_row(std::string(method_name(scenario.method)), scenario.name, t);
        if (scenario.name != "careful") sloppy.add(t);
        if (scenario.name != "careful" && scenario.name != kSwapped) unmirrored.add(t);
    }
    std::printf("\nSloppy runs in all: %d; told the truth (refused, or estimate >= half the true error) in %.1f %%; "
                "median estimate / true error %.2f\n",
                sloppy.runs, 100.0 * sloppy.truthful / std::max(sloppy.runs, 1), bench::percentile(sloppy.ratio, 0.5));
    std::printf("Without the swapped faces (whose estimate is the mirror's error): told the truth in %.1f %%; median "
                "estimate / true error %.2f\n",
                100.0 * unmirrored.truthful / std::max(unmirrored.runs, 1), bench::percentile(unmirrored.ratio, 0.5));
    std::printf("run time %.1f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    return 0;
}
