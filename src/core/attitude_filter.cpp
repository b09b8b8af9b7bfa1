#include "magcald/core/attitude_filter.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/heading.hpp"
#include "magcald/core/tilt.hpp"
#include "magcald/core/units.hpp"

#include "Fusion/Fusion.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace magcald {

namespace {
namespace attitude_detail {

FusionVector to_fusion(const Eigen::Vector3d& v) {
    FusionVector out{};
    out.axis.x = static_cast<float>(v.x());
    out.axis.y = static_cast<float>(v.y());
    out.axis.z = static_cast<float>(v.z());
    return out;
}

Eigen::Vector3d from_fusion(const FusionVector& v) { return {v.axis.x, v.axis.y, v.axis.z}; }

// Fusion's NWU quaternion maps the sensor frame into the earth frame; our body frame has the
// sensor's axes (x forward, y left, z up), so it is the body -> NWU attitude as it stands.
// Normalised in double: Fusion normalises with a fast inverse square root (about 1e-3 off).
Eigen::Quaterniond from_fusion(const FusionQuaternion& q) {
    return Eigen::Quaterniond(q.element.w, q.element.x, q.element.y, q.element.z).normalized();
}

void require_setting(bool ok, const char* name, double value, const char* expected) {
    if (!ok) throw Error(fmt::format("attitude filter: {} is {}, expected {}", name, value, expected));
}

void check_settings(const AttitudeFilterSettings& s) {
    const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
    require_setting(std::isfinite(s.sample_rate_hz) && s.sample_rate_hz > 0.0, "sample_rate_hz", s.sample_rate_hz,
                    "a finite number > 0");
    const std::array<std::pair<const char*, double>, 14> rest = {{
        {"gain", s.gain},
        {"mahony_integral_gain", s.mahony_integral_gain},
        {"gyro_range_dps", s.gyro_range_dps},
        {"acceleration_rejection_deg", s.acceleration_rejection_deg},
        {"magnetic_rejection_deg", s.magnetic_rejection_deg},
        {"rejection_timeout_s", s.rejection_timeout_s},
        {"bias_still_threshold_dps", s.bias_still_threshold_dps},
        {"bias_still_period_s", s.bias_still_period_s},
        {"rate_of_turn_time_constant_s", s.rate_of_turn_time_constant_s},
        {"field_hold_s", s.field_hold_s},
        {"rest_window_s", s.rest_window_s},
        {"rest_gyro_spread_dps", s.rest_gyro_spread_dps},
        {"rest_accel_spread_g", s.rest_accel_spread_g},
        {"rest_field_turn_deg", s.rest_field_turn_deg},
    }};
    require_setting(s.rest_share > 0.0 && s.rest_share <= 1.0, "rest_share", s.rest_share, "in (0, 1]");
    for (const auto& [name, value] : rest) require_setting(non_negative(value), name, value, "a finite number >= 0");
}

FusionAhrsSettings fusion_ahrs_settings(const AttitudeFilterSettings& s) {
    return FusionAhrsSettings{
        .sampleRate = static_cast<float>(s.sample_rate_hz),
        .convention = FusionConventionNwu,
        .gain = static_cast<float>(s.gain),
        .gyroscopeRange = static_cast<float>(s.gyro_range_dps),
        .accelerationRejection = static_cast<float>(s.acceleration_rejection_deg),
        .magneticRejection = static_cast<float>(s.magnetic_rejection_deg),
        .rejectionTimeout = static_cast<float>(s.rejection_timeout_s),
    };
}

FusionBiasSettings fusion_bias_settings(const AttitudeFilterSettings& s) {
    return FusionBiasSettings{
        .sampleRate = static_cast<float>(s.sample_rate_hz),
        .stationaryThreshold = static_cast<float>(s.bias_still_threshold_dps),
        .stationaryPeriod = static_cast<float>(s.bias_still_period_s),
    };
}

MahonySettings mahony_settings(const AttitudeFilterSettings& s) {
    return MahonySettings{
        .sample_rate_hz = s.sample_rate_hz,
        .proportional_gain = s.gain,
        .integral_gain = s.track_gyro_bias ? s.mahony_integral_gain : 0.0,
        .gyro_range_dps = s.gyro_range_dps,
        .acceleration_rejection_deg = s.acceleration_rejection_deg,
        .magnetic_rejection_deg = s.magnetic_rejection_deg,
        .rejection_timeout_s = s.rejection_timeout_s,
    };
}

bool usable_field(const std::optional<Eigen::Vector3d>& field) {
    return field && field->allFinite() && !field->isZero(0.0);
}

// What one algorithm step reports to the wrapper.
struct StepResult {
    Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
    Eigen::Vector3d corrected_gyro_dps = Eigen::Vector3d::Zero();
    bool starting_up = true;
    bool accelerometer_ignored = false;
    bool magnetometer_ignored = false;
};

}  // namespace attitude_detail
}  // namespace

