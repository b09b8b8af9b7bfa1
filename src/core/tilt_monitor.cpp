#include "magcald/core/tilt_monitor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace magcald {
namespace {

// The weight of a new reading in an exponential mean of time constant tau after dt.
double ema_weight(std::uint64_t dt_usec, std::uint64_t tau_usec) {
    if (tau_usec == 0) return 1.0;
    return 1.0 - std::exp(-static_cast<double>(dt_usec) / static_cast<double>(tau_usec));
}

constexpr double kLowestReferenceG = 0.8, kHighestReferenceG = 1.2;
constexpr int kResumInterval = 1024;
// The learnt reference follows the steady magnitude slowly: a minute's time constant, so a long
// gentle acceleration cannot drag it far.
constexpr std::uint64_t kReferenceTauUsec = 60'000'000;

}  // namespace

const char* tilt_trust_name(TiltTrust trust) {
    switch (trust) {
        case TiltTrust::Steady: return "steady";
        case TiltTrust::Holding: return "holding";
        case TiltTrust::Unknown: break;
    }
    return "unknown";
}

void TiltMonitor::set_limits(const TiltLimits& limits) {
    limits_ = limits;
    reset();
}

void TiltMonitor::reset() {
    const TiltLimits limits = limits_;
    *this = TiltMonitor(limits);
}

std::optional<Eigen::Vector3d> TiltMonitor::gravity() const {
    if (trust_ == TiltTrust::Unknown || !have_steady_) return std::nullopt;
    return trust_ == TiltTrust::Holding ? held_ : steady_;
}

// The spread: the RMS length of the readings' deviations from their mean over the window, from
// running sums (mean |f|^2 - |mean f|^2): a constant cost per reading whatever the window holds.
// The sums are made again from the window now and then, so that rounding cannot pile up.
void TiltMonitor::update_spread(std::uint64_t now_usec, const Eigen::Vector3d& f) {
    window_.push_back({now_usec, f});
    sum_ += f;
    sum_squares_ += f.squaredNorm();
    while (window_.size() > 1 && now_usec - window_.front().usec > limits_.spread_window_usec) {
        sum_ -= window_.front().value;
        sum_squares_ -= window_.front().value.squaredNorm();
        window_.pop_front();
    }
    if (++updates_since_resum_ >= kResumInterval) {
        updates_since_resum_ = 0;
        sum_.setZero();
        sum_squares_ = 0.0;
        for (const Stamped& reading : window_) {
            sum_ += reading.value;
            sum_squares_ += reading.value.squaredNorm();
        }
    }
    const double n = static_cast<double>(window_.size());
    spread_g_ = std::sqrt(std::max(0.0, sum_squares_ / n - (sum_ / n).squaredNorm()));
    seen_ = true;
    last_usec_ = now_usec;
}

void TiltMonitor::remember_steady(std::uint64_t now_usec) {
    recent_steady_.push_back({now_usec, steady_});
    while (recent_steady_.size() > 1 && now_usec - recent_steady_.front().usec > kHoldLookbackUsec)
        recent_steady_.pop_front();
}

void TiltMonitor::observe(std::uint64_t now_usec, const Eigen::Vector3d& specific_force_g) {
    const Eigen::Vector3d& f = specific_force_g;
    if (!f.allFinite()) return observe_unusable(now_usec, "the accelerometer reading is not a number");
    const std::uint64_t dt = seen_ ? now_usec - last_usec_ : 0;
    update_spread(now_usec, f);
    const double magnitude = f.norm();
    if (!limits_.reference_g) {
        if (!reference_learnt_) reference_g_ = std::clamp(magnitude, kLowestReferenceG, kHighestReferenceG);
    } else {
        reference_g_ = *limits_.reference_g;
    }
    const bool magnitude_ok = std::abs(magnitude - reference_g_) <= limits_.magnitude_tolerance_g;
    const bool spread_ok = spread_g_ <= limits_.spread_limit_g;
    if (!magnitude_ok || !spread_ok) {
        return become_unsteady(now_usec, fmt::format("the body accelerates (|f| {:.3f} g against {:.3f} g at rest, "
                                                     "spread {:.3f} g against {:.3f} g allowed)",
                                                     magnitude, reference_g_, spread_g_, limits_.spread_limit_g));
    }
    if (!limits_.reference_g) {
        reference_learnt_ = true;
        reference_g_ = std::clamp(reference_g_ + ema_weight(dt, kReferenceTauUsec) * (magnitude - reference_g_),
                                  kLowestReferenceG, kHighestReferenceG);
    }
    // A steady spell after an unsteady one starts from the reading, not from the old tilt.
    if (trust_ != TiltTrust::Steady || !have_steady_)
        steady_ = f;
    else
        steady_ += ema_weight(dt, limits_.smoothing_usec) * (f - steady_);
    have_steady_ = true;
    last_steady_usec_ = now_usec;
    remember_steady(now_usec);
    trust_ = TiltTrust::Steady;
    detail_.clear();
}

void TiltMonitor::observe_unusable(std::uint64_t now_usec, const std::string& why) {
    become_unsteady(now_usec, why);
}

void TiltMonitor::become_unsteady(std::uint64_t now_usec, std::string why) {
    // The tilt from before the motion began: the oldest of the last steady tenth of a second.
    if (trust_ == TiltTrust::Steady && !recent_steady_.empty()) held_ = recent_steady_.front().value;
    recent_steady_.clear();
    if (have_steady_ && now_usec - last_steady_usec_ <= limits_.hold_usec) {
        trust_ = TiltTrust::Holding;
        detail_ = fmt::format("{}: holding the tilt of {:.1f} s ago", why,
                              static_cast<double>(now_usec - last_steady_usec_) / 1e6);
        return;
    }
    trust_ = TiltTrust::Unknown;
    detail_ = have_steady_ ? fmt::format("{} for more than {:.1f} s: the tilt is not known, so there is no heading",
                                         why, static_cast<double>(limits_.hold_usec) / 1e6)
                           : fmt::format("{}: no steady reading yet, so the tilt is not known", why);
}

}  // namespace magcald
