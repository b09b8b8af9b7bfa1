// How much of a whole turn about the vertical a face has covered (pure, no I/O).
// While the brick turns on one face, the raw readings trace a circle (an ellipse, with the
// sensor's errors) in the plane of the two body axes the face does not name. Coverage is the
// fraction of 360 degrees of in-plane angle, around the running centre of that circle, that
// has readings.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <span>
#include <vector>

namespace magcald {

struct Circle2d {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    double radius = 0.0;
};

// Algebraic (Kasa) least-squares circle through 2-D points; nullopt for fewer than three
// points or points on a line.
std::optional<Circle2d> fit_circle_2d(std::span<const Eigen::Vector2d> points);

struct TurnCoverageOptions {
    int bins = 36;                  // 10-degree bins
    double min_radius_counts = 40;  // below this the circle is noise, not a turn
};

class TurnCoverage {
public:
    // `face_axis` 0..2 is the body axis pointing up; the other two span the plane.
    explicit TurnCoverage(int face_axis, TurnCoverageOptions options = {});

    void add(const Eigen::Vector3d& reading);
    void clear();

    // 0..1. Zero until the points form a believable arc (radius above the minimum, the
    // points spread over at least about 60 degrees of it).
    double fraction() const;
    std::optional<Circle2d> circle() const;
    // Mean of the reading along the face axis (the normal of the turn's plane); 0 with none.
    double mean_normal() const;
    // Largest distance of a reading along the face axis from that mean.
    double normal_excursion() const;
    std::size_t count() const { return points_.size(); }
    // Centre of the turn in 3-D: the in-plane circle centre and the mean along the axis.
    std::optional<Eigen::Vector3d> centre() const;

private:
    Eigen::Vector2d in_plane(const Eigen::Vector3d& reading) const;

    int axis_;
    int u_;
    int v_;
    TurnCoverageOptions options_;
    std::vector<Eigen::Vector2d> points_;
    std::vector<double> normals_;
};

}  // namespace magcald