// Named, not anonymous: AttitudeFilter::Impl holds one.
namespace attitude_rest {

// A direction's trend over a window: the least-squares line through its unit vectors against
// the sample index, from running sums; its slope times the window is the turn. Every sample
// counts, not just the ends: a magnetometer at 8 Hz leaves one or two readings in a window's
// first tenth, and at the HMC5883L's 2 mG (0.2 deg of direction a reading) two such ends
// differed by more than rest_field_turn_deg in half the windows of a board lying still, and
// hid a 1 deg/s turn in 1.5 % of them (the unit test's 2000 windows; the line: 31 % and 0.1 %).
class DirectionTrend {
public:
    void add(double index, const Eigen::Vector3d& direction) {
        const Eigen::Vector3d u = direction.normalized();
        if (!u.allFinite()) return;
        ++n_;
        index_sum_ += index;
        index_squares_ += index * index;
        sum_ += u;
        index_weighted_ += index * u;
    }
    // Three points at least: a slope from two readings is all noise.
    bool known() const { return n_ >= 3 && index_spread() > 0.0; }
    // Degrees over `samples` indices (the window's length).
    double turn_deg(double samples) const { return slope().norm() * samples * kRadToDeg; }

private:
    double index_spread() const { return index_squares_ - index_sum_ * index_sum_ / n_; }
    Eigen::Vector3d index_covariance() const { return index_weighted_ - index_sum_ * sum_ / n_; }
    Eigen::Vector3d slope() const { return index_covariance() / index_spread(); }

    int n_ = 0;
    double index_sum_ = 0.0;
    double index_squares_ = 0.0;
    Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d index_weighted_ = Eigen::Vector3d::Zero();
};

// The rest detector's window (AttitudeFilterSettings::rest_window_s): sums for the mean and
// spread of the gyroscope and the accelerometer, and the trends of gravity's and the field's
// directions. The two directions together see a turn about any axis: the field one about the
// vertical, gravity one about the field.
class RestWindow {
public:
    // Returns the window's mean rate when it just completed as rest; nullopt otherwise.
    std::optional<Eigen::Vector3d> add(const Eigen::Vector3d& gyro, const Eigen::Vector3d& force,
                                       const Eigen::Vector3d* field, int window_samples,
                                       const AttitudeFilterSettings& s) {
        gyro_sum_ += gyro;
        gyro_squares_ += gyro.cwiseProduct(gyro);
        force_sum_ += force;
        force_squares_ += force.squaredNorm();
        gravity_.add(count_, force);
        if (field) field_.add(count_, *field);
        if (++count_ < window_samples) return std::nullopt;
        const double n = count_;
        const Eigen::Vector3d mean = gyro_sum_ / n;
        const double gyro_spread = (gyro_squares_ / n - mean.cwiseProduct(mean)).cwiseMax(0.0).cwiseSqrt().maxCoeff();
        const double force_spread = std::sqrt(std::max(0.0, force_squares_ / n - (force_sum_ / n).squaredNorm()));
        const bool turned = turned_past(gravity_, n, s) || turned_past(field_, n, s);
        const bool field_known = field_.known();
        *this = RestWindow{};
        // Written so that a NaN (a finite rate past the sums' range) is never rest either.
        if (!(gyro_spread <= s.rest_gyro_spread_dps) || !(force_spread <= s.rest_accel_spread_g)) return std::nullopt;
        if (!mean.allFinite() || mean.cwiseAbs().maxCoeff() > s.gyro_range_dps) return std::nullopt;
        // Without a field nothing tells a steady slow turn about the vertical from a bias: not rest.
        if (!field_known || turned) return std::nullopt;
        return mean;
    }

private:
    // Written so that a NaN turns.
    static bool turned_past(const DirectionTrend& trend, double samples, const AttitudeFilterSettings& s) {
        return trend.known() && !(trend.turn_deg(samples) <= s.rest_field_turn_deg);
    }

