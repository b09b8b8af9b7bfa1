// The tilt benchmark: the heading of a tilted body from a brick-calibrated magnetometer and an
// MPU6050-like accelerometer calibrated on the same six faces, over a seeded population of
// simulated sensors at four inclinations; then the cost of the per-sample path. Prints
// Markdown tables (a program, not a test).
//
// Usage: magcald_tilt_benchmark [sensor_count] [seed]
// MAGCALD_BENCH_IDEAL_USER=1: no surface tilt, turn error or wobble (each method's own floor).
#include "bench_support.hpp"
#include "magcald/core/accel_calibration.hpp"
#include "magcald/core/calibration.hpp"
#include "magcald/core/compass.hpp"
#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_gravity.hpp"
#include "magcald/core/fit_hybrid.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/tilt_monitor.hpp"
#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

using namespace magcald;

namespace {

constexpr double kFieldUt = 50.0;
constexpr double kGain = 1090.0;
constexpr double kDeg = std::numbers::pi / 180.0;
// The user's imprecision, as in the calibration benchmark.
double kTurnErrorDeg = 3.0;    // uniform +-, each whole-turn reading
double kSurfaceTiltDeg = 0.5;  // the surface under each face, random direction
double kWobbleDeg = 0.3;       // rms tilt of the brick per whole-turn reading
constexpr int kFreeReadings = 600;
constexpr int kTurnReadings = 300;  // a face: the most accurate protocol (docs/calibration.md)

// The accelerometer: an MPU6050 at +-2 g (tilt.md section 2, the product specification's
// limits drawn uniformly): zero-g offset +-50 mg on x and y, +-80 mg on z; scale +-3 %;
// cross-axis +-2 %; its package turned 1-2 degrees against the magnetometer's; 400 ug/sqrt(Hz)
// at the 44 Hz filter, 3.3 mg a sample; 16-bit counts at 16384 LSB/g.
constexpr double kAccelLsbPerG = 16384.0;
constexpr double kAccelNoiseG = 0.0033;
constexpr int kAccelRestSamples = 100;  // ~1 s at 100 Hz a face

// The evaluation: static poses with pitch and roll drawn uniformly up to the limit, each at
// 36 headings.
constexpr int kTiltPairs = 10;
constexpr int kHeadings = 36;

double uniform(std::mt19937_64& rng, double half_width) {
    return std::uniform_real_distribution<double>(-half_width, half_width)(rng);
}

using bench::random_horizontal;
using bench::random_orientation;
using bench::small_rotation;

// The simulated accelerometer: raw_g = K C f_body + o (+ noise, quantised).
struct Accelerometer {
    Eigen::Matrix3d k_c;  // scale and cross-axis times the body-to-chip rotation
    Eigen::Vector3d offset_g;
    std::mt19937_64 rng;
    std::normal_distribution<double> normal{0.0, 1.0};

    Eigen::Vector3d ideal(const Eigen::Quaterniond& body_to_world) const {
        return k_c * (body_to_world.conjugate() * Eigen::Vector3d::UnitZ()) + offset_g;
    }
    Eigen::Vector3d sample(const Eigen::Quaterniond& body_to_world) {
        Eigen::Vector3d g = ideal(body_to_world);
        for (int i = 0; i < 3; ++i) {
            const double counts = std::round((g[i] + kAccelNoiseG * normal(rng)) * kAccelLsbPerG);
            g[i] = std::clamp(counts, -32768.0, 32767.0) / kAccelLsbPerG;
        }
        return g;
    }
};

// The accelerometer's package is turned 1-2 degrees against the magnetometer's, whose own
// turn against the body is the polar part of its distortion (mount and non-orthogonality).
Accelerometer random_accelerometer(const Eigen::Matrix3d& mag_distortion, std::mt19937_64& rng) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(mag_distortion, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d body_to_mag = svd.matrixU() * svd.matrixV().transpose();
    const double misalignment = 1.0 + std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    const Eigen::Matrix3d mag_to_accel =
        Eigen::AngleAxisd(misalignment * kDeg, bench::random_direction(rng)).toRotationMatrix();
    Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) k(r, c) += r == c ? uniform(rng, 0.03) : uniform(rng, 0.02);
    const Eigen::Vector3d offset(uniform(rng, 0.050), uniform(rng, 0.050), uniform(rng, 0.080));
    return {k * mag_to_accel * body_to_mag, offset, std::mt19937_64(rng()), {}};
}

struct Trial {
    sim::SensorModel mag;
    Accelerometer accel;
    std::array<Eigen::Vector3d, 6> surface_tilt;
    std::uint64_t session_seed;
};

