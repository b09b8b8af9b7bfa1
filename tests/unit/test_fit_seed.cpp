#include "magcald/core/face_centres.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/units.hpp"
#include "test_fit_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

using namespace magcald;
using magcald::test::kCountsToUt;
using magcald::test::level_heading_error;
using magcald::test::random_model;
using magcald::test::record_seed;

namespace {

// six-face.md's worked example, all six faces: ideal sensor, offset (100, -50, 30) counts,
// V = -500 counts, horizontal 200 counts. Face +z: P1 = (300, -50, -470), P2 = (-100, -50, -470).
Samples worked_example() {
    const Eigen::Vector3d o(100.0, -50.0, 30.0);
    const double v = -500.0, h = 200.0;
    Samples samples;
    for (Face face : kAllFaces) {
        const int up = face_axis(face);
        const int across = (up + 1) % 3;  // some horizontal body axis
        Eigen::Vector3d vertical = Eigen::Vector3d::Zero(), horizontal = Eigen::Vector3d::Zero();
        vertical[up] = v * face_sign(face);
        horizontal[up == 2 ? 0 : across] = h;
        samples.push_back({o + vertical + horizontal, face, 0.0});
        samples.push_back({o + vertical - horizontal, face, 180.0});
    }
    return samples;
}

// A deliberately separate seed: plain arrays, counts -> uT per reading, sums by hand, the
// inverse by cofactors. Shares nothing with src/core but the paper.
struct PlainSeed {
    double m[3][3];
    double b[3];
};

PlainSeed plain_seed(const Samples& samples, double gain) {
    // sum and count per face (0..5 in +x -x +y -y +z -z order) and position (0 or 180).
    double sum[6][2][3] = {};
    int count[6][2] = {};
    for (const Sample& s : samples) {
        const int f = static_cast<int>(*s.face);
        const int p = *s.turn_deg > 90.0 ? 1 : 0;
        for (int i = 0; i < 3; ++i) sum[f][p][i] += s.raw[i] * 100.0 / gain;
        ++count[f][p];
    }
    double centre[6][3];
    for (int f = 0; f < 6; ++f)
        for (int i = 0; i < 3; ++i) centre[f][i] = 0.5 * (sum[f][0][i] / count[f][0] + sum[f][1][i] / count[f][1]);
    double c[3][3];
    PlainSeed out{};
    for (int k = 0; k < 3; ++k) {
        double d[3], big = 0.0;
        for (int i = 0; i < 3; ++i) {
            d[i] = centre[2 * k][i] - centre[2 * k + 1][i];
            if (std::abs(d[i]) > std::abs(big)) big = d[i];
        }
        for (int i = 0; i < 3; ++i) {
            c[i][k] = d[i] / big;
            out.b[i] += (centre[2 * k][i] + centre[2 * k + 1][i]) / 2.0 / 3.0;
        }
    }
    const double det = c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1]) -
                       c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0]) +
                       c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0]);
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) {
            // inverse(r, col) = cofactor(col, r) / det
            const int r1 = (col + 1) % 3, r2 = (col + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
            out.m[r][col] = (c[r1][c1] * c[r2][c2] - c[r1][c2] * c[r2][c1]) / det;
        }
    return out;
}

// A face's centre is the mean of its two positions' means, so its variance per axis is a
// quarter of theirs: (1/n1 + 1/n2) / 4 noise^2, here with 2 readings at turn 0 and 6 at 180.
TEST(SeedCentres, APairsCentreVarianceIsAQuarterOfItsTwoMeansVariances) {
    Samples samples;
    for (Face face : kAllFaces) {
        const double s = face_sign(face);
        const Eigen::Vector3d up = s * Eigen::Vector3d::Unit(face_axis(face));
        for (int i = 0; i < 2; ++i) samples.push_back({100.0 * up + Eigen::Vector3d(40, i, 0), face, 0.0});
        for (int i = 0; i < 6; ++i) samples.push_back({100.0 * up + Eigen::Vector3d(-40, 0, i), face, 180.0});
    }
    const FaceCentres centres = seed_face_centres(samples, CentreOptions{});
    for (const FaceCentre& c : centres.faces) {
        EXPECT_DOUBLE_EQ(c.variance_factor, (1.0 / 2.0 + 1.0 / 6.0) / 4.0);
        EXPECT_EQ(c.samples_used, 8);
    }
}

// A reading (counts) on `face` turned `turn_deg`: the field 500 counts along the face's down
// axis and 200 across it, ideal axes, no offset.
Eigen::Vector3d on_face_turned(Face face, double turn_deg) {
    const int axis = face_axis(face), u = (axis + 1) % 3, v = (axis + 2) % 3;
    Eigen::Vector3d r = -500.0 * face_sign(face) * Eigen::Vector3d::Unit(axis);
    r[u] += 200.0 * std::cos(turn_deg * kDegToRad);
    r[v] += 200.0 * std::sin(turn_deg * kDegToRad);
    return r;
}

