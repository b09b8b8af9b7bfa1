#include "magcald/core/error.hpp"
#include "magcald/core/fit.hpp"
#include "magcald/core/fit_ellipsoid.hpp"
#include "magcald/core/fit_quality.hpp"
#include "magcald/core/sphere_coverage.hpp"
#include "test_errors_support.hpp"
#include "test_free_rotation_support.hpp"
#include "test_least_squares_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <random>

using namespace magcald;
using magcald::test::fibonacci_sphere;
using magcald::test::fit_error_of;
using magcald::test::jacobian_error_against_differences;
using magcald::test::random_sensor_model;
using magcald::test::reading_sigma_ut;
using magcald::test::record_free;
using magcald::test::symmetric_inverse_shape;
using ::testing::AllOf;
using ::testing::HasSubstr;

namespace {

// M A / k: the identity up to a rotation when the shape is recovered; its singular values'
// spread is what is left of gains, non-orthogonality and soft iron.
double shape_error(const Calibration& cal, const sim::SensorModel& model) {
    const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::Matrix3d>(cal.matrix * model.errors().distortion).singularValues();
    return (s[0] - s[2]) / s.mean();
}

}  // namespace

TEST(FitEllipsoid, NoiseFreeReadingsGiveTheTruthExactly) {
    const sim::SensorModel model = random_sensor_model(1);
    sim::SensorModel recorder = model;
    const Calibration cal = fit_ellipsoid(record_free(recorder, 300, 1, false));
    EXPECT_EQ(cal.method, CalibrationMethod::Ellipsoid);
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 1e-6);
    EXPECT_LT(shape_error(cal, model), 1e-8);
    // Symmetric, so it is (A A^T)^-1/2 up to scale and leaves the polar rotation of A.
    const Eigen::Matrix3d truth = symmetric_inverse_shape(model.errors().distortion);
    EXPECT_LT((cal.matrix / cal.matrix.norm() - truth / truth.norm()).norm(), 1e-8);
    EXPECT_EQ(cal.quality.rejected_count, 0);
    EXPECT_EQ(cal.quality.sample_count, 300);
}

// The fit holds det M at 1, so |M (r - o)| keeps the readings' own radius and its residuals
// are in uT from the start: on noise-free readings the noise it states is the floor it was
// given, neither scaled up nor down (and scaled with the readings when they are scaled to a field).
TEST(FitEllipsoid, NoiseFreeReadingsStateTheNoiseFloorInMicrotesla) {
    const Eigen::Vector3d centre(12.0, -30.0, 45.0);
    for (const double radius : {20.0, 48.0}) {
        std::vector<Eigen::Vector3d> points;
        for (const Eigen::Vector3d& u : fibonacci_sphere(300)) points.push_back(centre + radius * u);
        const EllipsoidShape shape = estimate_ellipsoid_shape(points, 0.05, FitOptions{});
        EXPECT_NEAR(shape.sigma_ut, 0.05, 1e-9) << "radius " << radius;
        EXPECT_NEAR(shape.field_ut, radius, 1e-9);
        EXPECT_LT((shape.offset_ut - centre).norm(), 1e-9);
        // Scaled to a field twice the readings' radius, the readings' noise is twice as many uT
        // of the corrected field.
        FitOptions twice;
        twice.expected_field_ut = 2.0 * radius;
        const EllipsoidShape scaled = estimate_ellipsoid_shape(points, 0.05, twice);
        EXPECT_NEAR(scaled.field_ut, 2.0 * radius, 1e-9);
        EXPECT_NEAR(scaled.sigma_ut, 0.1, 1e-9) << "radius " << radius;
        // With no floor given the noise is never taken under one part in 1e9 of the radius (not
        // rounding's 1e-14 of it).
        EXPECT_NEAR(estimate_ellipsoid_shape(points, 0.0, FitOptions{}).sigma_ut, 1e-9 * radius, 1e-15 * radius)
            << "radius " << radius;
    }
}

