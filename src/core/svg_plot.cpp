#include "magcald/core/svg_plot.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/face_centres.hpp"
#include "magcald/core/units.hpp"

#include <Eigen/Dense>
#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

namespace magcald {
namespace {

constexpr int kPanel = 300;   // panel side, px
constexpr int kGap = 20;
constexpr int kLeft = 60;
constexpr int kTop = 60;
constexpr std::array<const char*, 6> kFaceColours{"#d62728", "#ff9896", "#1f77b4", "#aec7e8", "#2ca02c", "#98df8a"};
constexpr std::array<const char*, 3> kAxisColours{"#d62728", "#1f77b4", "#2ca02c"};
constexpr std::array<const char*, 3> kAxisNames{"X", "Y", "Z"};
// Projections: horizontal axis, vertical axis.
constexpr std::array<std::array<int, 2>, 3> kProjections{{{0, 1}, {1, 2}, {2, 0}}};

std::size_t face_index(Face face) {
    return static_cast<std::size_t>(std::find(kAllFaces.begin(), kAllFaces.end(), face) - kAllFaces.begin());
}

// Maps data coordinates of one panel to pixels.
struct Panel {
    double x0, y0;        // top-left, px
    Eigen::Vector3d mid;  // data point at the panel centre
    double half_range;    // data units from the centre to an edge
    int h, v;             // projected axes

    double px(const Eigen::Vector3d& p) const { return x0 + kPanel / 2.0 + (p[h] - mid[h]) / half_range * kPanel / 2.0; }
    double py(const Eigen::Vector3d& p) const { return y0 + kPanel / 2.0 - (p[v] - mid[v]) / half_range * kPanel / 2.0; }
};

struct Row {
    std::string label;
    std::vector<std::pair<Eigen::Vector3d, std::size_t>> points;  // value, face index (6 = none)
    std::vector<std::pair<Eigen::Vector3d, std::size_t>> centres;
    Eigen::Vector3d origin;
    std::array<Eigen::Vector3d, 3> axes;  // arrows from origin
    std::optional<double> reference_radius;
};

void draw_panel(std::string& svg, const Panel& panel, const Row& row) {
    svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#fafafa\" stroke=\"#999\"/>\n",
                       panel.x0, panel.y0, kPanel, kPanel);
    svg += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"13\" text-anchor=\"middle\">{} {}{} (uT)</text>\n",
                       panel.x0 + kPanel / 2.0, panel.y0 - 6, row.label, kAxisNames[static_cast<std::size_t>(panel.h)],
                       kAxisNames[static_cast<std::size_t>(panel.v)]);
    if (row.reference_radius) {
        svg += fmt::format(
            "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\" fill=\"none\" stroke=\"#bbb\" stroke-dasharray=\"4 3\"/>\n",
            panel.px(row.origin), panel.py(row.origin), *row.reference_radius / panel.half_range * kPanel / 2.0);
    }
    // One path of round dots per face keeps the file small.
    for (std::size_t face = 0; face <= 6; ++face) {
        std::string dots;
        for (const auto& [p, f] : row.points) {
            if (f == face) dots += fmt::format("M{:.1f} {:.1f}h0", panel.px(p), panel.py(p));
        }
        if (dots.empty()) continue;
        svg += fmt::format("<path d=\"{}\" stroke=\"{}\" stroke-width=\"2.6\" stroke-linecap=\"round\"/>\n", dots,
                           face < 6 ? kFaceColours[face] : "#555");
    }
    for (const auto& centre : row.centres) {
        const double x = panel.px(centre.first), y = panel.py(centre.first);
        svg += fmt::format("<path d=\"M{:.1f} {:.1f}l8 8m0 -8l-8 8\" stroke=\"#000\" stroke-width=\"2\"/>\n", x - 4,
                           y - 4);
    }
    for (std::size_t k = 0; k < 3; ++k) {
        const Eigen::Vector3d tip = row.origin + row.axes[k];
        svg += fmt::format(
            "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"2.5\" "
            "marker-end=\"url(#arrow{})\"/>\n",
            panel.px(row.origin), panel.py(row.origin), panel.px(tip), panel.py(tip), kAxisColours[k], k);
    }
}

