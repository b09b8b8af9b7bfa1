#include "magcald/sim/motion_scenario.hpp"

#include "magcald/core/units.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace magcald::sim {
namespace {
namespace scenario_impl {  // a name of its own: the sim layer is compiled as unity batches

// A signal with its first two time derivatives.
struct Jet {
    double v = 0, d1 = 0, d2 = 0;
};

Jet operator+(const Jet& a, const Jet& b) { return {a.v + b.v, a.d1 + b.d1, a.d2 + b.d2}; }
Jet operator*(double k, const Jet& a) { return {k * a.v, k * a.d1, k * a.d2}; }
Jet operator*(const Jet& a, const Jet& b) {
    return {a.v * b.v, a.d1 * b.v + a.v * b.d1, a.d2 * b.v + 2 * a.d1 * b.d1 + a.v * b.d2};
}

// The quintic smootherstep S(x) = 6x^5 - 15x^4 + 10x^3 on [0, 1], its derivatives (both zero at
// the ends: a pulse made of it keeps its first two derivatives continuous) and its integral.
double smooth(double x) { return x * x * x * (10 + x * (-15 + 6 * x)); }
double smooth_d1(double x) { return 30 * x * x * (1 - x) * (1 - x); }
double smooth_d2(double x) { return 60 * x * (1 - x) * (1 - 2 * x); }
double smooth_integral(double x) { return x * x * x * x * (2.5 + x * (-3 + x)); }

// 0 before `start`, rising to 1 over `duration`, 1 after.
Jet ramp(double t, double start, double duration) {
    const double x = (t - start) / duration;
    if (x <= 0) return {};
    if (x >= 1) return {1, 0, 0};
    return {smooth(x), smooth_d1(x) / duration, smooth_d2(x) / (duration * duration)};
}

// A pulse's value (with derivatives) and its integral since its start.
struct PulseValue {
    // at() reads it (cppcheck does not follow the reads through the returned copies).
    // cppcheck-suppress unusedStructMember
    Jet value;
    double integral = 0;
};

PulseValue pulse_at(const ScenarioPulse& p, double t) {
    const double u = t - p.start, a = p.amplitude, r = p.rise;
    if (u <= 0) return {};
    if (u < r) {
        const double x = u / r;
        return {{a * smooth(x), a * smooth_d1(x) / r, a * smooth_d2(x) / (r * r)}, a * r * smooth_integral(x)};
    }
    if (u < r + p.hold) return {{a, 0, 0}, a * (r / 2 + (u - r))};
    if (u < 2 * r + p.hold) {
        const double x = (u - r - p.hold) / r;  // falling: S(1 - x) = 1 - S(x)
        return {{a * (1 - smooth(x)), -a * smooth_d1(x) / r, -a * smooth_d2(x) / (r * r)},
                a * (r / 2 + p.hold + r * (x - smooth_integral(x)))};
    }
    return {{}, p.integral()};
}

// The integrals of a train's pulses before each one.
std::vector<double> integrals_before(const std::vector<ScenarioPulse>& train) {
    std::vector<double> before;
    double sum = 0;
    for (const ScenarioPulse& pulse : train) {
        before.push_back(sum);
        sum += pulse.integral();
    }
    return before;
}

// The sum of a train of pulses that do not overlap, in time order: the value (with derivatives)
// and the integral since 0 (`before`: integrals_before(train)).
PulseValue train_at(const std::vector<ScenarioPulse>& train, const std::vector<double>& before, double t) {
    const auto after = std::upper_bound(train.begin(), train.end(), t,
                                        [](double time, const ScenarioPulse& p) { return time < p.start; });
    if (after == train.begin()) return {};
    const auto index = static_cast<std::size_t>(after - train.begin()) - 1;
    PulseValue current = pulse_at(train[index], t);
    current.integral += before[index];
    return current;
}

// amplitude * sin(2 pi hz (t - rest) + phase) under the envelope.
Jet oscillation(const ScenarioOscillation& o, double t, const Jet& envelope) {
    const double w = 2 * kPi * o.hz, phase = w * (t - MotionScenario::kRestSeconds) + o.phase_rad;
    const Jet wave{o.amplitude * std::sin(phase), o.amplitude * w * std::cos(phase),
                   -o.amplitude * w * w * std::sin(phase)};
    return envelope * wave;
}

// The angular rate and acceleration (world frame, rad/s and rad/s^2) of
// R = Rz(psi) Ry(theta) Rx(phi): each turn adds its rate along its axis as the turns before it
// have carried that axis, and d/dt (A v) = A v' + w_A x (A v) for a frame A turning at w_A.
struct Spin {
    Eigen::Vector3d rate = Eigen::Vector3d::Zero(), acceleration = Eigen::Vector3d::Zero();
};

Spin spin_of(const Jet& psi, const Jet& theta, const Jet& phi) {
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(psi.v, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d rzy = rz * Eigen::AngleAxisd(theta.v, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d w_z = psi.d1 * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d v_y = rz * (theta.d1 * Eigen::Vector3d::UnitY());
    const Eigen::Vector3d w_zy = w_z + v_y;
    const Eigen::Vector3d v_x = rzy * (phi.d1 * Eigen::Vector3d::UnitX());
    Spin spin;
    spin.rate = w_zy + v_x;
    spin.acceleration = psi.d2 * Eigen::Vector3d::UnitZ() + rz * (theta.d2 * Eigen::Vector3d::UnitY()) +
                        w_z.cross(v_y) + rzy * (phi.d2 * Eigen::Vector3d::UnitX()) + w_zy.cross(v_x);
    return spin;
}

double uniform_in(std::mt19937_64& rng, double low, double high) {
    return std::uniform_real_distribution<double>(low, high)(rng);
}

double random_sign(std::mt19937_64& rng) { return std::bernoulli_distribution(0.5)(rng) ? 1.0 : -1.0; }

ScenarioOscillation random_oscillation(std::mt19937_64& rng, double amplitude, double low_hz, double high_hz) {
    return {amplitude, uniform_in(rng, low_hz, high_hz), uniform_in(rng, 0, 2 * kPi)};
}

// The seed's stream for a kind: the disturbed boat rides the plain boat's.
std::uint64_t stream_of(ScenarioKind kind, std::uint64_t seed) {
    constexpr std::uint64_t kStride = 0x9E3779B97F4A7C15ull;  // splitmix64's increment
    const std::uint64_t index = kind == ScenarioKind::BoatDisturbed ? 0 : static_cast<std::uint64_t>(kind);
    return seed ^ (kStride * (index + 1));
}

double program_end_seconds() { return MotionScenario::kProgramHours * 3600.0; }

// Boat: 90 degree course changes after straight legs (fusion.md section 4's figures for the waves).
constexpr double kBoatLeverArmM = 3.0, kBoatSpeedMps = 3.0;
constexpr double kBoatTurnRateDps = 5.0, kBoatTurnRiseS = 4.0, kBoatTurnHoldS = 14.0;

void build_boat(ScenarioParameters& p, std::mt19937_64& rng) {
    p.roll_deg = random_oscillation(rng, 20.0, 0.1, 0.2);
    p.pitch_deg = random_oscillation(rng, 5.0, 0.2, 0.35);
    p.yaw_deg = random_oscillation(rng, 5.0, 0.03, 0.07);
    p.lever_arm_body_m = Eigen::Vector3d(0, 0, kBoatLeverArmM);
    // Under way over the ramp: 0.3 m/s^2 held 7 s between 3 s rises.
    p.speed_rate_mps2.push_back({MotionScenario::kRestSeconds, 3.0, 7.0, kBoatSpeedMps / 10.0});
    double t = MotionScenario::kRestSeconds + MotionScenario::kRampSeconds;
    while (t < program_end_seconds()) {
        const ScenarioPulse turn{t + uniform_in(rng, 20, 30), kBoatTurnRiseS, kBoatTurnHoldS,
                                 random_sign(rng) * kBoatTurnRateDps};
        p.course_rate_dps.push_back(turn);
        t = turn.end();
    }
}

// Car: v * omega = 0.3 g at 30 deg/s.
constexpr double kCarLateralG = 0.3, kCarTurnRateDps = 30.0, kCarBrakeG = 0.2, kCarStartG = 0.15;
constexpr double kCarTurnRiseS = 0.4, kCarSpeedRiseS = 0.4, kCarStopS = 2.0;

double car_speed_mps() { return kCarLateralG * MotionScenario::kStandardGravity / (kCarTurnRateDps * kDegToRad); }

// A pulse of `g` (signed) starting at `start` that changes the speed by `delta_mps`.
ScenarioPulse speed_change(double start, double g, double delta_mps) {
    const double a = g * MotionScenario::kStandardGravity;
    return {start, kCarSpeedRiseS, delta_mps / a - kCarSpeedRiseS, a};
}

void build_car(ScenarioParameters& p, std::mt19937_64& rng) {
    const double v = car_speed_mps();
    p.roll_deg_per_lateral_g = 4.0;
    p.pitch_deg_per_longitudinal_g = 2.0;
    // 90 degrees: the rate held for 90 / rate - rise seconds between its rises.
    const double hold = 90.0 / kCarTurnRateDps - kCarTurnRiseS;
    double t = MotionScenario::kRestSeconds;
    p.speed_rate_mps2.push_back(speed_change(t, kCarStartG, v));
    t = p.speed_rate_mps2.back().end();
    for (int cycle = 0; t < program_end_seconds(); ++cycle) {
        const ScenarioPulse turn{t + uniform_in(rng, 4, 8), kCarTurnRiseS, hold, random_sign(rng) * kCarTurnRateDps};
        p.course_rate_dps.push_back(turn);
        t = turn.end() + uniform_in(rng, 3, 6);
        if (cycle % 2 == 1) {
            p.speed_rate_mps2.push_back(speed_change(t, -kCarBrakeG, -v));
            p.speed_rate_mps2.push_back(speed_change(p.speed_rate_mps2.back().end() + kCarStopS, kCarStartG, v));
            t = p.speed_rate_mps2.back().end();
        }
    }
}

void build_walk(ScenarioParameters& p, std::mt19937_64& rng) {
    const double step_hz = uniform_in(rng, 1.2, 2.0);
    p.heave_g = {0.1, step_hz, uniform_in(rng, 0, 2 * kPi)};
    p.roll_deg = {5.0, step_hz / 2, uniform_in(rng, 0, 2 * kPi)};
    p.pitch_deg = random_oscillation(rng, 5.0, 0.3, 0.6);
    p.yaw_deg = random_oscillation(rng, 5.0, 0.03, 0.08);
    p.speed_rate_mps2.push_back({MotionScenario::kRestSeconds, 1.0, 0.4, 1.0});  // 1 m/s^2 for 1.4 s: 1.4 m/s
}

constexpr double kDisturbanceFraction = 0.2, kDisturbanceAzimuthDeg = 45.0;
constexpr double kDisturbanceStartS = 30.0, kDisturbanceSeconds = 3.0, kDisturbanceEdgeS = 0.25;

// The disturbance's envelope: 0 outside its window, 1 inside but for its smooth edges.
double disturbance_envelope(const ScenarioParameters& p, double t) {
    if (p.disturbance_seconds <= 0) return 0;
    const double start = p.disturbance_start_s, end = start + p.disturbance_seconds;
    if (t <= start || t >= end) return 0;
    return ramp(t, start, kDisturbanceEdgeS).v * (1.0 - ramp(t, end - kDisturbanceEdgeS, kDisturbanceEdgeS).v);
}

}  // namespace scenario_impl
}  // namespace

struct MotionScenario::Program {
    ScenarioParameters parameters;
    std::vector<double> course_before, speed_before;  // integrals_before of each train
};

std::optional<ScenarioKind> scenario_named(std::string_view name) {
    for (ScenarioKind kind : {ScenarioKind::Boat, ScenarioKind::Car, ScenarioKind::Walk, ScenarioKind::BoatDisturbed})
        if (scenario_name(kind) == name) return kind;
    return std::nullopt;
}

std::string_view scenario_name(ScenarioKind kind) {
    switch (kind) {
    case ScenarioKind::Boat: return "boat";
    case ScenarioKind::Car: return "car";
    case ScenarioKind::Walk: return "walk";
    case ScenarioKind::BoatDisturbed: return "boat-disturbed";
    }
    return "boat";
}

MotionScenario::MotionScenario(ScenarioKind kind, std::uint64_t seed, double field_ut) {
    using namespace scenario_impl;
    auto program = std::make_shared<Program>();
    ScenarioParameters* p = &program->parameters;
    p->kind = kind;
    std::mt19937_64 rng(stream_of(kind, seed));
    p->initial_heading_deg = uniform_in(rng, 0, 360);
    switch (kind) {
    case ScenarioKind::Boat:
    case ScenarioKind::BoatDisturbed: build_boat(*p, rng); break;
    case ScenarioKind::Car: build_car(*p, rng); break;
    case ScenarioKind::Walk: build_walk(*p, rng); break;
    }
    if (kind == ScenarioKind::BoatDisturbed) {
        p->disturbance_ut = kDisturbanceFraction * field_ut;
        p->disturbance_azimuth_deg = kDisturbanceAzimuthDeg;
        p->disturbance_start_s = kDisturbanceStartS;
        p->disturbance_seconds = kDisturbanceSeconds;
    }
    program->course_before = integrals_before(p->course_rate_dps);
    program->speed_before = integrals_before(p->speed_rate_mps2);
    program_ = std::move(program);
}

ScenarioKind MotionScenario::kind() const { return program_->parameters.kind; }
const ScenarioParameters& MotionScenario::parameters() const { return program_->parameters; }

ScenarioTruth MotionScenario::at(double seconds) const {
    using namespace scenario_impl;
    const ScenarioParameters& p = program_->parameters;
    const double t = std::max(seconds, 0.0);
    const Jet envelope = ramp(t, kRestSeconds, kRampSeconds);

    // Along the course: speed v and its rate; the course C (rad, clockwise) and its rate.
    const PulseValue speed = train_at(p.speed_rate_mps2, program_->speed_before, t);
    const PulseValue course_rate = train_at(p.course_rate_dps, program_->course_before, t);
    const double v = speed.integral;
    const Jet dv = speed.value;                      // v', v'', v'''
    const Jet course_rad_rate = kDegToRad * course_rate.value;  // C', C'', C'''
    const double course_rad = (p.initial_heading_deg + course_rate.integral) * kDegToRad;
    const Eigen::Vector3d ahead(std::cos(course_rad), -std::sin(course_rad), 0);  // NWU
    const Eigen::Vector3d starboard(-std::sin(course_rad), -std::cos(course_rad), 0);
    // Across the course: v C' (to starboard), with its derivatives for the car's tilt.
    const Jet lateral{v * course_rad_rate.v, dv.v * course_rad_rate.v + v * course_rad_rate.d1,
                      dv.d1 * course_rad_rate.v + 2 * dv.v * course_rad_rate.d1 + v * course_rad_rate.d2};
    const double g = kStandardGravity;

    // The angles (deg) with their derivatives.
    const Jet heading_deg = Jet{p.initial_heading_deg + course_rate.integral, course_rate.value.v, course_rate.value.d1} +
                            oscillation(p.yaw_deg, t, envelope);
    const Jet pitch_deg = oscillation(p.pitch_deg, t, envelope) + (p.pitch_deg_per_longitudinal_g / g) * dv;
    const Jet roll_deg = oscillation(p.roll_deg, t, envelope) + (-p.roll_deg_per_lateral_g / g) * lateral;

    // R = Rz(-heading) Ry(-pitch) Rx(roll), as euler_orientation.
    const Jet psi = -kDegToRad * heading_deg, theta = -kDegToRad * pitch_deg, phi = kDegToRad * roll_deg;
    const Eigen::Quaterniond q = Eigen::AngleAxisd(psi.v, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(theta.v, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(phi.v, Eigen::Vector3d::UnitX());
    const Spin spin = spin_of(psi, theta, phi);

    // The sensor's acceleration (m/s^2): the platform's, the rigid-body terms of its lever arm,
    // the walk's bobbing.
    const Eigen::Vector3d r = q * p.lever_arm_body_m;
    const Eigen::Vector3d platform = dv.v * ahead + lateral.v * starboard;
    const Eigen::Vector3d lever = spin.acceleration.cross(r) + spin.rate.cross(spin.rate.cross(r));
    const Eigen::Vector3d heave = Eigen::Vector3d::UnitZ() * (oscillation(p.heave_g, t, envelope).v * g);

    ScenarioTruth truth;
    truth.body_to_world = q;
    truth.angular_rate_body_dps = (q.conjugate() * spin.rate) * kRadToDeg;
    truth.linear_acceleration_world_g = (platform + lever + heave) / g;
    const double azimuth = p.disturbance_azimuth_deg * kDegToRad;
    truth.field_disturbance_world = Eigen::Vector3d(std::cos(azimuth), -std::sin(azimuth), 0) *
                                    (p.disturbance_ut * disturbance_envelope(p, seconds));
    truth.heading_deg = std::fmod(std::fmod(heading_deg.v, 360.0) + 360.0, 360.0);
    truth.pitch_deg = pitch_deg.v;
    truth.roll_deg = roll_deg.v;
    truth.rate_of_turn_dps = -spin.rate.z() * kRadToDeg;
    return truth;
}

SimTarget::Motion MotionScenario::motion(double start_seconds) const {
    return [scenario = *this, start_seconds](double s) { return scenario.at(s - start_seconds).body_to_world; };
}

SimTarget::Acceleration MotionScenario::acceleration(double start_seconds) const {
    return [scenario = *this, start_seconds](double s) {
        return scenario.at(s - start_seconds).linear_acceleration_world_g;
    };
}

SimTarget::FieldDisturbance MotionScenario::field_disturbance(double start_seconds) const {
    return [scenario = *this, start_seconds](double s) {
        return scenario.at(s - start_seconds).field_disturbance_world;
    };
}

}  // namespace magcald::sim
