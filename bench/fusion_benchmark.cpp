// The fusion benchmark: the heading of a moving body (a rolling boat, a turning car, a walking
// hand, a boat passing a magnetic disturbance) from an MPU6050-like gyroscope and accelerometer
// and a calibrated magnetometer, for each estimator side by side on the same seeded data:
//   - the accelerometer-only tilt compensation the daemon uses without a gyroscope (its tilt
//     monitor and tilt_compensated_heading);
//   - x-io Fusion itself (the vendored C library, called directly as its Advanced example does:
//     FusionBias then FusionAhrs) with the settings its README recommends;
//   - the same without magnetic rejection (what the disturbance does to a filter that trusts it);
//   - magcald's AttitudeFilter with its defaults, told of the field's departure from the
//     expected one as the daemon tells it; and the Mahony candidate through the same wrapper.
// Prints Markdown tables (a program, not a test).
//
// Usage: magcald_fusion_benchmark [runs=50] [seconds=90] [seed=1]
//        magcald_fusion_benchmark --cost [seconds=90] [seed=1]   (the update's cost alone)
#include "bench_support.hpp"
#include "magcald/core/attitude_filter.hpp"
#include "magcald/core/disturbance.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/tilt_monitor.hpp"
#include "magcald/sim/motion_scenario.hpp"

extern "C" {
#include "Fusion/Fusion.h"
}

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

using namespace magcald;

namespace {

constexpr double kRateHz = 100.0;
constexpr double kDt = 1.0 / kRateHz;
constexpr double kFieldUt = 50.0;
constexpr double kInclinationDeg = 65.0;
constexpr double kGyroRangeDps = 500.0;
constexpr double kSettleSkipS = 15.0;  // the rest and the filters' start-up are not scored
constexpr double kDeg = std::numbers::pi / 180.0;

// The sensors, per run (fusion.md section 1; tilt.md section 2), after calibration:
//   gyroscope: a bias of up to +-3 deg/s per axis left after start-up (the filter must learn it),
//     drifting by up to 0.02 deg/s over the run (temperature), scale +-1 %, white noise
//     0.005 deg/s/sqrt(Hz) over a 42 Hz filter, 16.4..131 LSB per deg/s (65.5 at +-500);
//   accelerometer: 3.3 mg of noise a sample, a residual calibration error of 0.2 degrees;
//   magnetometer: 0.2 uT of noise, a residual calibration error of 0.3 degrees.
struct SensorErrors {
    Eigen::Vector3d gyro_bias_dps;
    Eigen::Vector3d gyro_drift_dps;  // over the whole run, linear
    Eigen::Vector3d gyro_scale;
    Eigen::Quaterniond accel_residual;
    Eigen::Quaterniond mag_residual;
};

// MAGCALD_BENCH_BIAS_SCALE: the left-over bias's size against the default (0: none).
double bias_scale() {
    const char* text = std::getenv("MAGCALD_BENCH_BIAS_SCALE");
    return text ? std::atof(text) : 1.0;
}

SensorErrors random_errors(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    SensorErrors e;
    for (int a = 0; a < 3; ++a) {
        e.gyro_bias_dps[a] = bias_scale() * 3.0 * unit(rng);
        e.gyro_drift_dps[a] = 0.02 * unit(rng);
        e.gyro_scale[a] = 1.0 + 0.01 * unit(rng);
    }
    e.accel_residual = bench::small_rotation(bench::random_direction(rng) * 0.2);
    e.mag_residual = bench::small_rotation(bench::random_direction(rng) * 0.3);
    return e;
}

// One instant of the recording every estimator sees, and the truth it is scored against.
struct Frame {
    double seconds = 0;
    ImuSample imu;
    sim::ScenarioTruth truth;
};

Eigen::Vector3d world_field() {
    const double i = kInclinationDeg * kDeg;
    return Eigen::Vector3d(kFieldUt * std::cos(i), 0.0, -kFieldUt * std::sin(i));  // NWU: north, down
}

std::vector<Frame> record(sim::ScenarioKind kind, std::uint64_t seed, double seconds) {
    std::mt19937_64 rng(seed * 7919 + static_cast<std::uint64_t>(kind));
    const SensorErrors errors = random_errors(rng);
    const sim::MotionScenario scenario(kind, seed, kFieldUt);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double gyro_noise = 0.005 * std::sqrt(42.0 * std::numbers::pi / 2.0);
    const double lsb_per_dps = 65.5;
    const Eigen::Vector3d field = world_field();
    std::vector<Frame> frames;
    const auto n = static_cast<std::size_t>(seconds * kRateHz);
    frames.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
        Frame f;
        f.seconds = static_cast<double>(k) * kDt;
        f.truth = scenario.at(f.seconds);
        const Eigen::Matrix3d to_body = f.truth.body_to_world.conjugate().toRotationMatrix();
        Eigen::Vector3d gyro = f.truth.angular_rate_body_dps.cwiseProduct(errors.gyro_scale) + errors.gyro_bias_dps +
                               errors.gyro_drift_dps * (f.seconds / seconds);
        for (int a = 0; a < 3; ++a) gyro[a] = std::round((gyro[a] + gyro_noise * normal(rng)) * lsb_per_dps) / lsb_per_dps;
        const Eigen::Vector3d force = to_body * (Eigen::Vector3d::UnitZ() + f.truth.linear_acceleration_world_g);
        const Eigen::Vector3d mag = to_body * (field + f.truth.field_disturbance_world);
        f.imu.gyro_dps = gyro;
        f.imu.specific_force_g = errors.accel_residual * force + 0.0033 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
        f.imu.field = errors.mag_residual * mag + 0.2 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
        frames.push_back(f);
    }
    return frames;
}