    Eigen::Vector3d gyro_sum_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d gyro_squares_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d force_sum_ = Eigen::Vector3d::Zero();
    double force_squares_ = 0.0;
    DirectionTrend gravity_;
    DirectionTrend field_;
    int count_ = 0;
};

}  // namespace attitude_rest

std::string_view filter_state_word(FilterState state) {
    switch (state) {
        case FilterState::Initialising: return "initialising";
        case FilterState::Running: return "running";
        case FilterState::Accelerating: return "accelerating";
        case FilterState::MagneticallyDisturbed: return "magnetically-disturbed";
    }
    return "unknown";
}

std::string_view attitude_algorithm_word(AttitudeAlgorithm algorithm) {
    switch (algorithm) {
        case AttitudeAlgorithm::Fusion: return "fusion";
        case AttitudeAlgorithm::Mahony: return "mahony";
    }
    return "unknown";
}

AttitudeFilterSettings fusion_recommended_settings(double sample_rate_hz, double gyro_range_dps) {
    AttitudeFilterSettings settings;
    settings.algorithm = AttitudeAlgorithm::Fusion;
    settings.sample_rate_hz = sample_rate_hz;
    settings.gain = 0.5;
    settings.gyro_range_dps = gyro_range_dps;
    settings.acceleration_rejection_deg = 10.0;
    settings.magnetic_rejection_deg = 10.0;
    settings.rejection_timeout_s = 5.0;
    settings.track_gyro_bias = true;
    // FusionBias's own defaults (fusionBiasDefaultSettings).
    settings.bias_still_threshold_dps = 3.0;
    settings.bias_still_period_s = 3.0;
    return settings;
}

struct AttitudeFilter::Impl {
    explicit Impl(const AttitudeFilterSettings& s) : settings(s), mahony(attitude_detail::mahony_settings(s)) {
        const FusionAhrsSettings ahrs_settings = attitude_detail::fusion_ahrs_settings(s);
        FusionAhrsInitialise(&ahrs);
        FusionAhrsSetSettings(&ahrs, &ahrs_settings);
        FusionAhrsRestart(&ahrs);   // the counters take the new timeout
        const FusionBiasSettings bias_settings = attitude_detail::fusion_bias_settings(s);
        FusionBiasInitialise(&bias);
        FusionBiasSetSettings(&bias, &bias_settings);
    }

    void restart();
    void restart_ramp_keeping_attitude();
    bool starting_up() const;
    bool bias_known() const;
    Eigen::Vector3d gyro_bias_dps() const;
    void use_gyro_bias(const Eigen::Vector3d& bias_dps);
    void learn_bias_at_rest(const ImuSample& sample, double dt_s, bool field_disturbed);
    std::optional<Eigen::Vector3d> field_for_update(const ImuSample& sample, double dt_s, bool field_disturbed);
    attitude_detail::StepResult step_fusion(const ImuSample& sample, const std::optional<Eigen::Vector3d>& field,
                                            double dt_s);
    attitude_detail::StepResult step_mahony(const ImuSample& sample, const std::optional<Eigen::Vector3d>& field,
                                            double dt_s);
    void follow_rate_of_turn(const attitude_detail::StepResult& step, double dt_s);
    FilterState state_of(const attitude_detail::StepResult& step, bool field_used, bool field_disturbed) const;

    AttitudeFilterSettings settings;
    FusionAhrs ahrs{};
    FusionBias bias{};
    MahonyFilter mahony;
    attitude_rest::RestWindow rest;
    long rest_windows = 0;
    bool bias_seeded = false;  // set_gyro_bias_dps gave one (calibrate's): the first window only refines it

    Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
    Eigen::Vector3d held_field = Eigen::Vector3d::Zero();
    double held_field_age_s = 0.0;
    bool holding_field = false;
    bool field_seen = false;
    double rate_of_turn_dps = 0.0;
    bool rate_of_turn_primed = false;
    FilterState state = FilterState::Initialising;
    long updates = 0;
    long skipped = 0;
};

