#include "magcald/core/sphere_coverage.hpp"
#include "magcald/core/units.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace magcald {
namespace {

struct Collar {
    double z_top = 1.0;     // edges in z = cos(colatitude); equal area means equal steps in z per cell
    double z_bottom = 1.0;
    int sectors = 1;
    int first_cell = 0;
};

// The northern half after Leopardi's recursive zonal equal-area construction: a cap of one
// cell, then collars of about one cell side in height whose cell counts are rounded with the
// rounding error carried on, so their sum is exact. Each collar's edges then follow from the
// cumulative count: a cap of colatitude t has area 2 pi (1 - cos t), so z = 1 - 2 S / N.
std::vector<Collar> northern_collars() {
    constexpr int n = kSphereCellCount;
    constexpr int half = n / 2;
    const double cell_area = 4.0 * kPi / n;
    const double cap_angle = 2.0 * std::asin(std::sqrt(1.0 / n));
    const int collar_count = std::max(1, static_cast<int>(std::lround((kPi / 2.0 - cap_angle) / std::sqrt(cell_area))));
    const double collar_angle = (kPi / 2.0 - cap_angle) / collar_count;

    std::vector<Collar> collars;
    collars.push_back({1.0, 1.0 - 2.0 / n, 1, 0});
    int cumulative = 1;
    double carry = 0.0;
    for (int i = 0; i < collar_count; ++i) {
        const double top = cap_angle + i * collar_angle, bottom = top + collar_angle;
        const double ideal = 2.0 * kPi * (std::cos(top) - std::cos(bottom)) / cell_area + carry;
        int cells = i + 1 == collar_count ? half - cumulative : static_cast<int>(std::lround(ideal));
        carry = ideal - cells;
        collars.push_back({1.0 - 2.0 * cumulative / n, 1.0 - 2.0 * (cumulative + cells) / n, cells, cumulative});
        cumulative += cells;
    }
    collars.back().z_bottom = 0.0;  // exact, whatever the rounding left
    return collars;
}

const std::vector<Collar>& collars() {
    static const std::vector<Collar> table = northern_collars();
    return table;
}

int sector_of(double longitude, int sectors) {
    double turn = longitude / (2.0 * kPi);
    turn -= std::floor(turn);
    return std::min(static_cast<int>(turn * sectors), sectors - 1);
}

}  // namespace

int sphere_cell_of(const Eigen::Vector3d& direction) {
    const double length = direction.norm();
    if (!(length > 0.0) || !std::isfinite(length)) return -1;
    const Eigen::Vector3d u = direction / length;
    const bool south = u.z() < 0.0;
    const double z = std::abs(u.z());
    // The southern half mirrors the northern one: its cells are numbered after the northern ones.
    const auto& table = collars();
    const auto it = std::find_if(table.begin(), table.end(), [z](const Collar& c) { return z >= c.z_bottom; });
    const Collar& collar = it == table.end() ? table.back() : *it;
    const int sector = sector_of(std::atan2(u.y(), u.x()), collar.sectors);
    const int north_cell = collar.first_cell + sector;
    return south ? kSphereCellCount / 2 + north_cell : north_cell;
}

Eigen::Vector3d sphere_cell_centre(int cell) {
    const int half = kSphereCellCount / 2;
    const bool south = cell >= half;
    const int north_cell = south ? cell - half : cell;
    const auto& table = collars();
    const auto it = std::find_if(table.begin(), table.end(),
                                 [north_cell](const Collar& c) { return north_cell < c.first_cell + c.sectors; });
    const Collar& collar = *it;
    const double z = collar.sectors == 1 ? 1.0 : (collar.z_top + collar.z_bottom) / 2.0;
    const double longitude = 2.0 * kPi * (north_cell - collar.first_cell + 0.5) / collar.sectors;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {r * std::cos(longitude), r * std::sin(longitude), south ? -z : z};
}

double sphere_coverage(std::span<const Eigen::Vector3d> directions) {
    std::array<bool, kSphereCellCount> hit{};
    for (const Eigen::Vector3d& d : directions) {
        const int cell = sphere_cell_of(d);
        if (cell >= 0) hit[static_cast<std::size_t>(cell)] = true;
    }
    return static_cast<double>(std::count(hit.begin(), hit.end(), true)) / kSphereCellCount;
}

}  // namespace magcald

namespace magcald {

std::optional<EmptyRegion> largest_empty_region(const std::array<bool, kSphereCellCount>& covered,
                                               std::span<const Eigen::Vector3d> passed_over) {
    // The 26 directions a person can name: the six sides, the twelve edges, the eight corners.
    std::optional<EmptyRegion> best;
    const double within = std::cos(kEmptyRegionRadiusDeg * kDegToRad);
    for (int x = -1; x <= 1; ++x) {
        for (int y = -1; y <= 1; ++y) {
            for (int z = -1; z <= 1; ++z) {
                if (x == 0 && y == 0 && z == 0) continue;
                const Eigen::Vector3d direction = Eigen::Vector3d(x, y, z).normalized();
                if (std::any_of(passed_over.begin(), passed_over.end(),
                                [&direction](const Eigen::Vector3d& d) { return d.dot(direction) > 0.999; }))
                    continue;
                int empty = 0;
                for (int cell = 0; cell < kSphereCellCount; ++cell)
                    if (!covered[static_cast<std::size_t>(cell)] && sphere_cell_centre(cell).dot(direction) >= within)
                        ++empty;
                // On a tie the simpler words: a side before an edge before a corner.
                const int simplicity = std::abs(x) + std::abs(y) + std::abs(z);
                if (empty > 0 && (!best || empty > best->empty_cells ||
                                  (empty == best->empty_cells && simplicity < best->named_axes)))
                    best = EmptyRegion{direction, empty, simplicity};
            }
        }
    }
    return best;
}

}  // namespace magcald