// What an estimator gives at one instant (NaN where it gives nothing).
struct Estimate {
    double heading_deg = NAN;
    Eigen::Vector3d up_body = Eigen::Vector3d::Constant(NAN);  // the vertical it believes, body frame
    double rate_of_turn_dps = NAN;
};

class Estimator {
public:
    virtual ~Estimator() = default;
    virtual Estimate update(const Frame& frame) = 0;
};

Eigen::Vector3d up_of(const Eigen::Quaterniond& body_to_world) {
    return body_to_world.conjugate() * Eigen::Vector3d::UnitZ();
}

// The daemon without a gyroscope: the tilt monitor's steady vertical, then the tilt-compensated heading.
class AccelOnly final : public Estimator {
public:
    Estimate update(const Frame& frame) override {
        const auto usec = static_cast<std::uint64_t>(std::llround(frame.seconds * 1e6));
        monitor_.observe(usec, frame.imu.specific_force_g);
        Estimate e;
        if (const std::optional<Eigen::Vector3d> g = monitor_.gravity()) {
            e.up_body = g->normalized();
            if (const std::optional<double> h = tilt_compensated_heading(*frame.imu.field, *g).heading_deg)
                e.heading_deg = *h;
        }
        return e;
    }

private:
    TiltMonitor monitor_;
};

Eigen::Quaterniond to_eigen(const FusionQuaternion& q) {
    return Eigen::Quaterniond(q.element.w, q.element.x, q.element.y, q.element.z);
}
FusionVector to_fusion(const Eigen::Vector3d& v) {
    return FusionVector{.axis = {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())}};
}
double heading_of(const Eigen::Quaterniond& body_to_world) {
    const Eigen::Vector3d x = body_to_world * Eigen::Vector3d::UnitX();
    const double heading = std::fmod(-std::atan2(x.y(), x.x()) / kDeg + 360.0, 360.0);  // NWU: clockwise is toward -y
    return heading >= 360.0 ? 0.0 : heading;
}

