#include "magcald/core/svg_plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <regex>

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
