// A planar ellipse fitted to 3-D points: what one face of the brick traces in the raw
// space while it is turned through a whole turn (see shared six-face.md). Pure math.
#pragma once

#include <Eigen/Core>
#include <string_view>
#include <vector>

namespace magcald {

struct PlanarEllipse {
    Eigen::Vector3d centre;          // centre of the ellipse, back in 3-D
    Eigen::Vector3d normal;          // unit normal of the fitted plane (sign arbitrary)
    double mean_radius = 0.0;        // mean distance of the points from the centre
    double coverage_deg = 0.0;       // 360 minus the largest angular gap between points
    double rms_in_plane = 0.0;       // RMS distance of the points from the ellipse, in the plane
    double rms_out_of_plane = 0.0;   // RMS distance of the points from the plane
    int point_count = 0;
};

// Least-squares plane through the points, then a conic a u^2 + b uv + c v^2 + d u + e v + f = 0
// in plane coordinates under the rotation-invariant normalisation a + c = 1 (never zero for an
// ellipse), so the fit is linear. Throws FitError when there are fewer than 6 points, the points
// do not span a plane, or the conic is not an ellipse. `what` names the data in messages.
PlanarEllipse fit_planar_ellipse(const std::vector<Eigen::Vector3d>& points, std::string_view what);

}  // namespace magcald
