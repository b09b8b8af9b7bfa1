// Disturbance detection: is the measured field the Earth's, or has a motor, a magnet or a
// steel beam come near? The field's strength is compared with a reference (the World Magnetic
// Model's at the daemon's location, else the calibration's mean field) and its level
// inclination with the model's. Pure and clock-injected (monotonic microseconds are given), so
// the thresholds, the hold time and the hysteresis are tested without waiting.
//
// The rule:
//   - a sample departs when |F/F_ref - 1| > strength limit or |I - I_ref| > inclination limit
//     (a part whose reference is unknown is not judged);
//   - disturbed is entered when every sample has departed for `hold_usec` (since the first of
//     them), and left when every sample has been back within `leave_share` of both limits for
//     `hold_usec`: between leave_share * limit and the limit nothing changes (hysteresis), so a
//     field sitting at the limit does not make the state flap;
//   - reset() (no valid sample: saturated, no device) forgets everything: not disturbed.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace magcald {

inline constexpr double kDefaultDisturbancePercent = 10.0;
// A stray field of 10 % of the Earth's at right angles turns the field by atan(0.1) = 5.71 deg:
// the inclination limit that matches a strength limit (default_inclination_limit_deg).
double default_inclination_limit_deg(double strength_limit_percent);
inline constexpr std::uint64_t kDefaultDisturbanceHoldUsec = 1'000'000;
inline constexpr double kDisturbanceLeaveShare = 0.8;
// While disturbed, the figures StateDetail shows are refreshed at most this often.
inline constexpr std::uint64_t kDisturbanceDetailRefreshUsec = 1'000'000;

struct DisturbanceLimits {
    double strength_percent = kDefaultDisturbancePercent;  // infinity: strength not judged
    double inclination_deg = default_inclination_limit_deg(kDefaultDisturbancePercent);  // infinity: not judged
    std::uint64_t hold_usec = kDefaultDisturbanceHoldUsec;
    double leave_share = kDisturbanceLeaveShare;  // in (0, 1]
};

// What the field should be. A part that is nullopt is not judged.
struct FieldReference {
    std::optional<double> strength_ut;
    std::optional<double> inclination_deg;
    std::string strength_origin;  // for the words: "the World Magnetic Model", "the calibration"
};

// How one sample compares with the reference; NaN where there is no reference (or no sample).
struct FieldDeparture {
    double strength_ut = std::numeric_limits<double>::quiet_NaN();
    double strength_percent = std::numeric_limits<double>::quiet_NaN();  // 100 (F - F_ref) / F_ref, signed
    double inclination_deg = std::numeric_limits<double>::quiet_NaN();   // measured
    double inclination_change_deg = std::numeric_limits<double>::quiet_NaN();  // I - I_ref, signed
};

class DisturbanceMonitor {
public:
    explicit DisturbanceMonitor(const DisturbanceLimits& limits = {}) : limits_(limits) {}

    void set_limits(const DisturbanceLimits& limits) { limits_ = limits; }
    const DisturbanceLimits& limits() const { return limits_; }
    // A new reference applies from the next sample; the timers and the state are kept. A
    // reference with neither part resets the monitor (nothing can be judged).
    void set_reference(FieldReference reference);
    const FieldReference& reference() const { return reference_; }
    bool judging() const { return reference_.strength_ut || reference_.inclination_deg; }

    // One valid sample at `now_usec` (monotonic): its field strength (uT) and level inclination
    // (deg). Returns true when disturbed() changed.
    bool observe(std::uint64_t now_usec, double strength_ut, double inclination_deg);
    // No valid sample: forgets the timers and the state (not disturbed), departure NaN.
    void reset();

    bool disturbed() const { return disturbed_; }
    // The last sample departs from the reference (beyond a limit), disturbed or not yet: what
    // the attitude filter leaves out at once, before the hold has passed.
    bool departing() const { return departs(departure_); }
    // The last sample's departure.
    const FieldDeparture& departure() const { return departure_; }
    // While disturbed: words for StateDetail with the figures (taken when the state was entered,
    // refreshed at most every kDisturbanceDetailRefreshUsec); empty otherwise.
    const std::string& detail() const { return detail_; }

private:
    bool departs(const FieldDeparture& d) const;
    bool back_within(const FieldDeparture& d) const;
    void describe(std::uint64_t now_usec);

    DisturbanceLimits limits_;
    FieldReference reference_;
    FieldDeparture departure_;
    bool disturbed_ = false;
    std::optional<std::uint64_t> departing_since_;  // not disturbed: the first of the departing samples
    std::optional<std::uint64_t> within_since_;     // disturbed: the first of the samples back within
    std::uint64_t described_at_ = 0;
    std::string detail_;
};

// The StateDetail words for a departure, e.g. "the field is 62.1 uT, 25.3 % above the 49.6 uT
// expected from the World Magnetic Model; inclination 72.4 deg, 5.3 deg steeper than the
// expected 67.1 deg (limits 10 % and 5.7 deg): a magnet, a motor or steel near the sensor? The
// heading may be wrong."
std::string describe_disturbance(const FieldDeparture& departure, const FieldReference& reference,
                                 const DisturbanceLimits& limits);

}  // namespace magcald
