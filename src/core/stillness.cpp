#include "magcald/core/stillness.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace magcald {

WindowSpread window_spread(std::span<const Eigen::Vector3d> readings) {
    WindowSpread result;
    if (readings.empty()) return result;
    for (const auto& r : readings) result.mean += r;
    result.mean /= static_cast<double>(readings.size());
    if (readings.size() < 2) return result;
    Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
    for (const auto& r : readings) sum_sq += (r - result.mean).cwiseAbs2();
    result.std_dev = (sum_sq / static_cast<double>(readings.size() - 1)).cwiseSqrt();
    return result;
}

double spread_ratio(const WindowSpread& spread, const StillnessOptions& options) {
    // Quantisation alone gives about 0.3 counts of spread, so never demand less than 1 count.
    const double allowed = std::max(options.noise_counts, 1.0) * options.tolerance_factor;
    return spread.std_dev.maxCoeff() / allowed;
}

void StillnessMonitor::add(const Eigen::Vector3d& reading) {
    window_.push_back(reading);
    while (window_.size() > options_.window + options_.drift_span) window_.pop_front();
}

bool StillnessMonitor::still() const { return full() && ratio() <= 1.0 && drift() <= allowed_drift(); }

WindowSpread StillnessMonitor::spread_of(std::size_t first, std::size_t count) const {
    const auto begin = window_.begin() + static_cast<std::ptrdiff_t>(first);
    const std::vector<Eigen::Vector3d> copy(begin, begin + static_cast<std::ptrdiff_t>(count));
    return window_spread(copy);
}

WindowSpread StillnessMonitor::spread() const {
    const std::size_t count = std::min(window_.size(), options_.window);
    return spread_of(window_.size() - count, count);
}

double StillnessMonitor::drift() const {
    if (options_.drift_span == 0 || window_.size() <= options_.window) return 0.0;
    const std::size_t oldest = std::min(window_.size() - options_.window, options_.window);
    return (spread().mean - spread_of(0, oldest).mean).norm();
}

double StillnessMonitor::allowed_drift() const {
    return options_.drift_factor * std::max(options_.noise_counts, 1.0);
}

}  // namespace magcald