Trial make_trial(int index, double inclination_deg, std::uint64_t seed) {
    std::mt19937_64 rng(seed * 1000003ULL + static_cast<std::uint64_t>(index) * 7919ULL +
                        static_cast<std::uint64_t>(inclination_deg * 10.0));
    const sim::SensorErrors errors = sim::random_sensor(sim::RandomSensorSpec{}, rng);
    sim::SensorModel mag(sim::WorldField{kFieldUt, inclination_deg}, errors, kGain, rng());
    Accelerometer accel = random_accelerometer(errors.distortion, rng);
    Trial t{std::move(mag), std::move(accel), {}, 0};
    for (auto& tilt : t.surface_tilt) tilt = random_horizontal(rng, kSurfaceTiltDeg);
    t.session_seed = rng();
    return t;
}

// One calibration session with the brick: each face turned a whole turn (kTurnReadings
// magnetometer readings), the accelerometer read ~1 s with the face at rest before the turn
// and, the other way, at every reading of the turn; and the free readings for hybrid.
struct Session {
    Samples face_rows, all_rows;
    std::vector<Eigen::Vector3d> face_rows_accel_g;  // the accelerometer's reading at each face row
    std::vector<AccelPose> rest_poses, turn_poses;
};

Session record_session(Trial& t) {
    Session s;
    std::mt19937_64 rng(t.session_seed);
    sim::SensorModel& model = t.mag;
    for (int i = 0; i < kFreeReadings; ++i) {
        model.set_orientation(random_orientation(rng));
        s.all_rows.push_back({model.sample_counts(), std::nullopt, std::nullopt});
    }
    std::normal_distribution<double> wobble(0.0, kWobbleDeg);
    for (std::size_t f = 0; f < 6; ++f) {
        const Face face = kAllFaces[f];
        const Eigen::Vector3d up = Eigen::Vector3d::Unit(face_axis(face)) * face_sign(face);
        const double start = uniform(rng, 180.0);
        const Eigen::Quaterniond rest =
            sim::face_orientation(face_axis(face), face_sign(face), start, t.surface_tilt[f]);
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int i = 0; i < kAccelRestSamples; ++i) sum += t.accel.sample(rest);
        s.rest_poses.push_back({up, sum / kAccelRestSamples});
        Eigen::Vector3d turn_sum = Eigen::Vector3d::Zero();
        for (int i = 0; i < kTurnReadings; ++i) {
            const double turn = start + 360.0 * i / kTurnReadings + uniform(rng, kTurnErrorDeg);
            const Eigen::Quaterniond q =
                sim::face_orientation(face_axis(face), face_sign(face), turn, t.surface_tilt[f]);
            const Eigen::Quaterniond held = small_rotation(Eigen::Vector3d(wobble(rng), wobble(rng), 0.0)) * q;
            model.set_orientation(held);
            const Sample row{model.sample_counts(), face, std::nullopt};
            s.face_rows.push_back(row);
            s.all_rows.push_back(row);
            s.face_rows_accel_g.push_back(t.accel.sample(held));
            turn_sum += s.face_rows_accel_g.back();
        }
        s.turn_poses.push_back({up, turn_sum / kTurnReadings});
    }
    return s;
}

// RMS over one sensor's evaluation poses.
struct Rms {
    double sum_sq = 0.0;
    int n = 0;
    void add(double e) {
        sum_sq += e * e;
        ++n;
    }
    double value() const { return n ? std::sqrt(sum_sq / n) : NAN; }
};

// What one figure was over the population: one value a sensor.
using Figure = std::vector<double>;

enum Way { kLevel, kRawAccel, kRestAccel, kTurnAccel, kAlignedAccel, kWays };
constexpr std::array<const char*, kWays> kWayNames{"(a) level formula", "(b) raw accelerometer",
                                                   "(c) calibrated, at rest", "(c') calibrated, over the turn",
                                                   "(d) at rest + alignment"};
constexpr int kAccelWays = kWays - kRestAccel;

struct MethodResult {
    std::array<Figure, kWays> heading;          // RMS heading error, noise-free readings
    std::array<Figure, kWays> pitch, roll;      // RMS pitch / roll error (accelerometer ways only)
    Figure noisy_heading;                       // (c') with one noisy reading of each sensor per pose
    Figure level_only;                          // the magnetometer's own: level headings, noise-free
    Figure alignment_angle, alignment_scatter;  // (d)'s rotation and its dips' scatter (first set only)
    int refused = 0;
};

// The gravity method (no brick), in the frame it defines: the accelerometer's own.
struct GravityResult {
    std::array<Figure, 2> heading, pitch, roll;  // [tilt set]
    // The hobby way on the same rows: the ellipsoid (MotionCal's and Magneto's fit) with the
    // accelerometer as it reads.
    std::array<Figure, 2> hobby_heading;
    Figure frame_yaw;     // the accelerometer frame's heading against the brick's body (what a yaw trim removes)
    Figure expected;      // the fit's own expected heading error
    Figure expected_tilt; // the accelerometer fit's own expected tilt error
    int refused = 0;
};

