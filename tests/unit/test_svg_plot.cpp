#include "magcald/core/svg_plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace magcald {
namespace {

// The worked example of six-face.md, as whole turns: offset (100, -50, 30) counts,
// V = -500, H = 200 counts, ideal axes.
Samples worked_example_turns() {
    Samples samples;
    const Eigen::Vector3d offset(100, -50, 30);
    for (Face face : kAllFaces) {
        const int axis = face_axis(face);
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (int deg = 0; deg < 360; deg += 2) {
            Eigen::Vector3d r = offset;
            r[axis] += -500.0 * face_sign(face);
            r[u] += 200 * std::cos(deg * std::numbers::pi / 180);
            r[v] += 200 * std::sin(deg * std::numbers::pi / 180);
            samples.push_back({r, face, std::nullopt});
        }
    }
    return samples;
}

Calibration worked_example_calibration() {
    Calibration cal;
    cal.method = CalibrationMethod::SixFace;
    cal.offset_ut = Eigen::Vector3d(100, -50, 30) * (100.0 / 1090.0);
    cal.quality.mean_field_ut = std::hypot(500.0, 200.0) * 100.0 / 1090.0;
    cal.quality.field_spread_percent = 0.25;
    return cal;
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
    return n;
}

TEST(SvgPlot, IsOneSvgDocumentWithSixPanels) {
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    EXPECT_EQ(svg.rfind("<svg ", 0), 0u);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    EXPECT_EQ(count(svg, "fill=\"#fafafa\""), 6u) << "two rows (raw, corrected) of three projections";
    for (const char* title : {"raw XY", "raw YZ", "raw ZX", "corrected XY", "corrected YZ", "corrected ZX"}) {
        EXPECT_NE(svg.find(title), std::string::npos) << title;
    }
    EXPECT_NE(svg.find("field spread 0.25 %"), std::string::npos);
}

TEST(SvgPlot, FreeRotationRowsGetTheirLegendAndADirectionMapWithTheGapsLeftEmpty) {
    const Calibration cal = worked_example_calibration();
    const double radius = cal.quality.mean_field_ut * 1090.0 / 100.0;  // counts
    Samples samples = worked_example_turns();
    const std::string faces_only = render_calibration_svg(samples, cal);
    // Free rows on the upper half only (z > 0), at known longitudes.
    for (int i = 0; i < 40; ++i) {
        const double z = 0.1 + 0.02 * i, longitude = 9.0 * i * std::numbers::pi / 180;
        const double r = std::sqrt(1 - z * z);
        samples.push_back({Eigen::Vector3d(100, -50, 30) + radius * Eigen::Vector3d(r * std::cos(longitude),
                                                                                     r * std::sin(longitude), z),
                           std::nullopt, std::nullopt});
    }
    const std::string svg = render_calibration_svg(samples, cal);
    EXPECT_EQ(faces_only.find("free rotation"), std::string::npos);
    EXPECT_NE(svg.find(">free rotation</text>"), std::string::npos) << "the legend names the grey dots";
    EXPECT_NE(svg.find("free rotation: directions of the corrected readings"), std::string::npos);
    // The map's dots: one per free row, all in its upper half (z > 0 is above the middle line).
    const std::size_t map = svg.find("fill=\"#f4f4f8\"");
    ASSERT_NE(map, std::string::npos);
    const std::size_t path = svg.find("<path d=\"", map) + 9;
    const std::string dots = svg.substr(path, svg.find('"', path) - path);
    EXPECT_EQ(count(dots, "h0"), 40u);
    // (No std::regex: g++ 12 warns inside it under the sanitizers, a false positive.)
    const std::size_t rect_at = svg.rfind("<rect ", map);
    ASSERT_NE(rect_at, std::string::npos);
    const std::string rect = svg.substr(rect_at, map - rect_at);
    auto attribute = [&](const std::string& name) {
        const std::size_t at = rect.find(" " + name + "=\"");
        EXPECT_NE(at, std::string::npos) << name << " in " << rect;
        return std::stod(rect.substr(at + name.size() + 3));
    };
    const double top = attribute("y"), middle = top + attribute("height") / 2;
    std::size_t dots_seen = 0;
    for (std::size_t at = dots.find('M'); at != std::string::npos; at = dots.find('M', at + 1)) {
        const std::size_t space = dots.find(' ', at);
        ASSERT_NE(space, std::string::npos) << dots.substr(at, 20);
        const double y = std::stod(dots.substr(space + 1));
        ++dots_seen;
        EXPECT_GT(y, top);
        EXPECT_LT(y, middle);
    }
    EXPECT_EQ(dots_seen, 40u);
}

TEST(SvgPlot, MarksSixCircleCentresAndThreeAxesInEveryPanel) {
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    // Centres: 6 per panel x 6 panels, plus the legend's mark.
    EXPECT_EQ(count(svg, "l8 8m0 -8l-8 8"), 6u * 6u + 1u);
    EXPECT_EQ(count(svg, "marker-end=\"url(#arrow"), 3u * 6u);
}

TEST(SvgPlot, ThinsTheReadingsToTheRequestedNumberPerFace) {
    SvgPlotOptions options;
    options.points_per_face = 45;  // 180 readings a face -> every 4th
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration(), options);
    EXPECT_EQ(count(svg, "h0"), 45u * 6u * 6u);
}

TEST(SvgPlot, TheCorrectedCentreOfFacePlusZLiesOnTheZAxis) {
    // With an ideal sensor the +z centre is (0, 0, V) after correction: in the corrected XY
    // panel it sits exactly on the panel's middle (60 + 150, 60 + 330 + 150).
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    EXPECT_NE(svg.find("M206.0 536.0l8 8"), std::string::npos);
}

}  // namespace
}  // namespace magcald
