// rotation_between (rotation.hpp): the shortest rotation from one direction onto another.
#include "magcald/core/rotation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

using namespace magcald;

namespace {

struct DirectionPair {
    Eigen::Vector3d from, to;
};

// Pairs at every angle the callers meet: equal, a right angle, oblique, nearly and exactly
// opposite (a face-down pose in the tests: -z onto +z), not unit length.
std::vector<DirectionPair> pairs() {
    return {{{0, 0, 1}, {0, 0, 1}},  {{1, 0, 0}, {0, 1, 0}},   {{0.3, -2.0, 0.5}, {4.0, 1.0, -1.0}},
            {{0, 0, -1}, {0, 0, 1}}, {{1, 0, 0}, {-1, 0, 0}},  {{0.2, 0.3, -0.9}, {-0.2, -0.3, 0.9}},
            {{0, 0, -1}, {1e-7, 0, 1}}, {{5.0, 0, 0}, {0, 0, -0.01}}};
}

TEST(RotationBetween, TurnsTheFirstDirectionOntoTheSecond) {
    for (const DirectionPair& p : pairs()) {
        const Eigen::Quaterniond q = rotation_between(p.from, p.to);
        EXPECT_NEAR(q.norm(), 1.0, 1e-12);
        EXPECT_NEAR((q * p.from.normalized() - p.to.normalized()).norm(), 0.0, 1e-9)
            << p.from.transpose() << " onto " << p.to.transpose();
    }
}

TEST(RotationBetween, TurnsNoFurtherThanTheAngleBetweenThem) {
    for (const DirectionPair& p : pairs()) {
        const double between = std::acos(std::clamp(p.from.normalized().dot(p.to.normalized()), -1.0, 1.0));
        const double turned = Eigen::AngleAxisd(rotation_between(p.from, p.to)).angle();
        EXPECT_NEAR(turned, between, 1e-7) << p.from.transpose() << " onto " << p.to.transpose();
    }
}

TEST(RotationBetween, OppositeDirectionsTurnHalfATurnAboutAnAxisAcrossThem) {
    const Eigen::Vector3d from(0.2, 0.3, -0.9);
    const Eigen::AngleAxisd turn(rotation_between(from, -from));
    EXPECT_NEAR(turn.angle(), std::numbers::pi, 1e-12);
    EXPECT_NEAR(turn.axis().dot(from.normalized()), 0.0, 1e-12);
}

TEST(RotationBetween, EqualDirectionsAreNoTurn) {
    const Eigen::Quaterniond q = rotation_between(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(2, 4, 6));
    EXPECT_NEAR(q.w(), 1.0, 1e-12);
    EXPECT_NEAR(q.vec().norm(), 0.0, 1e-12);
}

}  // namespace
