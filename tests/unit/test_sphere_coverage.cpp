#include "magcald/core/sphere_coverage.hpp"
#include "test_free_rotation_support.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

using namespace magcald;
using magcald::test::fibonacci_sphere;

namespace {

std::vector<Eigen::Vector3d> cell_centres(int first, int count) {
    std::vector<Eigen::Vector3d> v;
    for (int c = first; c < first + count; ++c) v.push_back(sphere_cell_centre(c));
    return v;
}

// The northern half's cap and collars, top down, read from the cells' centres: each one's
// centre z and its number of cells.
std::vector<std::pair<double, int>> northern_collars() {
    std::vector<std::pair<double, int>> collars;
    for (int cell = 0; cell < kSphereCellCount / 2; ++cell) {
        const double z = sphere_cell_centre(cell).z();
        if (collars.empty() || std::abs(collars.back().first - z) > 1e-12) collars.emplace_back(z, 0);
        ++collars.back().second;
    }
    return collars;
}

}  // namespace

// A centre is a direction (a unit vector; the caps' are the poles themselves) within its cell.
TEST(SphereCoverage, EveryCellCentreFallsInItsOwnCell) {
    for (int cell = 0; cell < kSphereCellCount; ++cell) {
        EXPECT_EQ(sphere_cell_of(sphere_cell_centre(cell)), cell);
        EXPECT_NEAR(sphere_cell_centre(cell).norm(), 1.0, 1e-12) << "cell " << cell;
    }
    EXPECT_EQ(sphere_cell_centre(0), Eigen::Vector3d(0.0, 0.0, 1.0));
    EXPECT_EQ(sphere_cell_centre(kSphereCellCount / 2), Eigen::Vector3d(0.0, 0.0, -1.0));
    EXPECT_DOUBLE_EQ(sphere_coverage(cell_centres(0, kSphereCellCount)), 1.0);
}

TEST(SphereCoverage, CountsCellsNotReadings) {
    std::vector<Eigen::Vector3d> points = cell_centres(10, 37);
    const std::vector<Eigen::Vector3d> again = cell_centres(10, 37);
    points.insert(points.end(), again.begin(), again.end());
    for (auto& p : points) p *= 1000.0;               // length does not matter
    points.push_back(Eigen::Vector3d::Zero());         // no direction: ignored
    EXPECT_DOUBLE_EQ(sphere_coverage(points), 0.37);
    EXPECT_EQ(sphere_cell_of(Eigen::Vector3d::Zero()), -1);
    EXPECT_EQ(sphere_cell_of(Eigen::Vector3d(NAN, 0.0, 1.0)), -1);
}

TEST(SphereCoverage, AHemisphereIsExactlyHalf) {
    std::vector<Eigen::Vector3d> upper, lower;
    for (const auto& p : fibonacci_sphere(20000)) (p.z() > 0.0 ? upper : lower).push_back(p);
    EXPECT_DOUBLE_EQ(sphere_coverage(upper), 0.5);
    EXPECT_DOUBLE_EQ(sphere_coverage(lower), 0.5);
}

TEST(SphereCoverage, CellsHaveEqualArea) {
    // 100000 evenly spread points: 1000 a cell if the areas are equal; the lattice's own
    // unevenness along a cell's edge is a few points.
    std::vector<int> counts(kSphereCellCount, 0);
    for (const auto& p : fibonacci_sphere(100000)) ++counts[static_cast<std::size_t>(sphere_cell_of(p))];
    for (int cell = 0; cell < kSphereCellCount; ++cell) EXPECT_NEAR(counts[static_cast<std::size_t>(cell)], 1000, 15) << cell;
}

// Leopardi's cells are about square: the northern half is a cap and four collars (100 cells:
// each about 0.35 rad a side), and in each collar a cell's width along the collar, 2 pi sin t / k
// for k cells at colatitude t, is within a factor of two of its height, the collar's equal-area
// z extent 2 k / N over sin t.
TEST(SphereCoverage, TheNorthernHalfIsACapAndFourCollarsOfAboutSquareCells) {
    const std::vector<std::pair<double, int>> collars = northern_collars();
    ASSERT_EQ(collars.size(), 5u);
    EXPECT_EQ(collars.front().second, 1) << "the cap";
    for (std::size_t i = 1; i < collars.size(); ++i) {
        const auto [z, cells] = collars[i];
        const double sin_t = std::sqrt(1.0 - z * z);
        const double width = 2.0 * std::numbers::pi * sin_t / cells;
        const double height = 2.0 * cells / kSphereCellCount / sin_t;
        EXPECT_GT(width / height, 0.5) << "collar " << i << ": " << cells << " cells at z " << z;
        EXPECT_LT(width / height, 2.0) << "collar " << i << ": " << cells << " cells at z " << z;
    }
}