// The refinement's Jacobian is its residuals' derivative, every entry of it: checked against
// central differences away from the solution (readings on an ellipsoid, a start off in every
// parameter), where no residual is zero; in uT and in a unit a thousand times larger (the
// readings then some 0.05 from the centre: the field's direction is no less defined under 1).
TEST(FitEllipsoidProblem, ItsJacobianIsTheResidualsDerivative) {
    Eigen::Matrix3d m;
    m << 1.10, 0.08, -0.05, 0.08, 0.92, 0.11, -0.05, 0.11, 1.03;
    Eigen::Matrix3d start_m;
    start_m << 1.0, 0.03, 0.02, 0.03, 1.1, -0.04, 0.02, -0.04, 0.95;
    for (const double unit : {1.0, 1e-3}) {
        const Eigen::Vector3d centre = unit * Eigen::Vector3d(12.0, -30.0, 45.0);
        std::vector<Eigen::Vector3d> points;
        for (const Eigen::Vector3d& u : fibonacci_sphere(60)) points.push_back(centre + unit * 48.0 * m.inverse() * u);
        const LeastSquaresProblem problem = ellipsoid_detail::field_strength_problem(points, unit * 48.0);
        const Eigen::VectorXd start =
            ellipsoid_detail::parameters_from(centre + unit * Eigen::Vector3d(3.0, -2.0, 1.5), start_m);
        EXPECT_LT(jacobian_error_against_differences(problem, start), 1e-7) << "unit " << unit;
    }
}

// A reading exactly at the offset has no direction from it: its Jacobian row is zeros, not the
// NaNs of 0 / 0 that would spoil every step of the refinement after it.
TEST(FitEllipsoidProblem, AReadingAtTheOffsetItselfHasAFiniteJacobianRow) {
    const Eigen::Vector3d offset(12.0, -30.0, 45.0);
    const std::vector<Eigen::Vector3d> points{offset + Eigen::Vector3d(48.0, 0.0, 0.0), offset};
    const LeastSquaresProblem problem = ellipsoid_detail::field_strength_problem(points, 48.0);
    Eigen::VectorXd residuals;
    Jacobian jacobian;
    problem.evaluate(ellipsoid_detail::parameters_from(offset, Eigen::Matrix3d::Identity()), residuals, &jacobian);
    ASSERT_EQ(jacobian.rows(), 2);
    EXPECT_TRUE(jacobian.allFinite()) << jacobian;
    EXPECT_EQ(jacobian.row(1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(residuals[1], -48.0);
}

// The start alone, on points exactly on a known ellipsoid: the refinement forgives a poor
// start, so the fit's own tests cannot say the start is the quadric through the points.
TEST(FitEllipsoidStart, TheAlgebraicQuadricOfPointsOnAnEllipsoidIsThatEllipsoid) {
    const Eigen::Vector3d centre(12.0, -30.0, 45.0);
    Eigen::Matrix3d m;  // symmetric positive definite, every coupling nonzero
    m << 1.10, 0.08, -0.05, 0.08, 0.92, 0.11, -0.05, 0.11, 1.03;
    m /= 48.0;  // readings some 48 uT from the centre
    std::vector<Eigen::Vector3d> points;
    for (const Eigen::Vector3d& u : fibonacci_sphere(200)) points.push_back(centre + m.inverse() * u);
    const ellipsoid_detail::Quadric start = ellipsoid_detail::algebraic_start(points);
    EXPECT_LT((start.centre - centre).norm(), 1e-9);
    EXPECT_LT((start.shape - m * m).norm() / (m * m).norm(), 1e-9) << start.shape;
}

// The start does not depend on the readings' unit: the points are centred and scaled to unit
// spread before the quadric is solved, so the same ellipsoid a thousand times smaller or larger
// (readings in mT or nT) gives the same start to the same relative precision.
TEST(FitEllipsoidStart, IsExactInAnyUnit) {
    const Eigen::Vector3d centre(12.0, -30.0, 45.0);
    Eigen::Matrix3d m;
    m << 1.1, 0.05, -0.02, 0.05, 0.95, 0.03, -0.02, 0.03, 1.0;
    m /= 48.0;
    for (const double unit : {1e-3, 1e3}) {
        std::vector<Eigen::Vector3d> points;
        for (const Eigen::Vector3d& u : fibonacci_sphere(200)) points.push_back(unit * (centre + m.inverse() * u));
        const ellipsoid_detail::Quadric start = ellipsoid_detail::algebraic_start(points);
        EXPECT_LT((start.centre - unit * centre).norm(), 1e-9 * unit * centre.norm()) << "unit " << unit;
        const Eigen::Matrix3d shape = m * m / (unit * unit);
        EXPECT_LT((start.shape - shape).norm() / shape.norm(), 1e-9) << "unit " << unit;
    }
}

// Points on no ellipsoid (half of a hyperboloid of one sheet, off centre): the start is their
// least-squares (Kasa) sphere, whose radius squared is the points' mean squared distance from
// its centre.
TEST(FitEllipsoidStart, PointsOnNoEllipsoidStartFromTheirLeastSquaresSphere) {
    const Eigen::Vector3d centre(30.0, -20.0, 10.0);
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 12; ++i) {
        for (int j = 0; j < 5; ++j) {
            const double z = 2.0 * j, r = std::sqrt(100.0 + z * z / 4.0), a = i * M_PI / 6.0;
            points.push_back(centre + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z));
        }
    }
    const ellipsoid_detail::Quadric start = ellipsoid_detail::algebraic_start(points);
    const double k = start.shape(0, 0);
    EXPECT_LT((start.shape - k * Eigen::Matrix3d::Identity()).norm(), 1e-12 * k) << start.shape;
    double mean_sq = 0.0;
    for (const auto& p : points) mean_sq += (p - start.centre).squaredNorm() / points.size();
    EXPECT_NEAR(1.0 / k, mean_sq, 1e-9 * mean_sq);
    EXPECT_GT(start.centre.z() - centre.z(), 1.0) << "drawn toward the points, all above the waist";
    // Kasa's centre solves |p|^2 = 2 c.p + t in the least-squares sense, in any frame (a shift
    // or a scale of the points only changes t): solved here in the points' own units.
    Eigen::MatrixXd a(static_cast<Eigen::Index>(points.size()), 4);
    Eigen::VectorXd b(a.rows());
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
        const Eigen::Vector3d& p = points[static_cast<std::size_t>(i)];
        a.row(i) << 2.0 * p.transpose(), 1.0;
        b[i] = p.squaredNorm();
    }
    const Eigen::Vector3d kasa = a.colPivHouseholderQr().solve(b).head<3>();
    EXPECT_LT((start.centre - kasa).norm(), 1e-9 * kasa.norm()) << start.centre.transpose();
}

