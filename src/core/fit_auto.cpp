#include "magcald/core/fit_auto.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <set>

namespace magcald {

std::vector<MethodChoice> candidate_methods(const Samples& samples) {
    int free_rows = 0, face_rows = 0;
    std::set<Face> faces;
    std::set<int> poses;
    for (const Sample& s : samples) {
        if (!s.face) {
            ++free_rows;
            if (s.pose && s.accel_g) poses.insert(*s.pose);
            continue;
        }
        ++face_rows;
        faces.insert(*s.face);
    }
    if (free_rows + face_rows == 0) throw FitError("there are no samples to fit");
    std::vector<MethodChoice> choices;
    if (free_rows > 0 && face_rows > 0)
        choices.push_back({CalibrationMethod::Hybrid,
                           fmt::format("{} free-rotation rows and {} face rows on {} faces: the ellipsoid gives offset "
                                       "and shape, the faces the rotation to the body",
                                       free_rows, face_rows, faces.size())});
    // Below the brick's methods: a brick's faces name the body's own axes, the poses only the
    // accelerometer's.
    if (!poses.empty())
        choices.push_back({CalibrationMethod::Gravity,
                           fmt::format("{} free-rotation rows and {} still poses with the accelerometer: the "
                                       "ellipsoid gives offset and shape, the poses' gravity the rotation to the "
                                       "accelerometer's frame",
                                       free_rows, poses.size())});
    if (face_rows > 0)
        choices.push_back({CalibrationMethod::SixFace,
                           fmt::format("{} face rows on {} faces{}: the faces give gains, axes, offset and rotation",
                                       face_rows, faces.size(), free_rows > 0 ? "" : " and no free-rotation rows")});
    if (free_rows > 0)
        choices.push_back({CalibrationMethod::Ellipsoid,
                           fmt::format("{} free-rotation rows{}: offset and soft iron only; without a gravity "
                                       "reference the sensor's tilt in the body stays (e degrees of tilt cost about "
                                       "e tan(inclination) degrees of heading)",
                                       free_rows, face_rows > 0 ? "" : " and no face rows")});
    return choices;
}

AutoFit fit_auto(const Samples& samples, const FitOptions& options) {
    std::string refusals;
    for (const MethodChoice& choice : candidate_methods(samples)) {
        try {
            AutoFit result{fit(choice.method, samples, options), choice.method, {}};
            result.reason = fmt::format("{}: {}{}", method_name(choice.method), choice.reason,
                                        refusals.empty() ? "" : " (" + refusals + ")");
            return result;
        } catch (const FitError& e) {
            refusals += fmt::format("{}{} refused: {}", refusals.empty() ? "" : "; ", method_name(choice.method), e.what());
        }
    }
    throw FitError("auto: every method the data could support refused: " + refusals);
}

}  // namespace magcald