void AttitudeFilter::Impl::restart() {
    FusionAhrsRestart(&ahrs);
    mahony.restart();
    attitude = Eigen::Quaterniond::Identity();
    holding_field = false;
    field_seen = false;
    rate_of_turn_dps = 0.0;
    rate_of_turn_primed = false;
    state = FilterState::Initialising;
}

// The first field after the ramp is over (the magnetometer late, or back after a restart of
// its own): the heading so far is the gyroscope's from wherever it started, possibly 180 deg
// off, which the running gain (0.1: a 10 s time constant) would take most of a minute to
// correct. Running the ramp again (Fusion's soft restart: the attitude kept) corrects it in
// the ramp's 3 s, as at a normal start.
void AttitudeFilter::Impl::restart_ramp_keeping_attitude() {
    const FusionQuaternion kept = FusionAhrsGetQuaternion(&ahrs);
    FusionAhrsRestart(&ahrs);
    FusionAhrsSetQuaternion(&ahrs, kept);
    mahony.restart_ramp();
}

bool AttitudeFilter::Impl::starting_up() const {
    return settings.algorithm == AttitudeAlgorithm::Fusion ? FusionAhrsGetFlags(&ahrs).startup : mahony.starting_up();
}

Eigen::Vector3d AttitudeFilter::Impl::gyro_bias_dps() const {
    return settings.algorithm == AttitudeAlgorithm::Fusion ? attitude_detail::from_fusion(FusionBiasGetOffset(&bias))
                                                           : mahony.gyro_bias_dps();
}

std::optional<Eigen::Vector3d> AttitudeFilter::Impl::field_for_update(const ImuSample& sample, double dt_s,
                                                                      bool field_disturbed) {
    // The caller's check outranks the filter's own: a field it calls disturbed is neither used
    // (FusionAhrsUpdate without a field, as FusionAhrsUpdateNoMagnetometer does, but without
    // its zeroing of the heading during start-up) nor held for the next updates.
    if (field_disturbed) {
        holding_field = false;
        return std::nullopt;
    }
    if (attitude_detail::usable_field(sample.field)) {
        held_field = *sample.field;
        held_field_age_s = 0.0;
        holding_field = settings.field_hold_s > 0.0;
        return held_field;
    }
    if (!holding_field) return std::nullopt;
    held_field_age_s += dt_s;
    if (held_field_age_s > settings.field_hold_s) {
        holding_field = false;
        return std::nullopt;
    }
    // A field fixed in the world, seen from a body that turned at the gyroscope's rate for dt:
    // it turns the other way in the body frame. (Held in the body frame, not the world, so the
    // filter's own corrections do not feed back into the "measurement".)
    const Eigen::Vector3d rate_rad = (sample.gyro_dps - gyro_bias_dps()) * kDegToRad;
    const double angle = rate_rad.norm() * dt_s;
    if (angle > 0.0) held_field = Eigen::AngleAxisd(-angle, rate_rad.normalized()) * held_field;
    return held_field;
}

attitude_detail::StepResult AttitudeFilter::Impl::step_fusion(const ImuSample& sample,
                                                              const std::optional<Eigen::Vector3d>& field, double dt_s) {
    using namespace attitude_detail;
    FusionVector gyro = to_fusion(sample.gyro_dps);
    // FusionBias learns only when asked to and the rest detector is off: it takes any rate under
    // its threshold held for its period as bias, a slow steady turn too, which the rest detector
    // tells apart by the field. A stored or detected bias is removed either way.
    const bool fusion_bias_learns = settings.track_gyro_bias && settings.rest_window_s == 0.0;
    gyro = fusion_bias_learns ? FusionBiasUpdate(&bias, gyro) : FusionVectorSubtract(gyro, FusionBiasGetOffset(&bias));
    FusionAhrsSetSamplePeriod(&ahrs, static_cast<float>(dt_s));
    FusionAhrsUpdate(&ahrs, gyro, to_fusion(sample.specific_force_g), field ? to_fusion(*field) : FusionVector{});
    const FusionAhrsInternalStates internal = FusionAhrsGetInternalStates(&ahrs);
    return StepResult{
        .attitude = from_fusion(FusionAhrsGetQuaternion(&ahrs)),
        .corrected_gyro_dps = from_fusion(gyro),
        .starting_up = FusionAhrsGetFlags(&ahrs).startup,
        .accelerometer_ignored = internal.accelerometerIgnored,
        .magnetometer_ignored = internal.magnetometerIgnored,
    };
}

