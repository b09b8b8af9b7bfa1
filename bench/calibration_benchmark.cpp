// The calibration benchmark: every fit method on every recording protocol over a seeded
// population of simulated HMC5883L sensors at three inclinations, then every method the data
// support on the real recordings (read at run time, never copied into the repository).
// Prints Markdown tables for docs/calibration.md.
//
// Usage: magcald_calibration_benchmark [sensor_count] [seed] [real_data_dir]
// The real-data folder defaults to $MAGCALD_REAL_DATA_DIR, else /work/shared/data/real.
#include "bench_support.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_auto.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <time.h>

using namespace magcald;

namespace {

constexpr double kFieldUt = 50.0;
constexpr double kGain = 1090.0;
constexpr double kDegToRad = std::numbers::pi / 180.0;
// The user's imprecision (MAGCALD_BENCH_IDEAL_USER=1 sets all three to zero, to see each
// method's own floor).
double kTurnErrorDeg = 3.0;       // uniform +-: the second position, and each whole-turn reading
double kSurfaceTiltDeg = 0.5;     // the surface under each face, random direction
double kWobbleDeg = 0.3;          // rms tilt of the brick per whole-turn reading (hand on it)
constexpr int kReadingsPerPosition = 20;    // the paper's protocol: readings averaged at each position
constexpr int kFreeReadings = 600;

double uniform(std::mt19937_64& rng, double half_width) {
    return std::uniform_real_distribution<double>(-half_width, half_width)(rng);
}

using bench::random_horizontal;
using bench::random_orientation;
using bench::small_rotation;

// One simulated sensor and the session it is calibrated in.
struct Trial {
    sim::SensorModel model;
    std::array<Eigen::Vector3d, 6> surface_tilt;
    std::uint64_t session_seed;
};

Trial make_trial(int index, double inclination_deg, std::uint64_t seed) {
    std::mt19937_64 rng(seed * 1000003ULL + static_cast<std::uint64_t>(index));
    const sim::SensorErrors errors = sim::random_sensor(sim::RandomSensorSpec{}, rng);
    Trial t{sim::SensorModel(sim::WorldField{kFieldUt, inclination_deg}, errors, kGain, rng()), {}, rng()};
    for (auto& tilt : t.surface_tilt) tilt = random_horizontal(rng, kSurfaceTiltDeg);
    return t;
}

struct Recording {
    Samples samples;
    std::vector<Eigen::Vector3d> true_body_ut;  // the field each reading saw, for the bound
};

void take(sim::SensorModel& model, Recording& rec, std::optional<Face> face, std::optional<double> turn) {
    rec.samples.push_back({model.sample_counts(), face, turn});
    rec.true_body_ut.push_back(model.body_field_ut());
}

void record_two_positions(const Trial& t, sim::SensorModel& model, Recording& rec, std::mt19937_64& rng) {
    for (std::size_t f = 0; f < 6; ++f) {
        const Face face = kAllFaces[f];
        for (double turn : {0.0, 180.0}) {
            const double actual = turn == 0.0 ? 0.0 : turn + uniform(rng, kTurnErrorDeg);
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), actual, t.surface_tilt[f]));
            for (int i = 0; i < kReadingsPerPosition; ++i) take(model, rec, face, turn);
        }
    }
}

void record_whole_turns(const Trial& t, sim::SensorModel& model, Recording& rec, std::mt19937_64& rng, int per_face) {
    std::normal_distribution<double> wobble(0.0, kWobbleDeg);
    for (std::size_t f = 0; f < 6; ++f) {
        const Face face = kAllFaces[f];
        const double start = uniform(rng, 180.0);
        for (int i = 0; i < per_face; ++i) {
            const double turn = start + 360.0 * i / per_face + uniform(rng, kTurnErrorDeg);
            const Eigen::Quaterniond rest = sim::face_orientation(face_axis(face), face_sign(face), turn, t.surface_tilt[f]);
            model.set_orientation(small_rotation(Eigen::Vector3d(wobble(rng), wobble(rng), 0.0)) * rest);
            take(model, rec, face, std::nullopt);
        }
    }
}

void record_free(sim::SensorModel& model, Recording& rec, std::mt19937_64& rng) {
    for (int i = 0; i < kFreeReadings; ++i) {
        model.set_orientation(random_orientation(rng));
        take(model, rec, std::nullopt, std::nullopt);
    }
}