struct InclinationResult {
    // [method][tilt set]
    std::map<std::string, std::array<MethodResult, 2>> methods;
    GravityResult gravity;
    Figure accel_expected_tilt, accel_expected_tilt_turn;
    int accel_refused = 0;
};

constexpr std::array<double, 2> kTiltLimits{45.0, 75.0};

double heading_error(const std::optional<double>& heading, double truth) {
    return heading ? std::remainder(*heading - truth, 360.0) : 180.0;
}

void evaluate(const Calibration& cal, const std::array<AccelCalibration, kAccelWays>& accel_cals, Trial& t,
              double tilt_limit, std::uint64_t seed, MethodResult& out) {
    std::mt19937_64 rng(seed);
    std::array<Rms, kWays> heading, pitch, roll;
    Rms noisy;
    sim::SensorModel mag = t.mag;
    for (int pair = 0; pair < kTiltPairs; ++pair) {
        const double p = uniform(rng, tilt_limit), r = uniform(rng, tilt_limit);
        const double yaw0 = uniform(rng, 180.0);
        for (int h = 0; h < kHeadings; ++h) {
            double yaw = yaw0 + 360.0 * h / kHeadings;
            yaw -= 360.0 * std::floor(yaw / 360.0);
            const Eigen::Quaterniond q = sim::euler_orientation(r, p, yaw);
            mag.set_orientation(q);
            const Eigen::Vector3d field = apply_calibration(cal, counts_to_microtesla(mag.ideal_counts(), kGain));
            const Eigen::Vector3d raw_g = t.accel.ideal(q);
            heading[kLevel].add(heading_error(heading_degrees(field.x(), field.y()), yaw));
            const std::array<Eigen::Vector3d, kWays> force{
                Eigen::Vector3d::Zero(), raw_g, apply_accel_calibration(accel_cals[0], raw_g),
                apply_accel_calibration(accel_cals[1], raw_g), apply_accel_calibration(accel_cals[2], raw_g)};
            for (int way = kRawAccel; way < kWays; ++way) {
                heading[way].add(heading_error(tilt_compensated_heading(field, force[way]).heading_deg, yaw));
                const auto tilt = tilt_from_specific_force(force[way]);
                pitch[way].add(tilt->pitch_deg - p);
                roll[way].add(std::remainder(tilt->roll_deg - r, 360.0));
            }
            // One reading of each, with their noise, through the calibrations of (c').
            const Eigen::Vector3d noisy_field =
                apply_calibration(cal, counts_to_microtesla(mag.sample_counts(), kGain));
            noisy.add(heading_error(
                tilt_compensated_heading(noisy_field, apply_accel_calibration(accel_cals[1], t.accel.sample(q)))
                    .heading_deg,
                yaw));
        }
    }
    for (int way = 0; way < kWays; ++way) {
        out.heading[way].push_back(heading[way].value());
        if (way != kLevel) {
            out.pitch[way].push_back(pitch[way].value());
            out.roll[way].push_back(roll[way].value());
        }
    }
    out.noisy_heading.push_back(noisy.value());
}

// The gravity method's session: the same free rotation, then kGravityPoses still poses, each
// read for kPoseReadings readings of both chips (the six sides, then corners, each turned to
// a random heading and off its ideal direction by up to 15 degrees: a hand, not a brick).
constexpr int kGravityPoses = 12;
constexpr int kPoseReadings = 300;

Samples record_gravity_session(Trial& t) {
    Samples rows;
    std::mt19937_64 rng(t.session_seed ^ 0x9e3779b97f4a7c15ULL);
    sim::SensorModel& model = t.mag;
    for (int i = 0; i < kFreeReadings; ++i) {
        model.set_orientation(random_orientation(rng));
        rows.push_back({model.sample_counts(), std::nullopt, std::nullopt});
    }
    for (int pose = 0; pose < kGravityPoses; ++pose) {
        Eigen::Vector3d up_body;
        if (pose < 6) {
            up_body = Eigen::Vector3d::Unit(pose / 2) * (pose % 2 ? -1.0 : 1.0);
        } else {
            // Six of the eight corners, three above and three below.
            static const std::array<Eigen::Vector3d, 6> kCorners{
                Eigen::Vector3d(1, 1, 1),   Eigen::Vector3d(-1, -1, 1), Eigen::Vector3d(-1, 1, 1),
                Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(1, 1, -1)};
            up_body = kCorners[static_cast<std::size_t>(pose - 6)].normalized();
        }
        const Eigen::Vector3d off = random_horizontal(rng, 15.0);
        up_body = (Eigen::AngleAxisd(off.norm() * kDeg, bench::random_direction(rng).cross(up_body).normalized()) *
                   up_body)
                      .normalized();
        const Eigen::Quaterniond to_up = Eigen::Quaterniond::FromTwoVectors(up_body, Eigen::Vector3d::UnitZ());
        const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(uniform(rng, 180.0) * kDeg, Eigen::Vector3d::UnitZ())) * to_up;
        model.set_orientation(q);
        for (int i = 0; i < kPoseReadings; ++i) {
            Sample row{model.sample_counts(), std::nullopt, std::nullopt, t.accel.sample(q)};
            row.pose = pose + 1;
            rows.push_back(row);
        }
    }
    return rows;
}