attitude_detail::StepResult AttitudeFilter::Impl::step_mahony(const ImuSample& sample,
                                                              const std::optional<Eigen::Vector3d>& field, double dt_s) {
    mahony.update(sample.gyro_dps, sample.specific_force_g, field, dt_s);
    return attitude_detail::StepResult{
        .attitude = mahony.attitude(),
        .corrected_gyro_dps = mahony.corrected_gyro_dps(),
        .starting_up = mahony.starting_up(),
        .accelerometer_ignored = mahony.accelerometer_ignored(),
        .magnetometer_ignored = mahony.magnetometer_ignored(),
    };
}

// The rate about the vertical: the body rate taken into the world, its up component negated
// (turning to starboard is clockwise seen from above, a negative turn about up). A first-order
// low-pass of rate_of_turn_time_constant_s; it starts from the first rate after a restart.
void AttitudeFilter::Impl::follow_rate_of_turn(const attitude_detail::StepResult& step, double dt_s) {
    const double rate = -(step.attitude * step.corrected_gyro_dps).z();
    const double time_constant = settings.rate_of_turn_time_constant_s;
    if (!rate_of_turn_primed || time_constant == 0.0) {
        rate_of_turn_dps = rate;
        rate_of_turn_primed = true;
        return;
    }
    rate_of_turn_dps += (rate - rate_of_turn_dps) * dt_s / (time_constant + dt_s);
}

bool AttitudeFilter::Impl::bias_known() const {
    return bias_seeded || rest_windows > 0 || !settings.track_gyro_bias || settings.rest_window_s == 0.0;
}

FilterState AttitudeFilter::Impl::state_of(const attitude_detail::StepResult& step, bool field_used,
                                           bool field_disturbed) const {
    // No field yet: the heading is the gyroscope's integral from an arbitrary start. No bias
    // yet: every deg/s of it is about 20 deg of heading at gain 0.05 (an MPU6050's is up to
    // 20 deg/s), so the filter's heading is not one to publish until a rest (or calibrate's
    // stored bias) has given it.
    if (step.starting_up || !field_seen || !bias_known()) return FilterState::Initialising;
    // Fusion's own rejection sets magnetometerIgnored only for an update that had a field.
    if (field_disturbed || (field_used && step.magnetometer_ignored)) return FilterState::MagneticallyDisturbed;
    if (step.accelerometer_ignored) return FilterState::Accelerating;
    return FilterState::Running;
}

AttitudeFilter::AttitudeFilter(AttitudeFilterSettings settings) {
    attitude_detail::check_settings(settings);
    impl_ = std::make_unique<Impl>(settings);
}