// Four positions a quarter apart are two pairs: the face's centre is their centres' mean, of a
// quarter of their summed variances, (1/3 + 1/3) / 4 each for three readings a position.
TEST(SixFaceCentres, FourPositionsAreTwoPairsAndTheirMeansVarianceIsAQuarterOfTheirSum) {
    Samples samples;
    for (Face face : kAllFaces)
        for (const double turn : {0.0, 90.0, 180.0, 270.0})
            for (int i = 0; i < 3; ++i) {
                Eigen::Vector3d r = on_face_turned(face, turn);
                r[(face_axis(face) + 1) % 3] += 0.1 * i;  // three readings apart
                samples.push_back({r, face, turn});
            }
    const FaceCentres centres = six_face_centres(samples, CentreOptions{});
    EXPECT_TRUE(centres.noise_measured) << "three readings a position";
    EXPECT_EQ(centres.centre_noise_ut, centres.noise_ut) << "positions have no in-plane residuals to add";
    for (const FaceCentre& c : centres.faces) {
        EXPECT_DOUBLE_EQ(c.variance_factor, 2.0 * ((1.0 / 3.0 + 1.0 / 3.0) / 4.0) / 4.0);
        EXPECT_EQ(c.samples_used, 12) << "every reading, each in one pair";
        EXPECT_FALSE(c.from_ellipse) << "positions, not a whole turn";
    }
}

// A face's readings without turn labels are a whole turn, centred by an ellipse fit, and say so.
TEST(SixFaceCentres, AWholeTurnIsCentredByAnEllipseAndSaysSo) {
    Samples samples;
    for (Face face : kAllFaces)
        for (int deg = 0; deg < 360; deg += 10) samples.push_back({on_face_turned(face, deg), face, std::nullopt});
    for (const FaceCentre& c : six_face_centres(samples, CentreOptions{}).faces) {
        EXPECT_TRUE(c.from_ellipse);
        EXPECT_EQ(c.samples_used, 36);
    }
}

// A whole turn's centre from N evenly spread readings of per-axis noise sigma varies by
// 2 sigma^2 / N along each in-plane axis (a reading's radial error moves the centre along its
// direction; the directions' squared cosines sum to N / 2): over many noisy turns the centres
// scatter as centre_sigma_ut says.
TEST(SixFaceCentres, AWholeTurnsCentreScattersAsItsSigmaSays) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> noise(0.0, 2.0);  // counts
    double scatter_sq = 0.0, sigma_sq = 0.0;
    const int trials = 400;
    for (int trial = 0; trial < trials; ++trial) {
        Samples samples;
        for (Face face : kAllFaces)
            for (int deg = 0; deg < 360; deg += 10)
                samples.push_back({on_face_turned(face, deg) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), face,
                                   std::nullopt});
        const FaceCentres centres = six_face_centres(samples, CentreOptions{});
        const double off_ut = centres[Face::PlusZ].centre_ut.x();  // the true centre is 0 across the turn
        scatter_sq += off_ut * off_ut;
        sigma_sq += std::pow(centres.centre_sigma_ut(Face::PlusZ), 2);
    }
    const double scatter = std::sqrt(scatter_sq / trials), sigma = std::sqrt(sigma_sq / trials);
    EXPECT_NEAR(sigma, 2.0 * kCountsToUt * std::sqrt(2.0 / 36.0), 0.05 * sigma) << "the noise is estimated well";
    EXPECT_NEAR(scatter, sigma, 0.1 * sigma);
}

// Turns are compared on the circle: any labels a whole number of turns apart are one position.
TEST(TurnDistance, IsTheShorterWayRoundWhateverTheLabelsTurns) {
    EXPECT_EQ(turn_distance_deg(350.0, 10.0), 20.0);
    EXPECT_EQ(turn_distance_deg(10.0, 370.0), 0.0);
    EXPECT_EQ(turn_distance_deg(0.0, 540.0), 180.0);
    EXPECT_EQ(turn_distance_deg(-90.0, 270.0), 0.0);
    EXPECT_EQ(turn_distance_deg(-180.0, 0.0), 180.0);
}

}  // namespace

TEST(FitSeed, ReproducesTheWorkedExample) {
    const Calibration cal = fit_seed(worked_example());
    EXPECT_EQ(cal.method, CalibrationMethod::Seed);
    EXPECT_TRUE(cal.matrix.isApprox(Eigen::Matrix3d::Identity(), 1e-12)) << cal.matrix;
    const Eigen::Vector3d expected_offset = Eigen::Vector3d(100.0, -50.0, 30.0) * kCountsToUt;
    EXPECT_LT((cal.offset_ut - expected_offset).norm(), 1e-9) << cal.offset_ut.transpose();
    EXPECT_NEAR(cal.quality.vertical_field_ut, -500.0 * kCountsToUt, 1e-9);
    EXPECT_EQ(cal.quality.sample_count, 12);
    for (double angle : cal.quality.axis_angles_deg) EXPECT_NEAR(angle, 90.0, 1e-9);
}