// The start's parameters are its matrix: a wrong packing only slowed the refinement down.
TEST(FitEllipsoidStart, TheParametersHoldTheOffsetAndEverySymmetricEntryOnce) {
    Eigen::Matrix3d m;
    m << 1.1, 0.2, 0.3, 0.2, 0.9, 0.4, 0.3, 0.4, 1.2;
    const Eigen::Vector3d offset(-7.0, 3.5, 12.0);
    const Eigen::VectorXd p = ellipsoid_detail::parameters_from(offset, m);
    ASSERT_EQ(p.size(), 9);
    EXPECT_EQ(Eigen::Vector3d(p.head<3>()), offset);
    EXPECT_EQ(ellipsoid_detail::symmetric_from(p), m);
    Eigen::VectorXd expected(9);
    expected << -7.0, 3.5, 12.0, 1.1, 0.9, 1.2, 0.2, 0.3, 0.4;
    EXPECT_EQ(p, expected);
}

TEST(FitEllipsoid, RecoversOffsetAndShapeWithinTheNoise) {
    // 600 readings, sigma = 0.185 uT per axis: the offset's per-axis standard error is about
    // sigma sqrt(3 / N) = 0.013 uT; allow 5 of them on the norm (0.065 uT). The axes' relative
    // lengths are known to about sigma / F sqrt(9 / N) = 4.5e-4; allow 5 of them.
    const double sigma = reading_sigma_ut(2.0);
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const sim::SensorModel model = random_sensor_model(seed);
        sim::SensorModel recorder = model;
        const Calibration cal = fit_ellipsoid(record_free(recorder, 600, seed));
        EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 5.0 * sigma * std::sqrt(3.0 / 600.0)) << seed;
        EXPECT_LT(shape_error(cal, model), 5.0 * sigma / 50.0 * std::sqrt(9.0 / 600.0)) << seed;
        EXPECT_NEAR(cal.quality.noise_ut, sigma, 0.15 * sigma);  // the field-strength residual is one axis of noise
        EXPECT_LT(cal.quality.field_spread_percent, 100.0 * 1.5 * sigma / 50.0);
        EXPECT_GT(cal.quality.coverage_percent, 95.0);
        EXPECT_LE(cal.quality.coverage_percent, 100.0);
    }
}