// x-io Fusion as its Advanced example runs it: the gyroscope's offset first, then the AHRS.
class FusionPeer final : public Estimator {
public:
    explicit FusionPeer(bool magnetic_rejection) {
        FusionBiasInitialise(&bias_);
        FusionBiasSettings bias_settings = fusionBiasDefaultSettings;
        bias_settings.sampleRate = static_cast<float>(kRateHz);
        FusionBiasSetSettings(&bias_, &bias_settings);
        FusionAhrsInitialise(&ahrs_);
        // The README's "most applications": gain 0.5, rejections 10 degrees, 5 s timeout, the
        // gyroscope's full scale.
        const FusionAhrsSettings settings = {
            .sampleRate = static_cast<float>(kRateHz),
            .convention = FusionConventionNwu,
            .gain = 0.5f,
            .gyroscopeRange = static_cast<float>(kGyroRangeDps),
            .accelerationRejection = 10.0f,
            .magneticRejection = magnetic_rejection ? 10.0f : 0.0f,
            .rejectionTimeout = 5.0f,
        };
        FusionAhrsSetSettings(&ahrs_, &settings);
    }
    // The library's own work for one sample (what its update costs): the offset, then the AHRS.
    FusionVector step(const ImuSample& imu) {
        const FusionVector gyro = FusionBiasUpdate(&bias_, to_fusion(imu.gyro_dps));
        FusionAhrsUpdate(&ahrs_, gyro, to_fusion(imu.specific_force_g), to_fusion(*imu.field));
        return gyro;
    }
    Estimate update(const Frame& frame) override {
        const FusionVector gyro = step(frame.imu);
        const Eigen::Quaterniond q = to_eigen(FusionAhrsGetQuaternion(&ahrs_));
        const Eigen::Vector3d rate_world = q * Eigen::Vector3d(gyro.axis.x, gyro.axis.y, gyro.axis.z);
        return {heading_of(q), up_of(q), -rate_world.z()};
    }

private:
    FusionBias bias_{};
    FusionAhrs ahrs_{};
};

// magcald's filter, told of the field's departure as the daemon tells it: a sample whose
// strength or inclination departs from the expected field's beyond the disturbance limits.
class Magcald final : public Estimator {
public:
    explicit Magcald(AttitudeFilterSettings settings) : filter_(settings) {}
    Estimate update(const Frame& frame) override {
        const TiltHeading level = tilt_compensated_heading(*frame.imu.field, frame.imu.specific_force_g);
        const double strength = frame.imu.field->norm();
        const bool departs = std::abs(strength / kFieldUt - 1.0) * 100.0 > limits_.strength_percent ||
                             std::abs(level.inclination_deg - kInclinationDeg) > limits_.inclination_deg;
        filter_.update(frame.imu, kDt, departs);
        return {filter_.heading_deg(), up_of(filter_.attitude()), filter_.rate_of_turn_dps()};
    }

private:
    AttitudeFilter filter_;
    DisturbanceLimits limits_;
};

struct Candidate {
    std::string name;
    std::function<std::unique_ptr<Estimator>()> make;
};

std::vector<Candidate> candidates() {
    std::vector<Candidate> list;
    list.push_back({"accelerometer only (the daemon without a gyroscope)", [] { return std::make_unique<AccelOnly>(); }});
    list.push_back({"x-io Fusion, recommended settings", [] { return std::make_unique<FusionPeer>(true); }});
    list.push_back({"x-io Fusion, no magnetic rejection", [] { return std::make_unique<FusionPeer>(false); }});
    // The algorithm chosen by this table: the same wrapper (rest detector, field check) around
    // each, at the default gain.
    AttitudeFilterSettings mahony;
    mahony.algorithm = AttitudeAlgorithm::Mahony;
    list.push_back({"magcald's wrapper around the Mahony candidate (gain 0.05, rest detector)",
                    [mahony] { return std::make_unique<Magcald>(mahony); }});
    AttitudeFilterSettings chosen;
    // MAGCALD_BENCH_TUNE="gain ki rot_tc accel_rej": the defaults overridden, for tuning.
    if (const char* tune = std::getenv("MAGCALD_BENCH_TUNE"))
        std::sscanf(tune, "%lf %lf %lf %lf", &chosen.gain, &chosen.mahony_integral_gain,
                    &chosen.rate_of_turn_time_constant_s, &chosen.acceleration_rejection_deg);
    list.push_back({"magcald AttitudeFilter (defaults: Fusion's algorithm, gain 0.05, rest detector)",
                    [chosen] { return std::make_unique<Magcald>(chosen); }});
    return list;
}