enum class FaceProtocol { None, TwoPositions, Turns36, Turns300 };

Recording record(const Trial& t, FaceProtocol faces, bool free_rows) {
    sim::SensorModel model = t.model;
    std::mt19937_64 rng(t.session_seed);
    Recording rec;
    if (free_rows) record_free(model, rec, rng);
    if (faces == FaceProtocol::TwoPositions) record_two_positions(t, model, rec, rng);
    if (faces == FaceProtocol::Turns36) record_whole_turns(t, model, rec, rng, 36);
    if (faces == FaceProtocol::Turns300) record_whole_turns(t, model, rec, rng, 300);
    return rec;
}

double noise_sigma_ut(const sim::SensorModel& model) {
    const double counts = std::sqrt(model.errors().noise_counts * model.errors().noise_counts + 1.0 / 12.0);
    return counts * 100.0 / kGain;
}

// The residual rotation E = polar part of M A (the corrected field is E h up to scale): its tilt
// (how far it moves the vertical) and its yaw (about the vertical).
struct ResidualRotation {
    double tilt_deg = 0.0, yaw_deg = 0.0;
};

ResidualRotation residual_rotation(const Calibration& cal, const sim::SensorModel& model) {
    const Eigen::Matrix3d ma = cal.matrix * model.errors().distortion;
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(ma, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d e = svd.matrixU() * svd.matrixV().transpose();
    const Eigen::Vector3d z = e * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d x = e * Eigen::Vector3d::UnitX();
    return {std::acos(std::clamp(z.z(), -1.0, 1.0)) / kDegToRad, std::atan2(x.y(), x.x()) / kDegToRad};
}

struct Row {
    std::string method, protocol;
    CalibrationMethod fit_method;
    FaceProtocol faces;
    bool free_rows;
    std::vector<double> error, bound, expected, tilt, predicted_by_tilt, mount_error;
    int refused = 0;
    std::string first_refusal;
    double seconds = 0.0;
};

std::vector<Row> simulation_rows() {
    return {
        {"seed", "two positions per face", CalibrationMethod::Seed, FaceProtocol::TwoPositions, false, {}, {}, {}, {}, {}, {}, 0, {}, 0},
        {"six-face", "two positions per face", CalibrationMethod::SixFace, FaceProtocol::TwoPositions, false, {}, {}, {}, {}, {}, {}, 0, {}, 0},
        {"six-face", "whole turns x 36", CalibrationMethod::SixFace, FaceProtocol::Turns36, false, {}, {}, {}, {}, {}, {}, 0, {}, 0},
        {"six-face", "whole turns x 300", CalibrationMethod::SixFace, FaceProtocol::Turns300, false, {}, {}, {}, {}, {}, {}, 0, {}, 0},
        {"ellipsoid", "600 free readings", CalibrationMethod::Ellipsoid, FaceProtocol::None, true, {}, {}, {}, {}, {}, {}, 0, {}, 0},
        {"hybrid", "600 free + two positions", CalibrationMethod::Hybrid, FaceProtocol::TwoPositions, true, {}, {}, {}, {}, {}, {}, 0, {}, 0},
        {"hybrid", "600 free + turns x 36", CalibrationMethod::Hybrid, FaceProtocol::Turns36, true, {}, {}, {}, {}, {}, {}, 0, {}, 0},
        {"hybrid", "600 free + turns x 300", CalibrationMethod::Hybrid, FaceProtocol::Turns300, true, {}, {}, {}, {}, {}, {}, 0, {}, 0},
    };
}

// CPU time of this thread: the inclinations run in parallel, so wall time would count the others.
double thread_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void run_trial(Row& row, const Trial& trial, double inclination_deg) {
    const Recording rec = record(trial, row.faces, row.free_rows);
    const double sigma = noise_sigma_ut(trial.model);
    const auto& field = trial.model.field();
    row.bound.push_back(expected_heading_error_deg(rec.true_body_ut, sigma, field.horizontal_ut(), field.vertical_ut()));
    FitOptions options;
    options.expected_inclination_deg = inclination_deg;
    try {
        const double start = thread_cpu_seconds();
        const Calibration cal = fit(row.fit_method, rec.samples, options);
        row.seconds += thread_cpu_seconds() - start;
        row.error.push_back(bench::level_heading_rms_error(cal, trial.model));
        row.expected.push_back(cal.quality.expected_heading_error_deg);
        const ResidualRotation e = residual_rotation(cal, trial.model);
        row.tilt.push_back(e.tilt_deg);
        const double tilt_cost = e.tilt_deg * std::tan(inclination_deg * kDegToRad);
        row.predicted_by_tilt.push_back(std::sqrt(e.yaw_deg * e.yaw_deg + tilt_cost * tilt_cost / 2.0));
        if (row.fit_method == CalibrationMethod::Hybrid) {
            const Eigen::Vector3d truth = mount_rotation_deg(trial.model.errors().distortion.inverse());
            const Eigen::Vector3d found(cal.quality.mount_rotation_deg[0], cal.quality.mount_rotation_deg[1],
                                        cal.quality.mount_rotation_deg[2]);
            row.mount_error.push_back((found - truth).norm());
        }
    } catch (const FitError& e) {
        if (row.refused++ == 0) row.first_refusal = e.what();
    }
}

void print_simulation_table(const std::map<double, std::vector<Row>>& results, int sensors) {
    std::printf("### Simulated sensors: RMS heading error over level headings (degrees)\n\n");
    std::printf("%d sensors per inclination; field %.0f uT; errors as in the accuracy study (5 %% gain mismatch, 2 deg "
                "non-orthogonality, 1 deg mount, 5 %% soft iron, offsets <= 150 counts, 2 counts noise); the user turns "
                "+-%.0f deg off, surfaces tilted %.1f deg, %.1f deg rms wobble during turns. Error: noise-free level "
                "readings through the calibration. Bound: the noise-limited error of a fit that knew every "
                "orientation (fit_quality.hpp). Expected: the fit's own estimate (Quality).\n\n",
                sensors, kFieldUt, kTurnErrorDeg, kSurfaceTiltDeg, kWobbleDeg);
    std::printf("| method | protocol | incl. | median | 95th pct | bound | expected (median) | refused | ms/fit (CPU) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& [inclination, rows] : results)
        for (const Row& row : rows)
            std::printf("| %s | %s | %.0f | %.3f | %.3f | %.3f | %.3f | %d | %.1f |\n", row.method.c_str(),
                        row.protocol.c_str(), inclination, bench::percentile(row.error, 0.5), bench::percentile(row.error, 0.95),
                        bench::percentile(row.bound, 0.5), bench::percentile(row.expected, 0.5), row.refused,
                        row.error.empty() ? 0.0 : 1e3 * row.seconds / static_cast<double>(row.error.size()));
    std::printf("\n### The ellipsoid's blind spot: its residual rotation against the body\n\n");
    std::printf("| incl. | residual tilt e, median (deg) | tan(incl.) | RMS heading error, median | sqrt(yaw^2 + (e tan I)^2 / 2), median |\n");
    std::printf("|---|---|---|---|---|\n");
    for (const auto& [inclination, rows] : results)
        for (const Row& row : rows)
            if (row.fit_method == CalibrationMethod::Ellipsoid)
                std::printf("| %.0f | %.3f | %.2f | %.3f | %.3f |\n", inclination, bench::percentile(row.tilt, 0.5),
                            std::tan(inclination * kDegToRad), bench::percentile(row.error, 0.5),
                            bench::percentile(row.predicted_by_tilt, 0.5));
    std::printf("\n### Hybrid: the mounting rotation it reports against the truth (polar part of A)\n\n");
    std::printf("| protocol | incl. | error median (deg) | 95th pct |\n|---|---|---|---|\n");
    for (const auto& [inclination, rows] : results)
        for (const Row& row : rows)
            if (row.fit_method == CalibrationMethod::Hybrid)
                std::printf("| %s | %.0f | %.3f | %.3f |\n", row.protocol.c_str(), inclination,
                            bench::percentile(row.mount_error, 0.5), bench::percentile(row.mount_error, 0.95));
    for (const auto& [inclination, rows] : results)
        for (const Row& row : rows)
            if (row.refused > 0)
                std::fprintf(stderr, "%s / %s at %.0f deg: %d refused, first: %s\n", row.method.c_str(),
                             row.protocol.c_str(), inclination, row.refused, row.first_refusal.c_str());
}

void print_auto_choices(std::uint64_t seed) {
    std::printf("\n### auto's choice on each protocol (one sensor, 45 deg)\n\n| protocol | chose | reason |\n|---|---|---|\n");
    const Trial trial = make_trial(0, 45.0, seed);
    const std::pair<const char*, std::pair<FaceProtocol, bool>> protocols[] = {
        {"two positions per face", {FaceProtocol::TwoPositions, false}},
        {"whole turns x 36", {FaceProtocol::Turns36, false}},
        {"600 free readings", {FaceProtocol::None, true}},
        {"600 free + turns x 36", {FaceProtocol::Turns36, true}},
    };
    for (const auto& [name, protocol] : protocols) {
        try {
            const AutoFit a = fit_auto(record(trial, protocol.first, protocol.second).samples);
            std::printf("| %s | %s | %s |\n", name, std::string(method_name(a.method)).c_str(), a.reason.c_str());
        } catch (const FitError& e) {
            std::printf("| %s | refused | %s |\n", name, e.what());
        }
    }
}

// Wall time of each fit on 1000 readings of one sensor (45 deg), one thread, the median of
// `repeats` runs: the budget is 20 ms a fit on this machine.
void print_fit_times(std::uint64_t seed, int repeats) {
    std::printf("\n### Fit time on 1000 readings (wall, one thread, median of %d)\n\n| method | readings | median ms | max ms |\n|---|---|---|---|\n",
                repeats);
    const Trial trial = make_trial(1, 45.0, seed);
    sim::SensorModel model = trial.model;
    std::mt19937_64 rng(seed);
    Recording positions, turns, free_rows, both;
    for (int i = 0; i < 4; ++i) record_two_positions(trial, model, positions, rng);  // 4 x 240 = 960
    record_whole_turns(trial, model, turns, rng, 167);  // 1002
    for (int i = 0; i < 1000; ++i) {
        model.set_orientation(random_orientation(rng));
        take(model, free_rows, std::nullopt, std::nullopt);
    }
    for (int i = 0; i < 496; ++i) {
        model.set_orientation(random_orientation(rng));
        take(model, both, std::nullopt, std::nullopt);
    }
    record_whole_turns(trial, model, both, rng, 84);  // 496 + 504
    const std::pair<CalibrationMethod, const Recording*> cases[] = {{CalibrationMethod::Seed, &positions},
                                                                    {CalibrationMethod::SixFace, &turns},
                                                                    {CalibrationMethod::Ellipsoid, &free_rows},
                                                                    {CalibrationMethod::Hybrid, &both}};
    for (const auto& [method, rec] : cases) {
        std::vector<double> ms;
        for (int r = 0; r < repeats; ++r) {
            const auto start = std::chrono::steady_clock::now();
            try {
                (void)fit(method, rec->samples);
            } catch (const FitError& e) {
                std::printf("| %s | %zu | refused: %s | |\n", std::string(method_name(method)).c_str(), rec->samples.size(), e.what());
                break;
            }
            ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
        }
        if (ms.empty()) continue;
        std::printf("| %s | %zu | %.2f | %.2f |\n", std::string(method_name(method)).c_str(), rec->samples.size(),
                    bench::percentile(ms, 0.5), bench::percentile(ms, 1.0));
    }
}

// ---- Real recordings ------------------------------------------------------------------

struct RealRecording {
    std::string name, file, units;
    double gain_lsb_per_gauss;  // so counts * 100 / gain is about uT (the datasheet sensitivity)
    int header_lines, skip_rows;
    std::string published_source;
    // The published calibration as corrected = a (raw - b); empty a: none to compare.
    std::function<bool(const std::string& dir, Eigen::Matrix3d& a, Eigen::Vector3d& b)> published;
};

std::vector<Eigen::Vector3d> read_xyz(const std::string& path, int header_lines, int skip_rows) {
    std::ifstream in(path);
    std::vector<Eigen::Vector3d> rows;
    std::string line;
    for (int i = 0; i < header_lines && std::getline(in, line); ++i) {
    }
    int index = 0;
    while (std::getline(in, line)) {
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream fields(line);
        Eigen::Vector3d v;
        if (!(fields >> v.x() >> v.y() >> v.z())) continue;
        if (index++ >= skip_rows) rows.push_back(v);
    }
    return rows;
}

bool fixed(Eigen::Matrix3d& a, Eigen::Vector3d& b, const Eigen::Matrix3d& a_value, const Eigen::Vector3d& b_value) {
    a = a_value;
    b = b_value;
    return true;
}

// The published numbers, quoted from each recording's SOURCE.md (Magneto results for the
// jremington files, the README of nliaudat/magnetometer_calibration); the MIT-licensed QMC5883L
// result is read from its file, calibrated = A raw + B, i.e. a = A, b = -A^-1 B.
std::vector<RealRecording> real_recordings() {
    std::vector<RealRecording> list;
    list.push_back({"hmc5883l-windvane-nliaudat", "mag_out_sample.txt", "uT", 100.0, 0, 0,
                    "README ellipsoid fit (calibrate.py)", [](const std::string&, Eigen::Matrix3d& a, Eigen::Vector3d& b) {
                        Eigen::Matrix3d s;
                        s << 0.5823136909144911, 0.007124620314368133, -0.024442807568982334, 0.00712462031436818,
                            0.5906868599676302, 0.005356720947343228, -0.024442807568982372, 0.005356720947343263,
                            0.7210550285247264;
                        return fixed(a, b, s, Eigen::Vector3d(41.45884154873271, -87.79628696573607, 569.4171225039286));
                    }});
    list.push_back({"icm20948-jremington", "icm_20948_cal_mag.csv", "counts", 100.0 / 0.15, 0, 0,
                    "Magneto 1.4 (cal_mag_1.lis)", [](const std::string&, Eigen::Matrix3d& a, Eigen::Vector3d& b) {
                        Eigen::Matrix3d m;
                        m << 1.12823, -0.01142, 0.00980, -0.01142, 1.09539, 0.00927, 0.00980, 0.00927, 1.10625;
                        return fixed(a, b, m, Eigen::Vector3d(-156.70, -52.79, -141.07));
                    }});
    list.push_back({"lsm9ds1-jremington", "cal_m.csv", "counts", 100.0 / 0.014, 0, 0,
                    "Magneto (magneto_calibration_results)", [](const std::string&, Eigen::Matrix3d& a, Eigen::Vector3d& b) {
                        Eigen::Matrix3d m;
                        m << 1.04492, 0.03452, -0.01714, 0.03452, 1.05168, 0.00644, -0.01714, 0.00644, 1.07005;
                        return fixed(a, b, m, Eigen::Vector3d(-922.31, 2199.41, 373.17));
                    }});
    list.push_back({"qmc5883l-tomisuarez2", "filtered_raw_data.csv", "counts", 12000.0, 3, 3000,
                    "Dorveaux iteration (paramters_mag.csv)", [](const std::string& dir, Eigen::Matrix3d& a, Eigen::Vector3d& b) {
                        std::ifstream in(dir + "/paramters_mag.csv");
                        std::vector<double> v;
                        for (double x; in >> x;) v.push_back(x);
                        if (v.size() != 12) return false;
                        a << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
                        b = -a.inverse() * Eigen::Vector3d(v[9], v[10], v[11]);
                        return true;
                    }});
    return list;
}

double spread_percent(const std::vector<Eigen::Vector3d>& rows, const std::vector<bool>& use,
                      const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& correct) {
    double sum = 0.0, sum_sq = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        if (!use.empty() && !use[i]) continue;
        const double f = correct(rows[i]).norm();
        sum += f;
        sum_sq += f * f;
        ++n;
    }
    const double mean = sum / n;
    return 100.0 * std::sqrt(std::max(sum_sq / n - mean * mean, 0.0)) / mean;
}

void run_real(const std::string& root) {
    std::printf("\n### Real recordings: spread of the corrected field strength (std / mean, %%)\n\n");
    std::printf("Read at run time from %s (not in the repository). \"all rows\": every row; \"kept rows\": the rows "
                "the ellipsoid kept (it rejects outliers beyond 5 sigma), the published calibration applied to the "
                "same rows.\n\n",
                root.c_str());
    std::printf("| recording | rows | ellipsoid, all rows | published, all rows | ellipsoid, kept rows | published, kept rows | "
                "rejected | coverage | expected heading error | auto | published by |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const RealRecording& r : real_recordings()) {
        const std::string dir = root + "/" + r.name;
        const std::vector<Eigen::Vector3d> raw = read_xyz(dir + "/" + r.file, r.header_lines, r.skip_rows);
        if (raw.empty()) {
            std::printf("| %s | not found | | | | | | | | | |\n", r.name.c_str());
            continue;
        }
        Eigen::Matrix3d pa;
        Eigen::Vector3d pb;
        const bool have_published = r.published(dir, pa, pb);
        const auto published = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return pa * (x - pb); };
        const double published_all = have_published ? spread_percent(raw, {}, published) : NAN;
        Samples samples;
        for (const auto& v : raw) samples.push_back({v, std::nullopt, std::nullopt});
        FitOptions options;
        options.gain_lsb_per_gauss = r.gain_lsb_per_gauss;
        std::string auto_choice;
        try {
            auto_choice = std::string(method_name(fit_auto(samples, options).method));
        } catch (const FitError&) {
            auto_choice = "refused";
        }
        try {
            const Calibration cal = fit_ellipsoid(samples, options);
            // The same fit's inliers (fit_ellipsoid keeps them to itself).
            const double to_ut = 100.0 / r.gain_lsb_per_gauss;
            std::vector<Eigen::Vector3d> points;
            for (const auto& v : raw) points.push_back(v * to_ut);
            const std::vector<bool> kept = fit_ellipsoid_shape(points, to_ut / std::sqrt(12.0), options).inlier;
            const auto ours = [&](const Eigen::Vector3d& x) { return apply_calibration(cal, x * to_ut); };
            std::printf("| %s | %zu | %.4f | %.4f | %.4f | %.4f | %d | %.0f %% | %.3f deg | %s | %s |\n", r.name.c_str(),
                        raw.size(), spread_percent(raw, {}, ours), published_all, spread_percent(raw, kept, ours),
                        have_published ? spread_percent(raw, kept, published) : NAN, cal.quality.rejected_count,
                        cal.quality.coverage_percent, cal.quality.expected_heading_error_deg, auto_choice.c_str(),
                        r.published_source.c_str());
        } catch (const FitError& e) {
            std::printf("| %s | %zu | **refused**: %s | %.4f | - | - | - | - | - | %s | %s |\n", r.name.c_str(), raw.size(),
                        e.what(), published_all, auto_choice.c_str(), r.published_source.c_str());
        }
    }
}

}  // namespace

