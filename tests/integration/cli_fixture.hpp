// A temp directory per test and realistic data from the sensor model, for the CLI tests.
#pragma once

#include "hermetic_config.hpp"

#include "magcald/core/sample_csv.hpp"
#include "magcald/io/files.hpp"
#include "magcald/sim/sensor_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace magcald::test {

class CliTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string pattern = (std::filesystem::temp_directory_path() / "magcald-cli-XXXXXX").string();
        ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
        dir_ = pattern;
        use_default_config(path("magcald.conf"));  // the binary's default config: this test's own
    }
    void TearDown() override {
        use_default_config(absent_default_config());
        std::filesystem::remove_all(dir_);
    }

    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string write(const std::string& name, const std::string& content) const {
        io::write_file_atomically(path(name), content);
        return path(name);
    }

    std::filesystem::path dir_;
};

// A random imperfect sensor (gain mismatch, non-orthogonality, soft and hard iron, 2 counts of
// noise) in a 50 uT field dipping 65 degrees.
inline sim::SensorModel random_sensor_model(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    return sim::SensorModel(sim::WorldField{50.0, 65.0}, sim::random_sensor(sim::RandomSensorSpec{}, rng), 1090.0, seed);
}

// The six-face recording: every face, turned in 15-degree steps (so every position has its
// 180-degree partner, which the seed method needs), three readings per position. With
// `whole_turn` the turn column is left empty and the fit centres each face by an ellipse.
inline Samples record_six_faces(sim::SensorModel& model, bool whole_turn) {
    Samples samples;
    for (Face face : kAllFaces) {
        for (double turn = 0.0; turn < 360.0; turn += 15.0) {
            model.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
            for (int repeat = 0; repeat < 3; ++repeat) {
                samples.push_back(Sample{model.sample_counts(), face,
                                         whole_turn ? std::nullopt : std::optional<double>(turn)});
            }
        }
    }
    return samples;
}

// Level readings at known headings, as CSV with an extra true_heading column (ignored by apply).
// Noise-free (only quantised): 2 counts of noise alone would be 0.5 degrees per reading at a
// 21 uT horizontal field, hiding the calibration's own error that the tests look at.
struct LevelRun {
    std::string csv;
    std::vector<double> headings_deg;
};
inline LevelRun record_level_headings(sim::SensorModel& model, double step_deg) {
    LevelRun run{"x,y,z,true_heading\n", {}};
    sim::SensorErrors noise_free = model.errors();
    noise_free.noise_counts = 0.0;
    model.set_errors(noise_free);
    for (double heading = 0.0; heading < 360.0; heading += step_deg) {
        model.set_orientation(sim::level_orientation(heading));
        const Eigen::Vector3d counts = model.sample_counts();
        run.csv += std::to_string(static_cast<long>(counts.x())) + "," + std::to_string(static_cast<long>(counts.y())) +
                   "," + std::to_string(static_cast<long>(counts.z())) + "," + std::to_string(heading) + "\n";
        run.headings_deg.push_back(heading);
    }
    return run;
}

// The signed difference a - b of two headings, in (-180, 180].
inline double heading_difference(double a, double b) {
    double d = std::fmod(a - b, 360.0);
    if (d > 180.0) d -= 360.0;
    if (d <= -180.0) d += 360.0;
    return d;
}

inline std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::size_t start = 0;
    while (start < text.size()) {
        const std::size_t end = text.find('\n', start);
        lines.push_back(text.substr(start, end - start));
        if (end == std::string::npos) break;
        start = end + 1;
    }
    return lines;
}

}  // namespace magcald::test