// The figure a verdict quotes: the share of the direction sphere the corrected readings show,
// in percent: all of it for directions everywhere, half for one hemisphere.
TEST(FitEllipsoid, TheCorrectedCoverageIsTheShareOfTheSphereInPercent) {
    Samples everywhere, upper_half;
    for (const Eigen::Vector3d& direction : fibonacci_sphere(2000)) {  // readings 400 counts long
        const Eigen::Vector3d raw = 400.0 * direction;
        everywhere.push_back({raw, std::nullopt, std::nullopt});
        if (direction.z() > 0.0) upper_half.push_back({raw, std::nullopt, std::nullopt});
    }
    const Calibration identity;
    EXPECT_NEAR(corrected_coverage_percent(identity, everywhere), 100.0, 1e-9);
    EXPECT_NEAR(corrected_coverage_percent(identity, upper_half), 50.0, 5.0);
    // A saturated reading's direction is not one the sensor saw: readings saturated on an axis
    // (-4096 counts) pointing into the empty lower half add nothing.
    Samples with_saturated = upper_half;
    for (const Eigen::Vector3d& raw : {Eigen::Vector3d(-4096, 0, -3000), Eigen::Vector3d(0, -4096, -3000),
                                      Eigen::Vector3d(300, 200, -4096), Eigen::Vector3d(-4096, -4096, -4096)})
        with_saturated.push_back({raw, std::nullopt, std::nullopt});
    EXPECT_EQ(corrected_coverage_percent(identity, with_saturated), corrected_coverage_percent(identity, upper_half));
}

// The scale is taken over the readings kept: with outliers rejected, the kept readings'
// corrected strengths still average the expected field exactly.
TEST(FitEllipsoid, TheKeptReadingsAverageTheExpectedFieldWhenSomeAreRejected) {
    const Eigen::Vector3d centre(12.0, -30.0, 45.0);
    std::vector<Eigen::Vector3d> points;
    for (const Eigen::Vector3d& u : fibonacci_sphere(300)) points.push_back(centre + 48.0 * u);
    for (int i = 0; i < 6; ++i) points.push_back(centre + 48.0 * (1.5 + 0.1 * i) * Eigen::Vector3d::Unit(i % 3));
    FitOptions options;
    options.expected_field_ut = 50.0;
    const EllipsoidShape shape = estimate_ellipsoid_shape(points, 0.05, options);
    ASSERT_EQ(shape.rejected, 6);
    double sum = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i)
        if (shape.inlier[i]) sum += (shape.matrix * (points[i] - shape.offset_ut)).norm();
    EXPECT_NEAR(sum / 300.0, 50.0, 1e-9);
}

// The spread the shape states is its inliers' corrected strengths' standard deviation in
// percent of their mean: here strengths alternating 2 % either side of 48 uT, about 2 %.
TEST(FitEllipsoid, TheSpreadIsTheCorrectedStrengthsDeviationInPercentOfTheirMean) {
    const Eigen::Vector3d centre(12.0, -30.0, 45.0);
    std::vector<Eigen::Vector3d> points;
    int i = 0;
    for (const Eigen::Vector3d& u : fibonacci_sphere(300)) points.push_back(centre + 48.0 * (i++ % 2 ? 1.02 : 0.98) * u);
    const EllipsoidShape shape = estimate_ellipsoid_shape(points, 0.05, FitOptions{});
    ASSERT_EQ(shape.rejected, 0);
    double sum = 0.0, sum_sq = 0.0;
    for (const Eigen::Vector3d& p : points) {
        const double f = (shape.matrix * (p - shape.offset_ut)).norm();
        sum += f;
        sum_sq += f * f;
    }
    const double mean = sum / 300.0;
    EXPECT_NEAR(shape.spread_percent, 100.0 * std::sqrt(sum_sq / 300.0 - mean * mean) / mean, 1e-9);
    EXPECT_NEAR(shape.spread_percent, 2.0, 0.1);
}