// The figures of one estimator on one scenario, over every run.
struct Score {
    std::vector<double> heading_errors;   // |error|, every scored sample of every run
    std::vector<double> tilt_errors;      // angle between believed and true vertical
    std::vector<double> rot_errors;       // rate of turn
    std::vector<double> settle_s;         // per run
    std::vector<double> disturbance_moves;  // per run: the largest heading move through the disturbance
    long missing = 0, scored = 0;
};

double angle_between_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

// The first time after which the heading error stays within 2 degrees for 5 s.
double settle_time(const std::vector<double>& errors) {
    const auto hold = static_cast<std::size_t>(5.0 * kRateHz);
    std::size_t good = 0;
    for (std::size_t k = 0; k < errors.size(); ++k) {
        good = std::abs(errors[k]) <= 2.0 ? good + 1 : 0;
        if (good >= hold) return static_cast<double>(k + 1 - hold) * kDt;
    }
    return NAN;
}

// Through the disturbance (from 2 s before it starts to 5 s after it ends), how far the heading
// error moves from its mean over the 5 s before.
double disturbance_move(const std::vector<Frame>& frames, const std::vector<double>& errors) {
    std::optional<std::size_t> first, last;
    for (std::size_t k = 0; k < frames.size(); ++k) {
        if (frames[k].truth.field_disturbance_world.norm() > 0.0) {
            if (!first) first = k;
            last = k;
        }
    }
    if (!first) return NAN;
    const auto before = static_cast<std::size_t>(5.0 * kRateHz);
    if (*first < before) return NAN;
    double mean = 0;
    int n = 0;
    for (std::size_t k = *first - before; k < *first; ++k)
        if (std::isfinite(errors[k])) mean += errors[k], ++n;
    if (n == 0) return NAN;
    mean /= n;
    double worst = 0;
    const std::size_t end = std::min(frames.size(), *last + static_cast<std::size_t>(5.0 * kRateHz));
    for (std::size_t k = *first - static_cast<std::size_t>(2.0 * kRateHz); k < end; ++k)
        if (std::isfinite(errors[k])) worst = std::max(worst, std::abs(errors[k] - mean));
    return worst;
}

void score_run(Estimator& estimator, const std::vector<Frame>& frames, Score& score) {
    std::vector<double> errors(frames.size(), NAN);
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const Frame& f = frames[k];
        const Estimate e = estimator.update(f);
        if (std::isfinite(e.heading_deg)) errors[k] = std::remainder(e.heading_deg - f.truth.heading_deg, 360.0);
        if (f.seconds < kSettleSkipS) continue;
        ++score.scored;
        if (!std::isfinite(errors[k])) {
            ++score.missing;
            continue;
        }
        score.heading_errors.push_back(std::abs(errors[k]));
        if (e.up_body.allFinite()) score.tilt_errors.push_back(angle_between_deg(e.up_body, up_of(f.truth.body_to_world)));
        if (std::isfinite(e.rate_of_turn_dps)) score.rot_errors.push_back(std::abs(e.rate_of_turn_dps - f.truth.rate_of_turn_dps));
    }
    score.settle_s.push_back(settle_time(errors));
    score.disturbance_moves.push_back(disturbance_move(frames, errors));
}