void run_gravity(Trial& t, double inclination, std::uint64_t seed, GravityResult& out) {
    const Samples rows = record_gravity_session(t);
    FitOptions options;
    options.expected_inclination_deg = inclination;
    Calibration cal;
    try {
        cal = fit(CalibrationMethod::Gravity, rows, options);
    } catch (const FitError& e) {
        if (out.refused++ == 0) std::fprintf(stderr, "gravity refused: %s\n", e.what());
        return;
    }
    out.expected.push_back(cal.quality.expected_heading_error_deg);
    out.expected_tilt.push_back(cal.accel->expected_tilt_error_deg);
    const Calibration ellipsoid = fit(CalibrationMethod::Ellipsoid, rows, options);
    const Eigen::Matrix3d body_to_frame = sim::sensing_frame(t.accel.k_c);
    // The frame's heading against the body's, level: the constant a yaw trim takes out.
    const Eigen::Vector3d forward = body_to_frame.transpose() * Eigen::Vector3d::UnitX();
    out.frame_yaw.push_back(std::abs(std::atan2(forward.y(), forward.x()) / kDeg));
    const Eigen::Vector3d world_field = t.mag.field().vector_ut();
    for (std::size_t set = 0; set < kTiltLimits.size(); ++set) {
        std::mt19937_64 rng(seed + set);
        Rms heading, pitch, roll, hobby;
        sim::SensorModel mag = t.mag;
        for (int pair = 0; pair < kTiltPairs; ++pair) {
            const double p = uniform(rng, kTiltLimits[set]), r = uniform(rng, kTiltLimits[set]);
            const double yaw0 = uniform(rng, 180.0);
            for (int h = 0; h < kHeadings; ++h) {
                const Eigen::Quaterniond q = sim::euler_orientation(r, p, yaw0 + 360.0 * h / kHeadings);
                mag.set_orientation(q);
                // The truth in the accelerometer's frame: the exact field and gravity there.
                const Eigen::Matrix3d world_to_frame = body_to_frame * q.conjugate().toRotationMatrix();
                const Eigen::Vector3d true_field = world_to_frame * world_field;
                const Eigen::Vector3d true_force = world_to_frame * Eigen::Vector3d::UnitZ();
                const std::optional<double> truth = tilt_compensated_heading(true_field, true_force).heading_deg;
                const Eigen::Vector3d field = apply_calibration(cal, counts_to_microtesla(mag.ideal_counts(), kGain));
                const Eigen::Vector3d force = apply_accel_calibration(*cal.accel, t.accel.ideal(q));
                heading.add(heading_error(tilt_compensated_heading(field, force).heading_deg, *truth));
                const Eigen::Vector3d hobby_field =
                    apply_calibration(ellipsoid, counts_to_microtesla(mag.ideal_counts(), kGain));
                hobby.add(heading_error(tilt_compensated_heading(hobby_field, t.accel.ideal(q)).heading_deg, *truth));
                const auto tilt = tilt_from_specific_force(force);
                const auto true_tilt = tilt_from_specific_force(true_force);
                pitch.add(tilt->pitch_deg - true_tilt->pitch_deg);
                roll.add(std::remainder(tilt->roll_deg - true_tilt->roll_deg, 360.0));
            }
        }
        out.heading[set].push_back(heading.value());
        out.hobby_heading[set].push_back(hobby.value());
        out.pitch[set].push_back(pitch.value());
        out.roll[set].push_back(roll.value());
    }
}

