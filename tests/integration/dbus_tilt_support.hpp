// What the D-Bus tests of the accelerometer and the gyroscope share (test_dbus_tilt.cpp,
// test_dbus_fusion.cpp): a simulated board with an accelerometer, and the calibration that
// exactly undoes the demo board's magnetometer and accelerometer (seed 1).
#pragma once

#include "dbus_harness.hpp"

#include "magcald/io/demo_sim.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace magcald::testing {

inline DaemonOptions tilt_board(const std::string& device, std::string config, std::vector<std::string> control = {}) {
    DaemonOptions options = sim_options(std::move(config), std::move(control));
    options.device = device;
    return options;
}

// The exact accelerometer calibration of the demo board (seed 1): reading = A M f + offset, so
// f = (A M)^-1 (reading - offset), in the calibration file's keys.
inline std::vector<std::pair<std::string, std::string>> tilt_exact_accel_keys(const std::string& chip) {
    const sim::AccelErrors errors = io::demo_accel_sensor(1).errors();
    const Eigen::Matrix3d inverse = (errors.scale * errors.misalignment).inverse();
    std::string matrix;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) matrix += fmt::format("{}{}", matrix.empty() ? "" : " ", inverse(r, c));
    return {{"AccelChip", chip},
            {"AccelMatrix", matrix},
            {"AccelOffsetG", fmt::format("{} {} {}", errors.offset_g.x(), errors.offset_g.y(), errors.offset_g.z())}};
}

// SetCalibration with the exact magnetometer and accelerometer calibration (a fatal failure
// when refused).
inline void tilt_calibrate_exactly(DaemonFixture& f, const std::string& accel_chip) {
    const auto exact = exact_demo_calibration(1);
    std::string message;
    ASSERT_EQ(f.client().set_calibration(exact.matrix, exact.offset, "six-face", &message,
                                         tilt_exact_accel_keys(accel_chip)),
              "")
        << message;
}

// The mean of `count` fresh samples' headings (a new timestamp each).
inline double tilt_mean_heading(Client& client, std::size_t count) {
    std::vector<double> headings;
    std::uint64_t last = 0;
    eventually(
        [&] {
            const auto s = client.get_sample();
            if (s.timestamp_usec != last && std::isfinite(s.heading)) headings.push_back(s.heading);
            last = s.timestamp_usec;
            return headings.size() >= count;
        },
        std::chrono::seconds(20));
    return mean_heading(headings);
}

}  // namespace magcald::testing
