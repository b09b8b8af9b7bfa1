// The first half of the six-face fits: where the centre of each face's circle lies in the raw
// space (see shared six-face.md, eq. 2.1), how sure it is, and how noisy the data are. Pure math.
#pragma once

#include "magcald/core/samples.hpp"

#include <Eigen/Core>
#include <array>

namespace magcald {

// Turn labels closer than this are one position (people type 180 or 179.9); the six-face
// and hybrid fits both pair positions with it.
inline constexpr double kPositionToleranceDeg = 0.5;

// The angle between two turn labels, 0..180 degrees (359 and 1 are 2 apart).
double turn_distance_deg(double a_deg, double b_deg);

struct FaceCentre {
    Eigen::Vector3d centre_ut = Eigen::Vector3d::Zero();
    double variance_factor = 0.0;  // centre variance per axis = factor * noise^2
    int samples_used = 0;
    bool from_ellipse = false;     // whole turn, centred by a planar ellipse fit
};

struct FaceCentres {
    std::array<FaceCentre, 6> faces;  // in kAllFaces order
    double noise_ut = 0.0;            // per-axis noise of one reading used for the checks
    bool noise_measured = false;      // false: no repeats or residuals, noise_ut was assumed
    // The scatter that moves a whole turn's centre: its readings' distance from the ellipse in
    // the plane, at least noise_ut. A brick rocking through its turns tips each reading, and a
    // tip moves it V / H times further in the plane than along the up axis (2.1 times at 65
    // degrees of inclination): pooled with the out-of-plane part, as noise_ut is, it said a
    // third less than the centres really scatter.
    double centre_noise_ut = 0.0;
    int samples_used = 0;

    const FaceCentre& operator[](Face face) const { return faces[static_cast<std::size_t>(face)]; }
    double centre_sigma_ut(Face face) const;
};

struct CentreOptions {
    double gain_lsb_per_gauss = 1090.0;
    double assumed_noise_counts = 2.0;     // HMC5883L spec noise, used when the data cannot show it
    double min_turn_coverage_deg = 270.0;  // a whole-turn face must cover this much of the turn
};

// Refuses (FitError) saturated (is_saturated_count at the gain) or non-finite samples, naming
// the sample and face, and samples that all read the same (a chip that is not measuring).
void check_fit_samples(const Samples& samples, double gain_lsb_per_gauss);

// The paper's rule: on every face the mean of the samples at turn 0 and at turn 180 (a few
// tenths of a degree of labelling slack); Pc = (P1 + P2) / 2. Throws FitError naming the face
// and the position that is missing.
FaceCentres seed_face_centres(const Samples& samples, const CentreOptions& options);

// Every sample: a face with any sample lacking a turn value is a whole turn and is centred by a
// planar ellipse fit over all its samples; otherwise the centre is the mean over every pair of
// positions 180 degrees apart. Throws FitError naming the face that is missing or unusable.
FaceCentres six_face_centres(const Samples& samples, const CentreOptions& options);

}  // namespace magcald