void run_sensor(int index, double inclination, std::uint64_t seed, InclinationResult& result) {
    Trial trial = make_trial(index, inclination, seed);
    {
        Trial gravity_trial = trial;  // the same sensors, a session of their own
        run_gravity(gravity_trial, inclination, seed * 37 + static_cast<std::uint64_t>(index), result.gravity);
    }
    const Session session = record_session(trial);
    std::array<AccelCalibration, kAccelWays> accel_cals;
    try {
        const AccelFit rest = fit_six_position(session.rest_poses);
        const AccelFit turn = fit_six_position(session.turn_poses);
        accel_cals = {rest.calibration, turn.calibration, rest.calibration};
        result.accel_expected_tilt.push_back(rest.calibration.expected_tilt_error_deg);
        result.accel_expected_tilt_turn.push_back(turn.calibration.expected_tilt_error_deg);
    } catch (const FitError& e) {
        if (result.accel_refused++ == 0) std::fprintf(stderr, "accelerometer fit refused: %s\n", e.what());
        return;
    }
    FitOptions options;
    options.expected_inclination_deg = inclination;
    const std::pair<const char*, std::pair<CalibrationMethod, const Samples*>> methods[] = {
        {"hybrid", {CalibrationMethod::Hybrid, &session.all_rows}},
        {"six-face", {CalibrationMethod::SixFace, &session.face_rows}},
    };
    for (const auto& [name, how] : methods) {
        auto& per_tilt = result.methods[name];
        try {
            const Calibration cal = fit(how.first, *how.second, options);
            // (d): the rest calibration turned onto the magnetometer's calibrated frame by the
            // dips of the turns' readings (MAG.I.CAL, fit_alignment).
            std::vector<Eigen::Vector3d> fields, forces;
            for (std::size_t i = 0; i < session.face_rows.size(); ++i) {
                fields.push_back(apply_calibration(cal, counts_to_microtesla(session.face_rows[i].raw, kGain)));
                forces.push_back(apply_accel_calibration(accel_cals[0], session.face_rows_accel_g[i]));
            }
            const AlignmentFit alignment = fit_alignment(fields, forces);
            accel_cals[2] = accel_cals[0];
            accel_cals[2].matrix = alignment.accel_to_mag * accel_cals[0].matrix;
            per_tilt[0].alignment_angle.push_back(alignment.angle_from_identity_deg);
            per_tilt[0].alignment_scatter.push_back(alignment.inclination_scatter_deg);
            for (std::size_t set = 0; set < kTiltLimits.size(); ++set) {
                evaluate(cal, accel_cals, trial, kTiltLimits[set],
                         seed * 31 + static_cast<std::uint64_t>(index) * 2 + set, per_tilt[set]);
                per_tilt[set].level_only.push_back(bench::level_heading_rms_error(cal, trial.mag));
            }
        } catch (const FitError& e) {
            if (per_tilt[0].refused == 0) std::fprintf(stderr, "%s refused: %s\n", name, e.what());
            for (auto& r : per_tilt) ++r.refused;
        }
    }
}

std::string cell(const Figure& f) {
    char text[64];
    std::snprintf(text, sizeof text, "%.3f / %.3f", bench::percentile(f, 0.5), bench::percentile(f, 0.9));
    return text;
}

// ---- the per-sample path's cost -----------------------------------------------------------

struct Timing {
    double path_ns = 0.0, compass_ns = 0.0, floor_ns = 0.0;
};

template <typename Body>
double ns_per_iteration(int iterations, Body&& body) {
    double best = 1e300;
    for (int repeat = 0; repeat < 5; ++repeat) {
        const auto start = std::chrono::steady_clock::now();
        body(iterations);
        const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count();
        best = std::min(best, ns / iterations);
    }
    return best;
}

