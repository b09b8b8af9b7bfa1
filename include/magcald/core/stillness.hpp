// Is the brick still? The spread of a short window of readings against the noise the
// sensor is expected to show (pure, no I/O). Used by `magcald calibrate` before and while
// it measures a position.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <deque>
#include <span>

namespace magcald {

struct StillnessOptions {
    std::size_t window = 20;        // readings in the window
    double noise_counts = 2.0;      // expected white noise per axis, counts (1-sigma)
    double tolerance_factor = 3.0;  // still while every axis' std dev <= factor * noise
    // A slow turn keeps every short window tight while the mean it would average moves: over
    // the last drift_span readings (a measurement's length) the window's mean may move at most
    // drift_factor * noise. 0: no drift test.
    std::size_t drift_span = 0;
    double drift_factor = 3.0;
};

struct WindowSpread {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Vector3d std_dev = Eigen::Vector3d::Zero();  // per axis, sample std dev (n-1)
};

// Mean and per-axis standard deviation; a window of fewer than two readings has zero spread.
WindowSpread window_spread(std::span<const Eigen::Vector3d> readings);

// The largest per-axis std dev divided by the allowed one (noise * factor): <= 1 is still.
double spread_ratio(const WindowSpread& spread, const StillnessOptions& options);

// A sliding window over the latest readings.
class StillnessMonitor {
public:
    explicit StillnessMonitor(const StillnessOptions& options = {}) : options_(options) {}

    void add(const Eigen::Vector3d& reading);
    void clear() { window_.clear(); }

    // The window, and the drift span before it, seen.
    bool full() const { return window_.size() >= options_.window + options_.drift_span; }
    // Full, within the allowed spread, and (with a drift span) the mean moved no more than
    // allowed_drift() over it.
    bool still() const;
    // Spread of the latest window (meaningful once full()).
    WindowSpread spread() const;
    double ratio() const { return spread_ratio(spread(), options_); }
    // How far the window's mean moved over the drift span, counts (0 without one).
    double drift() const;
    // The most a still brick's window mean may move: drift_factor * noise (at least 1 count).
    double allowed_drift() const;
    const StillnessOptions& options() const { return options_; }

private:
    WindowSpread spread_of(std::size_t first, std::size_t count) const;

    StillnessOptions options_;
    std::deque<Eigen::Vector3d> window_;  // the window and the drift span before it, oldest first
};

}  // namespace magcald
