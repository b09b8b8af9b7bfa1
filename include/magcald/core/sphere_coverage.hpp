// How much of the direction sphere a set of readings covers (MotionCal's "gaps" idea, turned
// round): the sphere is cut into equal-area cells and coverage is the share of cells that hold
// at least one direction. Pure math.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <span>

namespace magcald {

// The partition: a polar cap at each pole and collars of (nearly) square cells between them,
// each collar cut into equal sectors; collar edges sit where the cumulative cell count says,
// so every cell has area exactly 4 pi / kSphereCellCount. The southern half mirrors the
// northern one, so a hemisphere (z > 0 or z < 0) is exactly half of the cells.
inline constexpr int kSphereCellCount = 100;

// The cell (0 .. kSphereCellCount - 1) a direction falls in; the vector need not be unit
// length. A zero or non-finite vector gives -1.
int sphere_cell_of(const Eigen::Vector3d& direction);

// A unit direction inside the cell (its centre in z and longitude), for tests and plots.
Eigen::Vector3d sphere_cell_centre(int cell);

// Share (0..1) of the cells holding at least one of the directions; zero vectors are ignored.
double sphere_coverage(std::span<const Eigen::Vector3d> directions);

// The largest part of the sphere that holds no reading, as a direction a person can be told to
// turn to: of the six sides, twelve edges and eight corners of a box (unit vectors), the one
// with the most empty cells within kEmptyRegionRadiusDeg of it (on a tie, the one of fewer
// axes: a side before an edge before a corner), leaving out the directions `passed_over`
// (named before, and their empty cells found out of reach). Empty when no empty cell is left
// near a direction not passed over.
inline constexpr double kEmptyRegionRadiusDeg = 40.0;
struct EmptyRegion {
    Eigen::Vector3d direction;
    int empty_cells = 0;  // within kEmptyRegionRadiusDeg
    int named_axes = 1;   // 1 a side, 2 an edge, 3 a corner
};
std::optional<EmptyRegion> largest_empty_region(const std::array<bool, kSphereCellCount>& covered,
                                               std::span<const Eigen::Vector3d> passed_over = {});

}  // namespace magcald