double rms(const std::vector<double>& v) {
    if (v.empty()) return NAN;
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / static_cast<double>(v.size()));
}

std::vector<double> finite(std::vector<double> v) {
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
    return v;
}

std::string cell(double value, int decimals = 2) {
    if (!std::isfinite(value)) return "-";
    char text[32];
    std::snprintf(text, sizeof text, "%.*f", decimals, value);
    return text;
}

// The per-update cost on this machine, ns: the recording replayed kCostPasses times a repeat,
// kCostRepeats repeats, the median and the spread printed, beside a floor measured in the same
// run (the same loop handing each sample on, no filter) and x-io Fusion's update
// (FusionBias then FusionAhrs, as the peer above calls it).
constexpr int kCostPasses = 10;
constexpr int kCostRepeats = 11;

// Keeps a value alive to the optimiser (Google Benchmark's DoNotOptimize, GCC/Clang).
template <typename T>
void keep(const T& value) {
    asm volatile("" : : "r,m"(value) : "memory");
}

struct CostFigures {
    double median_ns = 0, min_ns = 0, max_ns = 0;
};

// `update` run over every frame, kCostPasses passes a repeat: ns per update.
template <typename Update>
CostFigures cost_ns(const std::vector<Frame>& frames, Update update) {
    std::vector<double> per_update;
    for (int r = 0; r < kCostRepeats; ++r) {
        const auto start = std::chrono::steady_clock::now();
        for (int p = 0; p < kCostPasses; ++p)
            for (const Frame& f : frames) update(f.imu);
        const auto ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count();
        per_update.push_back(ns / (kCostPasses * static_cast<double>(frames.size())));
    }
    std::sort(per_update.begin(), per_update.end());
    return {per_update[per_update.size() / 2], per_update.front(), per_update.back()};
}

std::string cost_cell(const CostFigures& c) {
    char text[64];
    (void)std::snprintf(text, sizeof text, "%.1f [%.1f, %.1f]", c.median_ns, c.min_ns, c.max_ns);
    return text;
}