// Leopardi's collars: below a cap of one cell's area, equal steps of colatitude about a cell's
// side each, and in each the whole number of cells its area holds, rounded with the rounding
// carried on: so the cells down to any collar are within half a cell of the area down to it.
TEST(SphereCoverage, EachCollarHoldsItsAreasCellsWithTheRoundingCarried) {
    const double n = kSphereCellCount, cell_area = 4.0 * std::numbers::pi / n;
    const double cap = 2.0 * std::asin(std::sqrt(1.0 / n));
    const int steps = static_cast<int>(std::lround((std::numbers::pi / 2.0 - cap) / std::sqrt(cell_area)));
    const double step = (std::numbers::pi / 2.0 - cap) / steps;
    const std::vector<std::pair<double, int>> collars = northern_collars();
    ASSERT_EQ(collars.size(), static_cast<std::size_t>(steps) + 1);
    EXPECT_EQ(collars.front().second, 1);
    double ideal = 0.0;
    int counted = 0;
    for (int i = 0; i < steps; ++i) {
        const double top = cap + i * step;
        ideal += 2.0 * std::numbers::pi * (std::cos(top) - std::cos(top + step)) / cell_area;
        counted += collars[static_cast<std::size_t>(i) + 1].second;
        EXPECT_LE(std::abs(counted - ideal), 0.5) << "down to collar " << i + 1;
    }
    EXPECT_EQ(counted, kSphereCellCount / 2 - 1);
}

// A collar's edge z = 1 - 2 S / N (S cells above it) belongs to the cells above it: a direction
// exactly on the cap's edge is the cap's, one a hair below it the first collar's first cell.
TEST(SphereCoverage, ADirectionOnTheCapsEdgeIsInTheCap) {
    const double edge = 1.0 - 2.0 / kSphereCellCount;
    const Eigen::Vector3d on_edge(std::sqrt(1.0 - edge * edge), 0.0, edge);
    ASSERT_EQ(on_edge.norm(), 1.0) << "unit length exactly, so its z stays on the edge";
    EXPECT_EQ(sphere_cell_of(on_edge), 0);
    EXPECT_EQ(sphere_cell_of(Eigen::Vector3d(on_edge.x(), 0.0, -edge)), kSphereCellCount / 2) << "the southern cap";
    const double below = std::nextafter(edge, 0.0);
    EXPECT_EQ(sphere_cell_of(Eigen::Vector3d(std::sqrt(1.0 - below * below), 0.0, below)), 1);
}

// The region named is always one of the 26 a person can name (a side, an edge, a corner), even
// where the empty cells gather about a direction between them.
TEST(SphereCoverage, TheEmptyRegionNamedIsASideAnEdgeOrACorner) {
    const Eigen::Vector3d between = Eigen::Vector3d(-2.0, 1.0, 0.0).normalized();
    std::array<bool, kSphereCellCount> covered{};
    for (int cell = 0; cell < kSphereCellCount; ++cell)
        covered[static_cast<std::size_t>(cell)] = sphere_cell_centre(cell).dot(between) < std::cos(40.0 * std::numbers::pi / 180.0);
    const auto region = largest_empty_region(covered);
    ASSERT_TRUE(region);
    const Eigen::Vector3d signs = region->direction * std::sqrt(static_cast<double>(region->named_axes));
    int nonzero = 0;
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(std::abs(signs[k]), std::round(std::abs(signs[k])), 1e-12) << region->direction.transpose();
        EXPECT_LE(std::abs(signs[k]), 1.0 + 1e-12);
        nonzero += std::abs(signs[k]) > 0.5 ? 1 : 0;
    }
    EXPECT_EQ(nonzero, region->named_axes);
}