TEST(FitEllipsoid, ScalesToTheExpectedFieldOrElseTheDataMean) {
    const sim::SensorModel model = random_sensor_model(7);
    sim::SensorModel recorder = model;
    const Samples samples = record_free(recorder, 400, 7);
    FitOptions options;
    options.expected_field_ut = 47.0;
    EXPECT_NEAR(fit_ellipsoid(samples, options).quality.mean_field_ut, 47.0, 1e-9);
    options.expected_field_ut = 0.5;  // any positive field is a scale, under 1 uT too
    EXPECT_NEAR(fit_ellipsoid(samples, options).quality.mean_field_ut, 0.5, 1e-9);
    options.gain_lsb_per_gauss = 3000.0;  // the counts read as a QMC5883L's: recorded with the fit
    EXPECT_EQ(fit_ellipsoid(samples, options).gain_lsb_per_gauss, 3000.0);
    const Calibration own = fit_ellipsoid(samples);
    double raw_mean = 0.0;
    for (const Sample& s : samples) raw_mean += (s.raw * 100.0 / 1090.0 - own.offset_ut).norm() / samples.size();
    EXPECT_NEAR(own.quality.mean_field_ut, raw_mean, 1e-9);
}

TEST(FitEllipsoid, RejectsAndCountsOutliersWithoutBeingBiased) {
    // 30 of 630 readings disturbed: 20 while a car adds 12 uT in one world direction, 10 with
    // a 40-count spike on one axis (a bump). A strength fit sees a disturbance only through
    // the change of |field| it causes (one across the field looks like another direction and
    // does no harm): those beyond 6 sigma must be rejected, those under 4 sigma cannot be.
    const double sigma = reading_sigma_ut(2.0);
    const sim::SensorModel model = random_sensor_model(11);
    const Eigen::Matrix3d a_inverse = model.errors().distortion.inverse();
    const auto strength = [&](const Eigen::Vector3d& counts) {
        return (a_inverse * (counts * 100.0 / 1090.0 - model.errors().offset_ut)).norm();
    };
    sim::SensorModel recorder = model;
    Samples samples = record_free(recorder, 600, 11);
    const Samples clean = record_free(recorder, 30, 12);
    int must_reject = 0, may_reject = 0;
    for (std::size_t i = 0; i < clean.size(); ++i) {
        Sample s = clean[i];
        if (i < 20) s.raw += model.errors().distortion * Eigen::Vector3d(7.0, -9.0, 3.5) * 10.9;
        else s.raw[i % 3] += 40.0;
        const double change = std::abs(strength(s.raw) - strength(clean[i].raw));
        must_reject += change > 6.0 * sigma;
        may_reject += change > 4.0 * sigma;
        samples.insert(samples.begin() + static_cast<std::ptrdiff_t>(20 * i + 5), s);
    }
    ASSERT_GE(must_reject, 20);  // the test's own premise: most disturbances are visible
    const Calibration cal = fit_ellipsoid(samples);
    EXPECT_GE(cal.quality.rejected_count, must_reject);
    EXPECT_LE(cal.quality.rejected_count, may_reject + 2);  // a clean reading beyond 5 sigma is rare
    EXPECT_EQ(cal.quality.sample_count + cal.quality.rejected_count, 630);
    EXPECT_LT((cal.offset_ut - model.errors().offset_ut).norm(), 5.0 * sigma * std::sqrt(3.0 / 600.0));
    EXPECT_LT(shape_error(cal, model), 5.0 * sigma / 50.0 * std::sqrt(9.0 / 600.0));
}