Timing time_sample_path(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    Trial trial = make_trial(0, 65.0, seed);
    Session session = record_session(trial);
    CompassSettings settings;
    settings.calibration = fit(CalibrationMethod::Hybrid, session.all_rows);
    settings.declination_deg = 3.0;
    const AccelCalibration accel = fit_six_position(session.turn_poses).calibration;
    // 1024 readings of random tilted poses, cycled, so nothing is constant to the compiler.
    constexpr std::size_t kReadings = 1024;
    std::vector<RawSample> raw(kReadings);
    std::vector<Eigen::Vector3d> raw_g(kReadings);
    for (std::size_t i = 0; i < kReadings; ++i) {
        const Eigen::Quaterniond q =
            sim::euler_orientation(uniform(rng, 45.0), uniform(rng, 45.0), uniform(rng, 180.0) + 180.0);
        trial.mag.set_orientation(q);
        const Eigen::Vector3d counts = trial.mag.sample_counts();
        raw[i].counts = {static_cast<std::int16_t>(counts.x()), static_cast<std::int16_t>(counts.y()),
                         static_cast<std::int16_t>(counts.z())};
        raw[i].gain_lsb_per_gauss = kGain;
        raw_g[i] = trial.accel.sample(q);
    }
    constexpr int kIterations = 1000000;
    volatile double sink = 0.0;
    Timing t;
    // The daemon's own steps per sample: the magnetometer's sample, the accelerometer's reading
    // into the body frame, the tilt monitor (its quarter-second window at 200 Hz: 50 readings),
    // and the tilt-compensated heading. The monitor is fed a still body's readings (its usual
    // case; the recorded ones jump between poses, and an unsteady monitor writes its words every
    // reading: 0.5 us more, measured), the heading is taken from each recorded reading itself.
    CompassSettings daemon_settings = settings;
    daemon_settings.accel_calibration = accel;
    TiltMonitor monitor;
    std::vector<Eigen::Vector3d> still_g(kReadings);
    for (auto& g : still_g) g = trial.accel.sample(sim::euler_orientation(10.0, -5.0, 30.0));
    t.path_ns = ns_per_iteration(kIterations, [&](int n) {
        double sum = 0.0;
        for (int i = 0; i < n; ++i) {
            const std::size_t k = static_cast<std::size_t>(i) & (kReadings - 1);
            CompassSample s = compute_sample(raw[k], daemon_settings, static_cast<std::uint64_t>(i));
            const Eigen::Vector3d f = body_specific_force(raw_g[k], daemon_settings);
            monitor.observe(5000ULL * static_cast<std::uint64_t>(i), body_specific_force(still_g[k], daemon_settings));
            apply_tilt(s, f, 0.0);
            sum += s.heading_deg + monitor.spread_g();
        }
        sink = sum;
    });
    // The magnetometer's path alone (the level heading the daemon publishes today).
    t.compass_ns = ns_per_iteration(kIterations, [&](int n) {
        double sum = 0.0;
        for (int i = 0; i < n; ++i) {
            const std::size_t k = static_cast<std::size_t>(i) & (kReadings - 1);
            sum += compute_sample(raw[k], settings, static_cast<std::uint64_t>(i)).heading_deg;
        }
        sink = sum;
    });
    // The floor: the two calibrations' 3x3 products alone (counts to uT included), on the same data.
    t.floor_ns = ns_per_iteration(kIterations, [&](int n) {
        double sum = 0.0;
        for (int i = 0; i < n; ++i) {
            const std::size_t k = static_cast<std::size_t>(i) & (kReadings - 1);
            const Eigen::Vector3d counts(raw[k].counts[0], raw[k].counts[1], raw[k].counts[2]);
            const Eigen::Vector3d m = settings.calibration.matrix *
                                      (counts * (100.0 / raw[k].gain_lsb_per_gauss) - settings.calibration.offset_ut);
            const Eigen::Vector3d f = accel.matrix * (raw_g[k] - accel.offset_g);
            sum += m.x() + f.x();
        }
        sink = sum;
    });
    (void)sink;
    return t;
}

}  // namespace