// The table of update costs: with the field on every sample (the daemon at SampleRate = the
// FIFO's rate) and on none (the frames between two magnetometer samples).
void print_update_costs(const std::vector<Frame>& with_field) {
    std::vector<Frame> without_field = with_field;
    for (Frame& f : without_field) f.imu.field.reset();
    std::printf("### The update's cost (ns a sample, median [min, max] of %d repeats of %d passes over %zu samples)\n\n",
                kCostRepeats, kCostPasses, with_field.size());
    std::printf("| loop | field on every sample | no field |\n|---|---|---|\n");
    const auto floor = [](const ImuSample& s) { keep(s); };
    std::printf("| floor: the same loop, each sample handed on | %s | %s |\n",
                cost_cell(cost_ns(with_field, floor)).c_str(), cost_cell(cost_ns(without_field, floor)).c_str());
    const auto magcald_cost = [](const std::vector<Frame>& frames) {
        AttitudeFilter filter;
        const CostFigures c = cost_ns(frames, [&filter](const ImuSample& s) {
            filter.update(s, kDt, false);
            keep(filter);
        });
        keep(filter.heading_deg());
        return c;
    };
    const CostFigures magcald_with = magcald_cost(with_field);
    std::printf("| magcald AttitudeFilter::update | %s | %s |\n", cost_cell(magcald_with).c_str(),
                cost_cell(magcald_cost(without_field)).c_str());
    const auto fusion_cost = [](const std::vector<Frame>& frames) {
        FusionPeer peer(true);
        return cost_ns(frames, [&peer](const ImuSample& s) { keep(peer.step(s)); });
    };
    std::printf("| x-io Fusion (FusionBiasUpdate + FusionAhrsUpdate, recommended settings) | %s | - |\n\n",
                cost_cell(fusion_cost(with_field)).c_str());
    std::printf("magcald's filter update: %.0f ns a sample on this machine (target < 2000 ns).\n", magcald_with.median_ns);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc > 1 && std::string(argv[1]) == "--cost") {
        const double seconds = argc > 2 ? std::strtod(argv[2], nullptr) : 90.0;
        const std::uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
        print_update_costs(record(sim::ScenarioKind::Boat, seed, std::max(seconds, 1.0)));
        return 0;
    }
    const int runs = argc > 1 ? std::atoi(argv[1]) : 50;
    const double seconds = argc > 2 ? std::atof(argv[2]) : 90.0;
    const std::uint64_t seed = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
    if (runs < 1 || seconds < 30.0) {
        (void)std::fprintf(stderr, "usage: magcald_fusion_benchmark [runs>=1] [seconds>=30] [seed] | --cost [seconds] [seed]\n");
        return 2;
    }
    const std::vector<Candidate> list = candidates();
    const std::array<std::pair<sim::ScenarioKind, const char*>, 4> scenarios{{
        {sim::ScenarioKind::Boat, "boat"},
        {sim::ScenarioKind::Car, "car"},
        {sim::ScenarioKind::Walk, "walk"},
        {sim::ScenarioKind::BoatDisturbed, "boat, magnetic disturbance"},
    }};
    std::printf("## Fusion benchmark: %d runs of %.0f s a scenario at %.0f Hz, %.0f deg inclination, seed %llu\n\n", runs,
                seconds, kRateHz, kInclinationDeg, static_cast<unsigned long long>(seed));
    std::printf("Scored from %.0f s on. Heading error in degrees (RMS and 95th percentile over every scored sample of "
                "every run), the vertical's error (RMS, degrees), rate of turn (RMS, deg/s), settle time (median, s: "
                "until the heading stays within 2 degrees for 5 s), no heading (%% of samples).\n\n",
                kSettleSkipS);
    for (const auto& [kind, name] : scenarios) {
        std::printf("### %s\n\n", name);
        std::printf("| estimator | heading RMS | heading p95 | vertical RMS | ROT RMS | settle | no heading |%s\n",
                    kind == sim::ScenarioKind::BoatDisturbed ? " moved through the disturbance (median / max) |" : "");
        std::printf("|---|---|---|---|---|---|---|%s\n", kind == sim::ScenarioKind::BoatDisturbed ? "---|" : "");
        std::vector<Score> scores(list.size());
        for (int r = 0; r < runs; ++r) {
            const std::vector<Frame> frames = record(kind, seed + static_cast<std::uint64_t>(r), seconds);
            for (std::size_t c = 0; c < list.size(); ++c) {
                const std::unique_ptr<Estimator> estimator = list[c].make();
                score_run(*estimator, frames, scores[c]);
            }
        }
        for (std::size_t c = 0; c < list.size(); ++c) {
            const Score& s = scores[c];
            std::printf("| %s | %s | %s | %s | %s | %s | %s |", list[c].name.c_str(), cell(rms(s.heading_errors)).c_str(),
                        cell(bench::percentile(s.heading_errors, 0.95)).c_str(), cell(rms(s.tilt_errors)).c_str(),
                        cell(rms(s.rot_errors)).c_str(), cell(bench::percentile(finite(s.settle_s), 0.5), 1).c_str(),
                        cell(100.0 * static_cast<double>(s.missing) / static_cast<double>(std::max(1L, s.scored)), 1).c_str());
            if (kind == sim::ScenarioKind::BoatDisturbed) {
                const std::vector<double> moves = finite(s.disturbance_moves);
                std::printf(" %s / %s |", cell(bench::percentile(moves, 0.5)).c_str(),
                            cell(moves.empty() ? NAN : *std::max_element(moves.begin(), moves.end())).c_str());
            }
            std::printf("\n");
        }
        std::printf("\n");
    }
    print_update_costs(record(sim::ScenarioKind::Boat, seed, seconds));
    return 0;
}
