// Can the accelerometer's tilt be trusted? At rest an accelerometer measures gravity alone and
// gives the vertical exactly; a body that accelerates adds its acceleration, which tilts the
// apparent vertical by atan(a_h) (0.1 g: 5.7 degrees) while |f| changes by only 0.5 %
// (tilt.md section 4, "Motion"). So the magnitude alone is not enough: a sample is steady when
// its magnitude is near the reference AND the spread of the readings over a short window is
// small (PX4's still detection uses a dispersion too; a sliding window, not an exponential one,
// so that the tilt is trusted again a window's length after a move ends, not seconds later).
//
// While steady the tilt comes from the readings smoothed over `smoothing_usec` (the noise of
// one reading, 3.3 mg on an MPU6050 at 44 Hz, is 0.19 degrees of tilt and up to 0.4 degrees of
// heading at 65 degrees of dip; a turn about the vertical does not move gravity in the body
// frame, so the smoothing costs a turning compass nothing). When the body accelerates the last
// steady tilt is held for `hold_usec`, then dropped: no heading rather than one from a tilt
// that nothing measures any more (the gyroscope, a later step, will carry it through). The tilt
// held is the steady one of kHoldLookbackUsec before the motion was seen: a motion's first
// readings pass the test (the window's spread rises over a few readings) and would otherwise
// be in it. A constant acceleration cannot be told from a tilt by an accelerometer alone (its
// spread is zero once it is constant): that, too, is the gyroscope's part.
//
// Pure and clock-injected (monotonic microseconds are given), like the disturbance monitor.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

namespace magcald {

inline constexpr std::uint64_t kHoldLookbackUsec = 100'000;

struct TiltLimits {
    // |f| may depart this far from the reference magnitude (g).
    double magnitude_tolerance_g = 0.05;
    // The readings' RMS dispersion about their exponential mean may reach this (g, the length of
    // the deviation vector). An MPU6050 at rest shows about 0.006 g (3.3 mg per axis).
    double spread_limit_g = 0.03;
    std::uint64_t spread_window_usec = 250'000;   // the sliding window the spread is taken over
    std::uint64_t smoothing_usec = 250'000;       // the steady tilt's time constant
    std::uint64_t hold_usec = 2'000'000;          // how long an accelerating body keeps its last steady tilt
    // The magnitude a steady accelerometer reads: 1 g once it is calibrated. Uncalibrated
    // (nullopt) its scale and offsets make it read up to about 1.1 g at rest, so the reference is
    // learnt from the steady readings (within 0.8 to 1.2 g).
    std::optional<double> reference_g = 1.0;
};

enum class TiltTrust {
    Unknown,   // no reading yet, or accelerating for longer than the hold: no tilt
    Steady,    // the readings are gravity: the tilt is measured
    Holding,   // accelerating (or saturated): the last steady tilt, for at most hold_usec
};

// "unknown", "steady", "holding": the D-Bus TiltState property's words.
const char* tilt_trust_name(TiltTrust trust);

class TiltMonitor {
public:
    explicit TiltMonitor(const TiltLimits& limits = {}) : limits_(limits) {}

    void set_limits(const TiltLimits& limits);
    // One calibrated specific force (body frame, g) at `now_usec`.
    void observe(std::uint64_t now_usec, const Eigen::Vector3d& specific_force_g);
    // A reading that cannot be used (saturated, failed): not steady.
    void observe_unusable(std::uint64_t now_usec, const std::string& why);
    void reset();

    TiltTrust trust() const { return trust_; }
    // The specific force the tilt is taken from: smoothed while steady, held while holding.
    std::optional<Eigen::Vector3d> gravity() const;
    // Words for a state other than steady ("accelerating: |f| 1.12 g, spread 0.08 g; holding the tilt
    // of 0.4 s ago"); empty while steady.
    const std::string& detail() const { return detail_; }
    double spread_g() const { return spread_g_; }
    double reference_g() const { return reference_g_; }

private:
    struct Stamped {
        std::uint64_t usec;
        Eigen::Vector3d value;
    };
    void update_spread(std::uint64_t now_usec, const Eigen::Vector3d& f);
    void remember_steady(std::uint64_t now_usec);
    void become_unsteady(std::uint64_t now_usec, std::string why);

    TiltLimits limits_;
    TiltTrust trust_ = TiltTrust::Unknown;
    bool seen_ = false;
    std::uint64_t last_usec_ = 0;
    std::deque<Stamped> window_;                        // the readings of the last spread_window_usec
    Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();     // of window_'s readings
    double sum_squares_ = 0.0;                          // of their squared lengths
    int updates_since_resum_ = 0;
    double spread_g_ = 0.0;
    Eigen::Vector3d steady_ = Eigen::Vector3d::Zero();  // smoothed steady specific force
    std::deque<Stamped> recent_steady_;                 // steady_ over the last kHoldLookbackUsec
    Eigen::Vector3d held_ = Eigen::Vector3d::Zero();    // what gravity() gives while holding
    bool have_steady_ = false;
    std::uint64_t last_steady_usec_ = 0;
    double reference_g_ = 1.0;
    bool reference_learnt_ = false;
    std::string detail_ = "no accelerometer reading yet";
};

}  // namespace magcald