TEST(FitSeed, WorkedExampleFaceZCentreAndAxis) {
    // The example's own numbers: centre (100, -50, -470), d_z = (0, 0, -1000), column (0, 0, 1).
    Samples z_only = worked_example();
    const Calibration cal = fit_seed(z_only);
    const Eigen::Vector3d p1(300.0, -50.0, -470.0), p2(-100.0, -50.0, -470.0);
    EXPECT_EQ(z_only[8].raw, p1);
    EXPECT_EQ(z_only[9].raw, p2);
    const Eigen::Matrix3d c = cal.matrix.inverse();
    EXPECT_LT((c.col(2) - Eigen::Vector3d(0.0, 0.0, 1.0)).norm(), 1e-12);
}

TEST(FitSeed, AgreesWithIndependentImplementationOnSimulatedSensors) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
        sim::SensorModel model = random_model(seed);
        const Samples samples = record_seed(model, 20, 2.0);
        const Calibration cal = fit_seed(samples);
        const PlainSeed plain = plain_seed(samples, 1090.0);
        for (int r = 0; r < 3; ++r) {
            EXPECT_NEAR(cal.offset_ut[r], plain.b[r], 1e-9) << "seed " << seed;
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(cal.matrix(r, c), plain.m[r][c], 1e-9) << "seed " << seed;
        }
    }
}

TEST(FitSeed, SampleCountAndNoiseFromRepeatedReadings) {
    sim::SensorModel model = random_model(3);
    const Calibration cal = fit_seed(record_seed(model, 20));
    EXPECT_EQ(cal.quality.sample_count, 240);
    // 2 counts of noise at 1090 LSB/G (plus rounding) is about 0.185 uT.
    // Pooled over 12 positions of 20 readings: 3 * 19 * 12 degrees of freedom, so the estimate's
    // relative standard error is 1/sqrt(2 dof) (2.7 %); allow four of them.
    const double noise_ut = std::hypot(2.0, 0.2887) * kCountsToUt;
    EXPECT_NEAR(cal.quality.noise_ut, noise_ut, 4.0 * noise_ut / std::sqrt(2.0 * 3 * 19 * 12));
    // The paper's scaling keeps each column's most significant member: the corrected field is
    // diag(g) b, g_k = A(row_k, k), b the true body field. Its strength spread over the recorded
    // poses, computed from the truth, plus the readings' noise in quadrature, is what the fit
    // must report.
    const Eigen::Matrix3d& a = model.errors().distortion;
    Eigen::Vector3d g;
    for (int k = 0; k < 3; ++k) {
        Eigen::Index row = 0;
        a.col(k).cwiseAbs().maxCoeff(&row);
        g[k] = a(row, k);
    }
    double sum = 0.0, sum_sq = 0.0;
    sim::SensorModel poses = model;
    for (Face face : kAllFaces) {
        for (double turn : {0.0, 180.0}) {
            poses.set_orientation(sim::face_orientation(face_axis(face), face_sign(face), turn));
            const double strength = g.cwiseProduct(poses.body_field_ut()).norm();
            sum += strength;
            sum_sq += strength * strength;
        }
    }
    const double mean = sum / 12.0;
    const double true_spread = 100.0 * std::sqrt(std::max(sum_sq / 12.0 - mean * mean, 0.0)) / mean;
    const double expected_spread = std::hypot(true_spread, 100.0 * noise_ut / mean);
    EXPECT_NEAR(cal.quality.field_spread_percent, expected_spread, 0.1 * expected_spread)
        << "true spread " << true_spread << " %";
    EXPECT_LT(cal.quality.vertical_field_ut, 0.0);  // northern hemisphere: field dips down
}

TEST(FitSeed, KeepsPerAxisGainMismatchWhichSixFaceRemoves) {
    // The paper's loss: X reads 5 % more than Y. Dividing each column by its own largest member
    // equalises nothing, so the X/Y mismatch stays: up to about eps/2 = 1.4 degrees.
    sim::ErrorBudget budget;
    budget.gain_error = Eigen::Vector3d(0.025, -0.025, 0.0);
    sim::SensorErrors errors;
    errors.distortion = sim::make_distortion(budget);
    errors.offset_ut = Eigen::Vector3d(5.0, -8.0, 3.0);
    sim::SensorModel model(sim::WorldField{50.0, 72.0}, errors, 1090.0, 5);

    sim::SensorModel recorder = model;
    const Calibration seed = fit_seed(record_seed(recorder, 10));
    recorder = model;
    const Calibration six = fit_six_face(magcald::test::record_whole_turns(recorder, 72));
    const auto seed_error = level_heading_error(seed, model);
    const auto six_error = level_heading_error(six, model);
    EXPECT_NEAR(seed_error.max_deg, 1.43, 0.1);
    EXPECT_LT(six_error.max_deg, 0.1);
}

TEST(FitSeed, SouthernHemisphereHasPositiveVerticalField) {
    sim::SensorModel model = random_model(7, -60.0);
    sim::SensorModel recorder = model;
    const Calibration cal = fit_seed(record_seed(recorder, 10));
    EXPECT_GT(cal.quality.vertical_field_ut, 0.0);
    EXPECT_LT(level_heading_error(cal, model).max_deg, 3.0);  // seed losses, but no 180 degree flip
}