AttitudeFilter::~AttitudeFilter() = default;
AttitudeFilter::AttitudeFilter(const AttitudeFilter& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
AttitudeFilter& AttitudeFilter::operator=(const AttitudeFilter& other) {
    if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
    return *this;
}
AttitudeFilter::AttitudeFilter(AttitudeFilter&& other) noexcept = default;
AttitudeFilter& AttitudeFilter::operator=(AttitudeFilter&& other) noexcept = default;

// Both algorithms remove the same bias: whichever runs, the other is ready to take over.
void AttitudeFilter::Impl::use_gyro_bias(const Eigen::Vector3d& bias_dps) {
    FusionBiasSetOffset(&bias, attitude_detail::to_fusion(bias_dps));
    mahony.set_gyro_bias_dps(bias_dps);
}

void AttitudeFilter::Impl::learn_bias_at_rest(const ImuSample& sample, double dt_s, bool field_disturbed) {
    if (settings.rest_window_s <= 0.0 || !settings.track_gyro_bias) return;
    const int window = std::max(10, static_cast<int>(std::lround(settings.rest_window_s / dt_s)));
    const Eigen::Vector3d* usable =
        attitude_detail::usable_field(sample.field) && !field_disturbed ? &*sample.field : nullptr;
    const std::optional<Eigen::Vector3d> mean = rest.add(sample.gyro_dps, sample.specific_force_g, usable, window, settings);
    if (!mean) return;
    // The first window of rest sets the bias (an unknown one may be 20 deg/s); later ones move it
    // a share of the way: a window at the very start of a slow motion passes the tests with some
    // of the motion in its mean, and one such window alone must not set the bias (at gain 0.05
    // each 0.1 deg/s wrong is 2 deg of heading); the bias's drift with temperature is still
    // followed within a few windows.
    const double share = rest_windows == 0 && !bias_seeded ? 1.0 : settings.rest_share;
    const Eigen::Vector3d old_bias = gyro_bias_dps();
    const Eigen::Vector3d new_bias = old_bias + share * (*mean - old_bias);
    use_gyro_bias(new_bias);
    ++rest_windows;
    // The attitude so far was integrated with the old bias: a large change runs the start-up
    // ramp again (the attitude kept), as a late first field does, rather than leave the error to
    // the running gain's 20 s. Also during the ramp: its high gain then works with the right bias
    // for all its 3 s.
    if ((new_bias - old_bias).norm() > 0.5) restart_ramp_keeping_attitude();
}

void AttitudeFilter::update(const ImuSample& sample, double dt_s, bool field_disturbed) {
    Impl& f = *impl_;
    // Skipped, not restarted: one bad transfer should not cost the 3 s ramp, and a NaN fed to
    // Fusion would stay in its quaternion for good.
    if (!std::isfinite(dt_s) || dt_s <= 0.0 || !sample.gyro_dps.allFinite() || !sample.specific_force_g.allFinite()) {
        ++f.skipped;
        return;
    }
    const std::optional<Eigen::Vector3d> field = f.field_for_update(sample, dt_s, field_disturbed);
    f.learn_bias_at_rest(sample, dt_s, field_disturbed);
    if (field && !f.field_seen) {
        f.field_seen = true;
        if (!f.starting_up()) f.restart_ramp_keeping_attitude();
    }
    const attitude_detail::StepResult step = f.settings.algorithm == AttitudeAlgorithm::Fusion
                                                 ? f.step_fusion(sample, field, dt_s)
                                                 : f.step_mahony(sample, field, dt_s);
    // Finite inputs can still overflow Fusion's floats (a rate of 1e39 deg/s): start again
    // rather than publish, or keep integrating, a NaN.
    if (!step.attitude.coeffs().allFinite()) {
        f.restart();
        ++f.skipped;
        return;
    }
    f.attitude = step.attitude;
    f.follow_rate_of_turn(step, dt_s);
    f.state = f.state_of(step, field.has_value(), field_disturbed);
    ++f.updates;
}

void AttitudeFilter::restart() { impl_->restart(); }

Eigen::Quaterniond AttitudeFilter::attitude() const { return impl_->attitude; }

double AttitudeFilter::heading_deg() const {
    const Eigen::Vector3d x = impl_->attitude * Eigen::Vector3d::UnitX();
    return wrap_degrees(std::atan2(-x.y(), x.x()) * kRadToDeg);  // west is +y: clockwise from north
}

double AttitudeFilter::pitch_deg() const {
    return tilt_from_specific_force(impl_->attitude.conjugate() * Eigen::Vector3d::UnitZ())->pitch_deg;
}

double AttitudeFilter::roll_deg() const {
    return tilt_from_specific_force(impl_->attitude.conjugate() * Eigen::Vector3d::UnitZ())->roll_deg;
}

double AttitudeFilter::rate_of_turn_dps() const { return impl_->rate_of_turn_dps; }
FilterState AttitudeFilter::state() const { return impl_->state; }
Eigen::Vector3d AttitudeFilter::gyro_bias_dps() const { return impl_->gyro_bias_dps(); }

void AttitudeFilter::set_gyro_bias_dps(const Eigen::Vector3d& bias_dps) {
    if (!bias_dps.allFinite())
        throw Error(fmt::format("attitude filter: the gyroscope bias ({}, {}, {}) deg/s is not finite", bias_dps.x(),
                                bias_dps.y(), bias_dps.z()));
    impl_->use_gyro_bias(bias_dps);
    impl_->bias_seeded = true;
}

long AttitudeFilter::updates() const { return impl_->updates; }
long AttitudeFilter::skipped_samples() const { return impl_->skipped; }
long AttitudeFilter::rest_windows() const { return impl_->rest_windows; }
bool AttitudeFilter::bias_known() const { return impl_->bias_known(); }
const AttitudeFilterSettings& AttitudeFilter::settings() const { return impl_->settings; }

}  // namespace magcald