// The data range that holds every point of a row, and the middle of it, per axis.
std::pair<Eigen::Vector3d, double> frame_of(const Row& row) {
    Eigen::Vector3d lo = row.origin, hi = row.origin;
    for (const auto& [p, face] : row.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    for (const auto& axis : row.axes) {
        lo = lo.cwiseMin(row.origin + axis);
        hi = hi.cwiseMax(row.origin + axis);
    }
    const double half = std::max(((hi - lo) / 2.0).maxCoeff() * 1.1, 1e-6);
    return {(lo + hi) / 2.0, half};
}

std::vector<std::pair<Eigen::Vector3d, std::size_t>> face_centres_ut(const Samples& samples, double gain) {
    std::vector<std::pair<Eigen::Vector3d, std::size_t>> out;
    try {
        CentreOptions options;
        options.gain_lsb_per_gauss = gain;
        const FaceCentres centres = six_face_centres(samples, options);
        for (std::size_t i = 0; i < 6; ++i) out.emplace_back(centres.faces[i].centre_ut, i);
    } catch (const FitError&) {
        // Faces missing or unusable: the plot still shows the readings, without centres.
    }
    return out;
}

constexpr int kMapHeight = 160;  // the direction map's height, px; its width is the three panels'

// The free rows' corrected directions on an equal-area map of the sphere (longitude across,
// z = sin(latitude) up, so equal areas of the sphere are equal areas of the map): the parts of
// the sphere the free rotation missed are the empty parts of the map.
void draw_direction_map(std::string& svg, double x0, double y0, const std::vector<Eigen::Vector3d>& directions) {
    const double width = 3 * kPanel + 2 * kGap;
    svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#f4f4f8\" stroke=\"#999\"/>\n", x0,
                       y0, width, kMapHeight);
    svg += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"13\" text-anchor=\"middle\">free rotation: directions of the "
                       "corrected readings (equal-area map: longitude across, +z at the top)</text>\n",
                       x0 + width / 2.0, y0 - 6);
    for (double z : {-0.5, 0.0, 0.5})  // height lines: each band between them is a quarter of the sphere
        svg += fmt::format("<line x1=\"{}\" y1=\"{:.1f}\" x2=\"{}\" y2=\"{:.1f}\" stroke=\"#ccc\"/>\n", x0,
                           y0 + (1.0 - z) / 2.0 * kMapHeight, x0 + width, y0 + (1.0 - z) / 2.0 * kMapHeight);
    std::string dots;
    for (const Eigen::Vector3d& d : directions) {
        const double length = d.norm();
        if (!(length > 0.0)) continue;
        const double longitude = std::atan2(d.y(), d.x());
        dots += fmt::format("M{:.1f} {:.1f}h0", x0 + (longitude + kPi) / (2.0 * kPi) * width,
                            y0 + (1.0 - d.z() / length) / 2.0 * kMapHeight);
    }
    if (!dots.empty())
        svg += fmt::format("<path d=\"{}\" stroke=\"#555\" stroke-width=\"2.6\" stroke-linecap=\"round\"/>\n", dots);
}

}  // namespace