int main(int argc, char** argv) {
    const int sensors = argc > 1 ? std::atoi(argv[1]) : 200;
    const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 20261214ULL;
    const char* env_dir = std::getenv("MAGCALD_REAL_DATA_DIR");
    const std::string real_dir = argc > 3 ? argv[3] : env_dir ? env_dir : "/work/shared/data/real";
    const auto start = std::chrono::steady_clock::now();
    if (const char* ideal = std::getenv("MAGCALD_BENCH_IDEAL_USER"); ideal && std::string(ideal) == "1")
        kTurnErrorDeg = kSurfaceTiltDeg = kWobbleDeg = 0.0;
    if (const char* v = std::getenv("MAGCALD_BENCH_TURN_ERROR")) kTurnErrorDeg = std::atof(v);
    if (const char* v = std::getenv("MAGCALD_BENCH_TILT")) kSurfaceTiltDeg = std::atof(v);
    if (const char* v = std::getenv("MAGCALD_BENCH_WOBBLE")) kWobbleDeg = std::atof(v);

    // One thread per inclination; each draws its sensors from the seed alone, so the result
    // does not depend on the scheduling.
    std::map<double, std::vector<Row>> results;
    for (double inclination : {10.0, 45.0, 72.0}) results[inclination] = simulation_rows();
    std::vector<std::thread> workers;
    for (auto& [inclination, rows] : results)
        workers.emplace_back([&rows, inclination = inclination, sensors, seed] {
            for (int i = 0; i < sensors; ++i) {
                const Trial trial = make_trial(i, inclination, seed);
                for (Row& row : rows) run_trial(row, trial, inclination);
            }
        });
    for (auto& w : workers) w.join();
    print_simulation_table(results, sensors);
    print_auto_choices(seed);
    print_fit_times(seed, 21);
    run_real(real_dir);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("\nseed %llu, run time %.1f s\n", static_cast<unsigned long long>(seed), total);
    return 0;
}
