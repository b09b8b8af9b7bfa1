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
    while (window_.size() > options_.window) window_.pop_front();
}

bool StillnessMonitor::still() const { return full() && ratio() <= 1.0; }

WindowSpread StillnessMonitor::spread() const {
    const std::vector<Eigen::Vector3d> copy(window_.begin(), window_.end());
    return window_spread(copy);
}

}  // namespace magcald