TEST(FitEllipsoid, ExpectedHeadingErrorFollowsNoiseAndReadingCount) {
    // The estimate scales as sigma / sqrt(N): four times the readings halve it, twice the
    // noise doubles it (within the scatter of the residual estimate).
    const auto expected = [](double noise, int count) {
        sim::SensorModel model = random_sensor_model(21, 65.0, noise);
        return fit_ellipsoid(record_free(model, count, 21)).quality.expected_heading_error_deg;
    };
    const double base = expected(2.0, 200);
    EXPECT_GT(base, 0.0);
    EXPECT_NEAR(expected(2.0, 800) / base, 0.5, 0.1);
    EXPECT_NEAR(expected(4.0, 200) / base, 2.0, 0.3);
}

TEST(FitEllipsoid, ExpectedHeadingErrorFallsWithTheHorizontalField) {
    // A heading is the angle of the horizontal field: its noise-driven error goes as
    // sigma / (F cos I). The same readings judged at the place's 0 and 60 degrees of dip.
    sim::SensorModel model = random_sensor_model(22, 65.0, 2.0);
    const Samples samples = record_free(model, 400, 22);
    const auto uncertainty = [&](double dip) {
        FitOptions options;
        options.expected_inclination_deg = dip;
        return fit_ellipsoid(samples, options).quality.estimate_parts.uncertainty_deg;
    };
    EXPECT_NEAR(uncertainty(60.0) / uncertainty(0.0), 2.0, 0.3) << "1 / cos 60";
}

TEST(FitEllipsoid, IgnoresFaceRows) {
    const sim::SensorModel model = random_sensor_model(31);
    sim::SensorModel recorder = model;
    Samples samples = record_free(recorder, 300, 31);
    samples.push_back({Eigen::Vector3d(9000.0, 0.0, 0.0), Face::PlusZ, 0.0});  // would be a gross outlier
    const Calibration cal = fit_ellipsoid(samples);
    EXPECT_EQ(cal.quality.sample_count, 300);
    EXPECT_EQ(cal.quality.rejected_count, 0);
}

TEST(FitEllipsoidRefusals, TooFewReadings) {
    sim::SensorModel model = random_sensor_model(41);
    EXPECT_THAT(fit_error_of([&] { fit_ellipsoid(record_free(model, 40, 41)); }),
                AllOf(HasSubstr("40 free-rotation readings are too few"), HasSubstr("at least 60")));
}

TEST(FitEllipsoidRefusals, RotationAboutOneAxisOnly) {
    // Turning on a table: the readings trace one circle in one plane.
    sim::SensorModel model = random_sensor_model(42);
    Samples samples;
    for (int i = 0; i < 300; ++i) {
        model.set_orientation(sim::level_orientation(1.2 * i));
        samples.push_back({model.sample_counts(), std::nullopt, std::nullopt});
    }
    EXPECT_THAT(fit_error_of([&] { fit_ellipsoid(samples); }), AllOf(HasSubstr("one plane"), HasSubstr("one axis")));
}

// The thickness is the thinnest spread against the widest, in percent: a circle of radius 50
// with its readings alternately 5 above and below its plane spreads 50 / sqrt(2) across and 5
// through, 100 * 5 * sqrt(2) / 50 = 14.1 %, under the 15 % asked; 60 readings (the fewest)
// 2 above and below, 5.66 %: a ratio of spreads, whatever the readings' count.
TEST(FitEllipsoidRefusals, TheThicknessNamedIsTheThinnestSpreadAgainstTheWidest) {
    const auto thickness_refusal = [](int count, double height) {
        std::vector<Eigen::Vector3d> points;
        for (int i = 0; i < count; ++i) {
            const double a = 2.0 * M_PI * i / count;
            points.push_back(
                Eigen::Vector3d(10.0 + 50.0 * std::cos(a), -20.0 + 50.0 * std::sin(a), 30.0 + (i % 2 ? height : -height)));
        }
        return fit_error_of([&] { estimate_ellipsoid_shape(points, 0.05, FitOptions{}); });
    };
    EXPECT_THAT(thickness_refusal(120, 5.0),
                HasSubstr("the readings lie in one plane (thickness 14.1 % of their width, need at least 15 %)"));
    EXPECT_THAT(thickness_refusal(60, 2.0),
                HasSubstr("the readings lie in one plane (thickness 5.66 % of their width, need at least 15 %)"));
}