std::string render_calibration_svg(const Samples& samples, const Calibration& cal, const SvgPlotOptions& options) {
    const double to_ut = 100.0 / cal.gain_lsb_per_gauss;
    const double field = cal.quality.mean_field_ut > 0 ? cal.quality.mean_field_ut : 50.0;

    // Thin each face's readings evenly so the file stays small.
    std::array<std::size_t, 7> per_face{};
    for (const auto& s : samples) ++per_face[s.face ? face_index(*s.face) : 6];
    std::array<std::size_t, 7> seen{};
    Row raw{"raw", {}, {}, cal.offset_ut, {}, std::nullopt};
    Row corrected{"corrected", {}, {}, Eigen::Vector3d::Zero(), {}, field};
    std::vector<Eigen::Vector3d> free_directions;
    for (const auto& s : samples) {
        if (!s.face && !(s.raw.array() == static_cast<double>(kSaturatedCount)).any())
            free_directions.push_back(apply_calibration(cal, s.raw * to_ut));  // every one: gaps matter
        const std::size_t f = s.face ? face_index(*s.face) : 6;
        const std::size_t stride = std::max<std::size_t>(1, per_face[f] / static_cast<std::size_t>(options.points_per_face));
        if (seen[f]++ % stride != 0) continue;
        if (any_saturated(s.raw, cal.gain_lsb_per_gauss)) continue;
        const Eigen::Vector3d ut = s.raw * to_ut;
        raw.points.emplace_back(ut, f);
        corrected.points.emplace_back(apply_calibration(cal, ut), f);
    }
    raw.centres = face_centres_ut(samples, cal.gain_lsb_per_gauss);
    for (const auto& [c, f] : raw.centres) corrected.centres.emplace_back(apply_calibration(cal, c), f);
    // The recovered axes: where the body axes lie in the raw space (columns of M^-1), scaled
    // to the field; after correction they are the body axes themselves.
    const Eigen::Matrix3d inverse = cal.matrix.inverse();
    for (int k = 0; k < 3; ++k) {
        raw.axes[static_cast<std::size_t>(k)] = inverse.col(k).normalized() * field;
        corrected.axes[static_cast<std::size_t>(k)] = Eigen::Vector3d::Unit(k) * field;
    }

    const int width = kLeft + 3 * kPanel + 2 * kGap + 140;
    const int map_top = kTop + 2 * (kPanel + kGap + 10) + 10;
    const int height = free_directions.empty() ? kTop + 2 * kPanel + kGap + 60 : map_top + kMapHeight + 30;
    std::string svg = fmt::format(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
        "font-family=\"sans-serif\">\n<defs>\n",
        width, height, width, height);
    for (std::size_t k = 0; k < 3; ++k) {
        svg += fmt::format(
            "<marker id=\"arrow{}\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"6\" markerHeight=\"6\" "
            "orient=\"auto\"><path d=\"M0 0L10 5L0 10z\" fill=\"{}\"/></marker>\n",
            k, kAxisColours[k]);
    }
    svg += "</defs>\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n";
    svg += fmt::format(
        "<text x=\"{}\" y=\"28\" font-size=\"16\">{}: method {}, {} readings, field spread {:.2f} %</text>\n", kLeft,
        options.title, method_name(cal.method), samples.size(), cal.quality.field_spread_percent);

    const std::array<const Row*, 2> rows{&raw, &corrected};
    for (std::size_t r = 0; r < 2; ++r) {
        const auto [mid, half] = frame_of(*rows[r]);
        for (std::size_t p = 0; p < 3; ++p) {
            const Panel panel{static_cast<double>(kLeft + static_cast<int>(p) * (kPanel + kGap)),
                              static_cast<double>(kTop + static_cast<int>(r) * (kPanel + kGap + 10)),
                              r == 0 ? mid : Eigen::Vector3d::Zero(),
                              r == 0 ? half : std::max(half, field * 1.15),
                              kProjections[p][0],
                              kProjections[p][1]};
            draw_panel(svg, panel, *rows[r]);
        }
    }
    if (!free_directions.empty()) draw_direction_map(svg, kLeft, map_top, free_directions);
    // Legend: face colours, centre marks, axis arrows.
    const int lx = kLeft + 3 * kPanel + 2 * kGap + 15;
    int ly = kTop + 10;
    for (std::size_t i = 0; i < 6; ++i, ly += 18) {
        svg += fmt::format("<circle cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"{}\"/><text x=\"{}\" y=\"{}\" "
                           "font-size=\"12\">face {} up</text>\n",
                           lx, ly - 4, kFaceColours[i], lx + 10, ly, face_name(kAllFaces[i]));
    }
    if (per_face[6] > 0) {
        svg += fmt::format("<circle cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"#555\"/><text x=\"{}\" y=\"{}\" "
                           "font-size=\"12\">free rotation</text>\n",
                           lx, ly - 4, lx + 10, ly);
        ly += 18;
    }
    svg += fmt::format("<path d=\"M{} {}l8 8m0 -8l-8 8\" stroke=\"#000\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\" "
                       "font-size=\"12\">circle centre</text>\n",
                       lx - 4, ly - 8, lx + 10, ly);
    ly += 18;
    for (std::size_t k = 0; k < 3; ++k, ly += 18) {
        svg += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2.5\"/><text "
                           "x=\"{}\" y=\"{}\" font-size=\"12\">{} axis</text>\n",
                           lx - 6, ly - 4, lx + 6, ly - 4, kAxisColours[k], lx + 10, ly, kAxisNames[k]);
    }
    svg += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#666\">dashed: |field| {:.1f} uT</text>\n", lx - 6,
                       ly + 4, field);
    if (!free_directions.empty())
        svg += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#666\">(the sphere's outline)</text>\n",
                           lx - 6, ly + 18);
    svg += "</svg>\n";
    return svg;
}

}  // namespace magcald