int main(int argc, char** argv) {
    const int sensors = argc > 1 ? std::atoi(argv[1]) : 100;
    const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 20261223ULL;
    const bool ideal_user = [] {
        const char* v = std::getenv("MAGCALD_BENCH_IDEAL_USER");
        return v && std::string(v) == "1";
    }();
    if (ideal_user) kTurnErrorDeg = kSurfaceTiltDeg = kWobbleDeg = 0.0;
    const auto start = std::chrono::steady_clock::now();

    // One thread per inclination; each draws its sensors from the seed alone.
    const std::array<double, 4> inclinations{10.0, 45.0, 65.0, 72.0};
    std::map<double, InclinationResult> results;
    for (double inclination : inclinations) results[inclination];
    std::vector<std::thread> workers;
    for (auto& [inclination, result] : results)
        workers.emplace_back([&result = result, inclination = inclination, sensors, seed] {
            for (int i = 0; i < sensors; ++i) run_sensor(i, inclination, seed, result);
        });
    for (auto& w : workers) w.join();
    const double simulation_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::printf(
        "### Tilt-compensated heading: RMS heading error over tilted static poses (degrees, median / 90th pct)\n\n");
    std::printf(
        "%d sensors per inclination, field %.0f uT. Magnetometer: the calibration benchmark's error budget, "
        "calibrated with the brick (whole turns of %d readings a face; hybrid with %d free readings too). "
        "Accelerometer: MPU6050-like (offset +-50 mg x/y, +-80 mg z, scale +-3 %%, cross-axis +-2 %%, 1-2 deg "
        "against the magnetometer, %.1f mg noise, 16384 LSB/g), six-position fit on the same faces: (c) the mean "
        "of %d readings at rest before each turn, (c') the mean of one reading at each of the turn's %d readings. "
        "User: surfaces tilted %.1f deg, turns +-%.0f deg, %.1f deg wobble. Poses: %d pitch/roll pairs drawn "
        "uniformly up to the limit, each at %d headings; noise-free readings through the calibrations, except "
        "the 'noisy' column (one reading of each chip a pose, calibrated as (c')).\n\n",
        sensors, kFieldUt, kTurnReadings, kFreeReadings, kAccelNoiseG * 1e3, kAccelRestSamples, kTurnReadings,
        kSurfaceTiltDeg, kTurnErrorDeg, kWobbleDeg, kTiltPairs, kHeadings);
    for (std::size_t set = 0; set < kTiltLimits.size(); ++set) {
        std::printf("#### Pitch and roll up to %.0f degrees\n\n", kTiltLimits[set]);
        std::printf(
            "| incl. | magnetometer | level headings (mag. alone) | %s | %s | %s | %s | %s | (c') noisy | refused |\n",
            kWayNames[0], kWayNames[1], kWayNames[2], kWayNames[3], kWayNames[4]);
        std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
        for (const auto& [inclination, result] : results)
            for (const auto& [name, per_tilt] : result.methods) {
                const MethodResult& m = per_tilt[set];
                std::printf("| %.0f | %s | %s | %s | %s | %s | %s | %s | %s | %d |\n", inclination, name.c_str(),
                            cell(m.level_only).c_str(), cell(m.heading[kLevel]).c_str(),
                            cell(m.heading[kRawAccel]).c_str(), cell(m.heading[kRestAccel]).c_str(),
                            cell(m.heading[kTurnAccel]).c_str(), cell(m.heading[kAlignedAccel]).c_str(),
                            cell(m.noisy_heading).c_str(), m.refused + result.accel_refused);
            }
        std::printf("\n");
    }

    // Pitch and roll depend on the accelerometer only: every inclination's sensors pooled
    // (the hybrid rows; the magnetometer plays no part).
    std::printf("### Pitch and roll error (degrees RMS over the poses, median / 90th pct, all %d sensors)\n\n",
                sensors * static_cast<int>(inclinations.size()));
    std::printf(
        "| tilts up to | (b) raw: pitch | (b) raw: roll | (c) at rest: pitch | (c) at rest: roll | (c') over the turn: "
        "pitch | (c') over the turn: roll | (d) aligned: pitch | (d) aligned: roll "
        "|\n|---|---|---|---|---|---|---|---|---|\n");
    for (std::size_t set = 0; set < kTiltLimits.size(); ++set) {
        std::array<Figure, kWays> pitch, roll;
        for (const auto& [inclination, result] : results) {
            const auto it = result.methods.find("hybrid");
            if (it == result.methods.end()) continue;
            for (int way = kRawAccel; way < kWays; ++way) {
                const MethodResult& m = it->second[set];
                pitch[way].insert(pitch[way].end(), m.pitch[way].begin(), m.pitch[way].end());
                roll[way].insert(roll[way].end(), m.roll[way].begin(), m.roll[way].end());
            }
        }
        std::printf("| %.0f | %s | %s | %s | %s | %s | %s | %s | %s |\n", kTiltLimits[set],
                    cell(pitch[kRawAccel]).c_str(), cell(roll[kRawAccel]).c_str(), cell(pitch[kRestAccel]).c_str(),
                    cell(roll[kRestAccel]).c_str(), cell(pitch[kTurnAccel]).c_str(), cell(roll[kTurnAccel]).c_str(),
                    cell(pitch[kAlignedAccel]).c_str(), cell(roll[kAlignedAccel]).c_str());
    }
    Figure expected_rest, expected_turn;
    for (const auto& [inclination, result] : results) {
        expected_rest.insert(expected_rest.end(), result.accel_expected_tilt.begin(), result.accel_expected_tilt.end());
        expected_turn.insert(expected_turn.end(), result.accel_expected_tilt_turn.begin(),
                             result.accel_expected_tilt_turn.end());
    }
    std::printf(
        "\nThe six-position fit's own expected tilt error (expected_tilt_error_deg), median / 90th pct: "
        "(c) %s, (c') %s\n",
        cell(expected_rest).c_str(), cell(expected_turn).c_str());
    Figure angle, scatter;
    for (const auto& [inclination, result] : results)
        for (const auto& [name, per_tilt] : result.methods) {
            angle.insert(angle.end(), per_tilt[0].alignment_angle.begin(), per_tilt[0].alignment_angle.end());
            scatter.insert(scatter.end(), per_tilt[0].alignment_scatter.begin(), per_tilt[0].alignment_scatter.end());
        }
    std::printf(
        "(d)'s alignment (fit_alignment on the %d face rows of each sensor): the turn it found %s deg, the dips' "
        "scatter about the fitted inclination %s deg (median / 90th pct)\n",
        6 * kTurnReadings, cell(angle).c_str(), cell(scatter).c_str());

    // The targets, with the calibrated accelerometer (c) and tilts up to 45 degrees.
    std::printf(
        "\n### Targets (calibrated accelerometer, tilts up to 45 degrees)\n\n| target | (c) at rest | (c') over the "
        "turn | (d) at rest + alignment |\n|---|---|---|---|\n");
    const auto heading_median = [&](double inclination, const char* method, int way) {
        return bench::percentile(results[inclination].methods[method][0].heading[way], 0.5);
    };
    for (const char* method : {"hybrid", "six-face"}) {
        for (const auto& [inclination, limit] : {std::pair{65.0, 0.2}, std::pair{72.0, 0.3}}) {
            std::printf("| %s, median RMS heading error at %.0f deg <= %.1f", method, inclination, limit);
            for (int way : {kRestAccel, kTurnAccel, kAlignedAccel}) {
                const double median = heading_median(inclination, method, way);
                std::printf(" | %.3f: %s", median, median <= limit ? "met" : "**not met**");
            }
            std::printf(" |\n");
        }
    }
    std::array<Figure, kWays> pitch45, roll45;
    for (const auto& [inclination, result] : results) {
        const auto it = result.methods.find("hybrid");
        if (it == result.methods.end()) continue;
        for (int way : {kRestAccel, kTurnAccel, kAlignedAccel}) {
            pitch45[way].insert(pitch45[way].end(), it->second[0].pitch[way].begin(), it->second[0].pitch[way].end());
            roll45[way].insert(roll45[way].end(), it->second[0].roll[way].begin(), it->second[0].roll[way].end());
        }
    }
    for (const auto& [what, figures] : {std::pair{"pitch", &pitch45}, std::pair{"roll", &roll45}}) {
        std::printf("| %s error median <= 0.05", what);
        for (int way : {kRestAccel, kTurnAccel, kAlignedAccel}) {
            const double median = bench::percentile((*figures)[way], 0.5);
            std::printf(" | %.3f: %s", median, median <= 0.05 ? "met" : "**not met**");
        }
        std::printf(" |\n");
    }

    std::printf(
        "\n### Without a brick: the gravity method (%d free readings, %d still poses of %d readings: the six sides "
        "and six corners, each up to 15 deg off and at a random heading)\n\n"
        "Errors in the frame the method defines, the accelerometer's own (x along its x axis' sensitivity); "
        "'frame yaw' is that frame's heading against the brick's body, the constant a yaw trim removes. Beside it "
        "hybrid with the brick, (c') over the turn, in the body frame, and the hobby way on the gravity rows: the "
        "ellipsoid fit (MotionCal's, Magneto's) with the accelerometer as it reads. Median / 90th pct.\n\n"
        "| incl. | tilts up to | gravity: heading | hybrid (c'): heading | ratio of medians | ellipsoid + raw "
        "accelerometer: heading | gravity: pitch | gravity: roll | gravity: expected (its own estimate) | frame yaw | "
        "refused |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n",
        kFreeReadings, kGravityPoses, kPoseReadings);
    for (std::size_t set = 0; set < kTiltLimits.size(); ++set)
        for (auto& [inclination, result] : results) {
            const GravityResult& g = result.gravity;
            const double gravity_median = bench::percentile(g.heading[set], 0.5);
            const double hybrid_median = bench::percentile(result.methods["hybrid"][set].heading[kTurnAccel], 0.5);
            std::printf("| %.0f | %.0f | %s | %s | %.2f%s | %s | %s | %s | %s | %s | %d |\n", inclination,
                        kTiltLimits[set], cell(g.heading[set]).c_str(),
                        cell(result.methods["hybrid"][set].heading[kTurnAccel]).c_str(), gravity_median / hybrid_median,
                        set == 0 ? (gravity_median <= 1.5 * hybrid_median ? " (<= 1.5: met)" : " (<= 1.5: **not met**)")
                                 : "",
                        cell(g.hobby_heading[set]).c_str(), cell(g.pitch[set]).c_str(), cell(g.roll[set]).c_str(), cell(g.expected).c_str(),
                        cell(g.frame_yaw).c_str(), g.refused);
        }

    const Timing timing = time_sample_path(seed);
    std::printf("\n### The per-sample path (compute_sample + body_specific_force + the tilt monitor + apply_tilt)\n\n");
    std::printf("Best of 5 runs of 1e6 samples each (1024 recorded readings cycled), one thread.\n\n");
    std::printf(
        "| path ns/sample | compute_sample alone | floor: the two 3x3 products alone | path / floor | target < 2000 ns "
        "|\n"
        "|---|---|---|---|---|\n");
    std::printf("| %.1f | %.1f | %.1f | %.0f | %s |\n", timing.path_ns, timing.compass_ns, timing.floor_ns,
                timing.path_ns / timing.floor_ns, timing.path_ns < 2000.0 ? "met" : "**not met**");
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("\nseed %llu%s, simulation %.1f s, run time %.1f s\n", static_cast<unsigned long long>(seed),
                ideal_user ? ", ideal user (MAGCALD_BENCH_IDEAL_USER=1)" : "", simulation_s, total);
    return 0;
}