TEST(FitEllipsoidRefusals, AGainThatIsNoPositiveNumberIsNamed) {
    sim::SensorModel model = random_sensor_model(44);
    const Samples samples = record_free(model, 300, 44);
    for (const double gain : {0.0, -1090.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
        FitOptions options;
        options.gain_lsb_per_gauss = gain;
        EXPECT_THAT(fit_error_of([&] { fit_ellipsoid(samples, options); }), HasSubstr("is not a positive number")) << gain;
    }
    // Any positive gain is one, under 1 LSB/gauss too (the same readings in such counts); an
    // expected field must be positive, so 0 uT is refused by name.
    Samples in_half_counts = samples;
    for (Sample& s : in_half_counts) s.raw *= 0.5 / 1090.0;
    FitOptions half;
    half.gain_lsb_per_gauss = 0.5;
    const Calibration reference = fit_ellipsoid(samples);
    EXPECT_LT((fit_ellipsoid(in_half_counts, half).offset_ut - reference.offset_ut).norm(), 1e-6 * reference.offset_ut.norm());
    FitOptions no_field;
    no_field.expected_field_ut = 0.0;
    EXPECT_THAT(fit_error_of([&] { fit_ellipsoid(samples, no_field); }), HasSubstr("expected field 0 uT is not a positive number"));
}

TEST(FitEllipsoidRefusals, HalfTheSphereEmpty) {
    sim::SensorModel model = random_sensor_model(43);
    const Samples samples = record_free(model, 600, 43, true, [](const Eigen::Vector3d& h) { return h.z() > 0.0; });
    EXPECT_THAT(fit_error_of([&] { fit_ellipsoid(samples); }),
                AllOf(HasSubstr("cover only"), HasSubstr("% of the direction sphere"), HasSubstr("need at least 60 %")));
}

// The coverage limit on both sides: the figure counts whole cells of 100, so exactly 60 % is a
// coverage readings reach, and it is enough; 59 % is refused, naming both figures.
TEST(FitEllipsoidRefusals, ExactlySixtyPercentOfTheSphereIsEnough) {
    EllipsoidShape shape;
    shape.coverage_percent = kMinCoveragePercent;
    EXPECT_NO_THROW(check_ellipsoid_coverage(shape));
    shape.coverage_percent = kMinCoveragePercent - 1.0;
    EXPECT_THAT(fit_error_of([&] { check_ellipsoid_coverage(shape); }),
                HasSubstr("the readings cover only 59 % of the direction sphere (need at least 60 %)"));
}

TEST(FitEllipsoidRefusals, FieldThatChangesWhileRecording) {
    // The field's strength wanders by +-12 % (iron moving nearby): no ellipsoid explains it.
    sim::SensorModel model = random_sensor_model(44);
    std::mt19937_64 rng(44);
    std::uniform_real_distribution<double> wander(0.88, 1.12);
    Samples samples;
    for (int i = 0; i < 600; ++i) {
        model.set_orientation(magcald::test::random_orientation(rng));
        const Eigen::Vector3d h = model.body_field_ut() * wander(rng);
        const Eigen::Vector3d counts = (model.errors().distortion * h + model.errors().offset_ut) * 10.9;
        samples.push_back({counts.array().round().matrix(), std::nullopt, std::nullopt});
    }
    EXPECT_THAT(fit_error_of([&] { fit_ellipsoid(samples); }),
                AllOf(HasSubstr("do not lie on an ellipsoid"), HasSubstr("field-strength spread")));
}

TEST(FitEllipsoidRefusals, ImplausiblySquashedShape) {
    // One axis at a fifth of the others' gain: beyond any soft iron, the fit is not believed.
    sim::SensorErrors errors;
    errors.distortion = Eigen::Vector3d(1.0, 1.0, 0.2).asDiagonal();
    errors.noise_counts = 2.0;
    sim::SensorModel model(sim::WorldField{50.0, 65.0}, errors, 1090.0, 45);
    EXPECT_THAT(fit_error_of([&] { fit_ellipsoid(record_free(model, 600, 45)); }),
                AllOf(HasSubstr("ill-conditioned"), HasSubstr("soft-iron axes"), HasSubstr("need at most 4")));
}
