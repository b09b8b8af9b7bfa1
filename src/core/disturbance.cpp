#include "magcald/core/disturbance.hpp"
#include "magcald/core/units.hpp"

#include <fmt/format.h>

#include <cmath>
#include <vector>

namespace magcald {
namespace {

// A departure's part is judged only when it is a number (it has a reference).
bool beyond(double value, double limit) { return std::isfinite(value) && std::abs(value) > limit; }
bool within(double value, double limit) { return !std::isfinite(value) || std::abs(value) < limit; }

std::string limit_text(double value, const char* unit) {
    return std::isinf(value) ? std::string("off") : fmt::format("{:.1f}{}", value, unit);
}

}  // namespace

double default_inclination_limit_deg(double strength_limit_percent) {
    if (std::isinf(strength_limit_percent)) return strength_limit_percent;
    return std::atan(strength_limit_percent / 100.0) * kRadToDeg;
}

void DisturbanceMonitor::set_reference(FieldReference reference) {
    reference_ = std::move(reference);
    if (!judging()) reset();
}

bool DisturbanceMonitor::departs(const FieldDeparture& d) const {
    return beyond(d.strength_percent, limits_.strength_percent) ||
           beyond(d.inclination_change_deg, limits_.inclination_deg);
}

bool DisturbanceMonitor::back_within(const FieldDeparture& d) const {
    return within(d.strength_percent, limits_.leave_share * limits_.strength_percent) &&
           within(d.inclination_change_deg, limits_.leave_share * limits_.inclination_deg);
}

void DisturbanceMonitor::describe(std::uint64_t now_usec) {
    detail_ = describe_disturbance(departure_, reference_, limits_);
    described_at_ = now_usec;
}

bool DisturbanceMonitor::observe(std::uint64_t now_usec, double strength_ut, double inclination_deg) {
    FieldDeparture d;
    d.strength_ut = strength_ut;
    d.inclination_deg = inclination_deg;
    if (reference_.strength_ut && *reference_.strength_ut > 0.0)
        d.strength_percent = 100.0 * (strength_ut - *reference_.strength_ut) / *reference_.strength_ut;
    if (reference_.inclination_deg) d.inclination_change_deg = inclination_deg - *reference_.inclination_deg;
    departure_ = d;

    if (!disturbed_) {
        if (!departs(d)) {
            departing_since_.reset();
            return false;
        }
        if (!departing_since_) departing_since_ = now_usec;
        if (now_usec - *departing_since_ < limits_.hold_usec) return false;
        disturbed_ = true;
        departing_since_.reset();
        within_since_.reset();
        describe(now_usec);
        return true;
    }
    if (!back_within(d)) {
        within_since_.reset();
        if (now_usec - described_at_ >= kDisturbanceDetailRefreshUsec) describe(now_usec);
        return false;
    }
    if (!within_since_) within_since_ = now_usec;
    if (now_usec - *within_since_ < limits_.hold_usec) return false;
    disturbed_ = false;
    within_since_.reset();
    detail_.clear();
    return true;
}

void DisturbanceMonitor::reset() {
    disturbed_ = false;
    departing_since_.reset();
    within_since_.reset();
    departure_ = {};
    detail_.clear();
}

std::string describe_disturbance(const FieldDeparture& departure, const FieldReference& reference,
                                 const DisturbanceLimits& limits) {
    std::vector<std::string> parts;
    if (reference.strength_ut && std::isfinite(departure.strength_percent)) {
        parts.push_back(fmt::format("the field is {:.1f} uT, {:.1f} % {} the {:.1f} uT expected from {}",
                                    departure.strength_ut, std::abs(departure.strength_percent),
                                    departure.strength_percent >= 0.0 ? "above" : "below", *reference.strength_ut,
                                    reference.strength_origin.empty() ? "the reference" : reference.strength_origin));
    }
    if (reference.inclination_deg && std::isfinite(departure.inclination_change_deg)) {
        parts.push_back(fmt::format("its inclination is {:.1f} deg, {:.1f} deg off the expected {:.1f} deg",
                                    departure.inclination_deg, std::abs(departure.inclination_change_deg),
                                    *reference.inclination_deg));
    }
    return fmt::format("{} (limits {} and {}): a magnet, a motor or steel near the sensor? The heading may be wrong",
                       fmt::join(parts, "; "), limit_text(limits.strength_percent, " %"),
                       limit_text(limits.inclination_deg, " deg"));
}

}  // namespace magcald