// Each of the six sides is named when only the cells about it are empty, +z and -z as well as
// the four about the equator.
TEST(SphereCoverage, EachSideIsNamedWhenOnlyItIsEmpty) {
    for (int k = 0; k < 6; ++k) {
        const Eigen::Vector3d side = (k % 2 ? -1.0 : 1.0) * Eigen::Vector3d::Unit(k / 2);
        std::array<bool, kSphereCellCount> covered{};
        for (int cell = 0; cell < kSphereCellCount; ++cell)
            covered[static_cast<std::size_t>(cell)] = sphere_cell_centre(cell).dot(side) < std::cos(30.0 * std::numbers::pi / 180.0);
        const auto region = largest_empty_region(covered);
        ASSERT_TRUE(region) << side.transpose();
        EXPECT_LT((region->direction - side).norm(), 1e-12) << region->direction.transpose();
        EXPECT_EQ(region->named_axes, 1);
    }
}

// The equator (z exactly 0) is the northern half's: its cells are numbered first.
TEST(SphereCoverage, TheEquatorIsInTheNorthernHalf) {
    EXPECT_LT(sphere_cell_of(Eigen::Vector3d(1.0, 0.2, 0.0)), kSphereCellCount / 2);
    EXPECT_EQ(sphere_cell_of(Eigen::Vector3d(1.0, 0.2, 0.0)), sphere_cell_of(Eigen::Vector3d(1.0, 0.2, 1e-9)));
    EXPECT_GE(sphere_cell_of(Eigen::Vector3d(1.0, 0.2, -1e-9)), kSphereCellCount / 2);
}

// A direction passed over is not named again, nor one within about 2.5 degrees of it (a
// direction given back after a round trip through other units); once all 26 are passed over
// nothing is left to name.
TEST(SphereCoverage, ADirectionPassedOverIsNotNamedAgain) {
    const std::array<bool, kSphereCellCount> empty{};
    const auto first = largest_empty_region(empty);
    ASSERT_TRUE(first);
    const Eigen::Vector3d nearby =
        Eigen::AngleAxisd(2.0 * std::numbers::pi / 180.0, first->direction.unitOrthogonal()) * first->direction;
    for (const Eigen::Vector3d& passed : {first->direction, nearby}) {
        const std::vector<Eigen::Vector3d> passed_over{passed};
        const auto next = largest_empty_region(empty, passed_over);
        ASSERT_TRUE(next);
        EXPECT_LT(next->direction.dot(first->direction), 0.9) << next->direction.transpose();
    }
    std::vector<Eigen::Vector3d> all;
    for (int x = -1; x <= 1; ++x)
        for (int y = -1; y <= 1; ++y)
            for (int z = -1; z <= 1; ++z)
                if (x || y || z) all.push_back(Eigen::Vector3d(x, y, z).normalized());
    EXPECT_FALSE(largest_empty_region(empty, all));
}

// A longitude a hair below 0 (below 360) is in its collar's last cell: the turn it makes,
// 1 - 1e-300 / (2 pi), rounds to a whole 1, which must not count as a cell beyond the collar.
TEST(SphereCoverage, ALongitudeAHairBelowZeroIsInItsCollarsLastCell) {
    const Eigen::Vector3d hair_below(1.0, -1e-300, 0.5);
    const Eigen::Vector3d a_little_below(1.0, -1e-6, 0.5);
    EXPECT_EQ(sphere_cell_of(hair_below), sphere_cell_of(a_little_below));
    EXPECT_EQ(sphere_cell_of(Eigen::Vector3d(1.0, -1e-300, -0.5)), sphere_cell_of(Eigen::Vector3d(1.0, -1e-6, -0.5)));
}

TEST(SphereCoverage, OneGreatCircleCoversLittle) {
    // A turn about one axis: the directions stay on one circle, crossing a few cells only.
    std::vector<Eigen::Vector3d> circle;
    for (int i = 0; i < 3600; ++i) {
        const double a = i * std::numbers::pi / 1800.0;
        circle.emplace_back(std::cos(a), 0.3 * std::sin(a), 0.95 * std::sin(a));
    }
    const double coverage = sphere_coverage(circle);
    EXPECT_GT(coverage, 0.05);
    EXPECT_LT(coverage, 0.3);
}
