#include "magcald/core/svg_plot.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <regex>
#include <string>
#include <utility>
#include <vector>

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

// The number in the first ` name="..."` of `svg` at or after `from`.
double attribute_after(const std::string& svg, std::size_t from, const std::string& name) {
    const std::size_t at = svg.find(" " + name + "=\"", from);
    EXPECT_NE(at, std::string::npos) << name;
    return std::stod(svg.substr(at + name.size() + 3));
}

// The top-left corner of the last <rect> that starts before `at`: the panel or map holding it.
std::pair<double, double> rect_corner_before(const std::string& svg, std::size_t at) {
    const std::size_t rect = svg.rfind("<rect ", at);
    return {attribute_after(svg, rect, "x"), attribute_after(svg, rect, "y")};
}

// Whether every element of `svg` is closed, and in order: the empty string, or what is wrong.
std::string unbalanced_elements(const std::string& svg) {
    std::vector<std::string> open;
    for (std::size_t at = svg.find('<'); at != std::string::npos; at = svg.find('<', at + 1)) {
        const std::size_t end = svg.find('>', at);
        if (end == std::string::npos) return "a tag never ends";
        const bool closing = svg[at + 1] == '/';
        const std::size_t name_start = at + (closing ? 2 : 1);
        const std::string name = svg.substr(name_start, svg.find_first_of(" />", name_start) - name_start);
        if (closing) {
            if (open.empty() || open.back() != name) return "</" + name + "> closes " + (open.empty() ? "nothing" : open.back());
            open.pop_back();
        } else if (svg[end - 1] != '/') {
            open.push_back(name);
        }
        at = end;
    }
    return open.empty() ? "" : "<" + open.back() + "> never closed";
}

// `count` free-rotation rows added (ten unless told): the plot then has its direction map.
Samples with_free_rows(Samples samples, int count = 10) {
    for (int i = 0; i < count; ++i)
        samples.push_back({Eigen::Vector3d(100, -50, 30) + 500.0 * Eigen::Vector3d(std::cos(i), std::sin(i), 0.3).normalized(),
                           std::nullopt, std::nullopt});
    return samples;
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
    // Well formed, with and without the direction map, on a white ground (not a viewer's own).
    EXPECT_EQ(unbalanced_elements(svg), "");
    EXPECT_EQ(unbalanced_elements(render_calibration_svg(with_free_rows(worked_example_turns()), worked_example_calibration())),
              "");
    EXPECT_NE(svg.find("</defs>\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>"), std::string::npos);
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
    Samples one_free = worked_example_turns();
    one_free.push_back(samples.back());
    EXPECT_NE(render_calibration_svg(one_free, cal).find(">free rotation</text>"), std::string::npos)
        << "one free row is named too";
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
    const double left = attribute("x"), right = left + attribute("width");
    std::size_t dots_seen = 0;
    for (std::size_t at = dots.find('M'); at != std::string::npos; at = dots.find('M', at + 1)) {
        const std::size_t space = dots.find(' ', at);
        ASSERT_NE(space, std::string::npos) << dots.substr(at, 20);
        const double x = std::stod(dots.substr(at + 1)), y = std::stod(dots.substr(space + 1));
        ++dots_seen;
        EXPECT_GE(x, left) << "longitude -180 degrees is the map's left edge";
        EXPECT_LE(x, right);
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
    // The free rows are thinned as one more face: 90 of them to 45 in each panel; the direction
    // map below shows all 90 (its gaps are what it is for).
    const std::string free_svg =
        render_calibration_svg(with_free_rows(worked_example_turns(), 90), worked_example_calibration(), options);
    EXPECT_EQ(count(free_svg, "h0"), 45u * 6u * 6u + 45u * 6u + 90u);
    // Fewer readings than asked for are all drawn: 180 a face against 200 (the default).
    EXPECT_EQ(count(render_calibration_svg(worked_example_turns(), worked_example_calibration()), "h0"), 180u * 6u * 6u);
}

TEST(SvgPlot, TheCorrectedCentreOfFacePlusZLiesOnTheZAxis) {
    // With an ideal sensor the +z centre is (0, 0, V) after correction: in the corrected XY
    // panel it sits exactly on the panel's middle (60 + 150, 60 + 330 + 150).
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    EXPECT_NE(svg.find("M206.0 536.0l8 8"), std::string::npos);
}

// The dots of the six panels: how many, and how many lie outside their panel.
struct PanelDots {
    std::size_t panels = 0, dots = 0, outside = 0;
};

PanelDots panel_dots(const std::string& svg) {
    const std::string panel_mark = "fill=\"#fafafa\"";
    PanelDots result;
    for (std::size_t at = svg.find(panel_mark); at != std::string::npos; ++result.panels) {
        const auto [x0, y0] = rect_corner_before(svg, at);
        const std::size_t next = svg.find(panel_mark, at + 1);
        const std::string section = svg.substr(at, next == std::string::npos ? std::string::npos : next - at);
        for (std::size_t m = section.find('M'); m != std::string::npos; m = section.find('M', m + 1)) {
            const std::size_t space = section.find(' ', m);
            const std::size_t h = section.find("h0", m);
            if (space == std::string::npos || h == std::string::npos || h > section.find('M', m + 1)) continue;
            const double x = std::stod(section.substr(m + 1)), y = std::stod(section.substr(space + 1));
            ++result.dots;
            if (x < x0 || x > x0 + 300.0 || y < y0 || y > y0 + 300.0) ++result.outside;
        }
        at = next;
    }
    return result;
}

// Every reading of every panel is drawn inside its panel: the frame is the readings' own
// range (and the axis arrows'), mapped about its middle.
TEST(SvgPlot, EveryReadingIsDrawnInsideItsPanel) {
    const PanelDots dots = panel_dots(render_calibration_svg(worked_example_turns(), worked_example_calibration()));
    EXPECT_EQ(dots.panels, 6u);
    EXPECT_GT(dots.dots, 6u * 100u);
    EXPECT_EQ(dots.outside, 0u);
}

// Readings that reach past the axis arrows (a field stated smaller than they show) set the
// frame themselves, on every side.
TEST(SvgPlot, ReadingsLongerThanTheArrowsStayInsideTheirPanels) {
    Calibration cal = worked_example_calibration();
    cal.quality.mean_field_ut *= 0.5;
    const PanelDots dots = panel_dots(render_calibration_svg(worked_example_turns(), cal));
    EXPECT_GT(dots.dots, 6u * 100u);
    EXPECT_EQ(dots.outside, 0u);
}

// A field under 1 uT is drawn at its own scale like any other (only 0, "not measured", falls
// back to 50 uT): the worked example shrunk 60-fold, gain and all, gives the same picture.
TEST(SvgPlot, AFieldUnderOneMicroteslaIsDrawnAtItsOwnScale) {
    Samples shrunk = worked_example_turns();
    for (Sample& s : shrunk) s.raw /= 60.0;
    Calibration cal = worked_example_calibration();
    cal.offset_ut /= 60.0;
    cal.quality.mean_field_ut /= 60.0;
    ASSERT_LT(cal.quality.mean_field_ut, 1.0);
    const auto dot_paths = [](const std::string& svg) {
        std::vector<std::string> paths;
        for (std::size_t at = svg.find("<path d=\"M"); at != std::string::npos; at = svg.find("<path d=\"M", at + 1))
            if (svg.find("stroke-linecap", at) < svg.find('>', at)) paths.push_back(svg.substr(at, svg.find('"', at + 9) - at));
        return paths;
    };
    const std::string small = render_calibration_svg(shrunk, cal);
    const std::string usual = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    EXPECT_EQ(dot_paths(small).size(), 6u * 6u) << "six faces in six panels";
    EXPECT_EQ(dot_paths(small), dot_paths(usual));
    EXPECT_EQ(panel_dots(small).outside, 0u);
}

// Each of the six panels' three axis arrows ends inside the panel it is drawn in.
void expect_every_arrow_inside_its_panel(const std::string& svg) {
    std::size_t arrows = 0;
    for (std::size_t at = svg.find("marker-end=\"url(#arrow"); at != std::string::npos;
         at = svg.find("marker-end=\"url(#arrow", at + 1), ++arrows) {
        const std::size_t line = svg.rfind("<line ", at);
        const auto [x0, y0] = rect_corner_before(svg, line);
        const double x2 = attribute_after(svg, line, "x2"), y2 = attribute_after(svg, line, "y2");
        EXPECT_TRUE(x2 >= x0 && x2 <= x0 + 300.0 && y2 >= y0 && y2 <= y0 + 300.0)
            << "arrow " << arrows << " ends at " << x2 << ", " << y2;
    }
    EXPECT_EQ(arrows, 3u * 6u);
}

// The axis arrows are the field's length: where that reaches past the readings (a field
// stated larger than they show) the frame still holds every arrow's tip, also where they point
// down an axis (a sensor mounted turned half round about z: its raw x and y arrows point to -x
// and -y).
TEST(SvgPlot, ArrowsLongerThanTheReadingsStayInsideTheirPanels) {
    for (const Eigen::Matrix3d& matrix :
         {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), Eigen::Matrix3d(Eigen::Vector3d(-1, -1, 1).asDiagonal())}) {
        Calibration cal = worked_example_calibration();
        cal.matrix = matrix;
        cal.quality.mean_field_ut *= 2.0;
        SCOPED_TRACE(::testing::Message() << "matrix diagonal " << matrix.diagonal().transpose());
        expect_every_arrow_inside_its_panel(render_calibration_svg(worked_example_turns(), cal));
    }
}

// The frame is what the raw row draws, no more: with arrows longer than the readings (drawn from
// the offset, never back from it) the contents of each raw panel, its dots and its arrows' ends,
// span the frame's width less its 10 % margins, 300 / 1.1 px, along the panel's wider direction.
TEST(SvgPlot, EachRawPanelsContentsSpanItsFrame) {
    Calibration cal = worked_example_calibration();
    cal.quality.mean_field_ut *= 2.0;
    const std::string svg = render_calibration_svg(worked_example_turns(), cal);
    const std::string panel_mark = "fill=\"#fafafa\"";
    const std::regex dot(R"(M(-?[0-9.]+) (-?[0-9.]+)h0)");
    std::size_t at = svg.find(panel_mark);
    for (int panel = 0; panel < 3; ++panel) {  // the raw row comes first
        ASSERT_NE(at, std::string::npos);
        const std::size_t next = svg.find(panel_mark, at + 1);
        const std::string section = svg.substr(at, next - at);
        std::vector<double> xs, ys;
        for (std::sregex_iterator m(section.begin(), section.end(), dot), end; m != end; ++m) {
            xs.push_back(std::stod((*m)[1].str()));
            ys.push_back(std::stod((*m)[2].str()));
        }
        for (std::size_t line = section.find("<line "); line != std::string::npos; line = section.find("<line ", line + 1)) {
            for (const char* end : {"1", "2"}) {
                xs.push_back(attribute_after(section, line, std::string("x") + end));
                ys.push_back(attribute_after(section, line, std::string("y") + end));
            }
        }
        ASSERT_GT(xs.size(), 100u) << "panel " << panel;
        const auto span = [](const std::vector<double>& v) {
            return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
        };
        EXPECT_NEAR(std::max(span(xs), span(ys)), 300.0 / 1.1, 0.3) << "panel " << panel;
        at = next;
    }
}

// The centres are found at the calibration's own gain: the same field read by a chip of
// another gain (counts scaled) plots the same centres.
TEST(SvgPlot, TheCentresAreFoundAtTheCalibrationsGain) {
    const auto centre_marks = [](const std::string& svg) {
        std::vector<std::string> marks;
        for (std::size_t at = svg.find("l8 8m0"); at != std::string::npos; at = svg.find("l8 8m0", at + 1))
            marks.push_back(svg.substr(svg.rfind('M', at), at - svg.rfind('M', at)));
        return marks;
    };
    Samples samples = worked_example_turns();
    for (Sample& s : samples) s.raw *= 3000.0 / 1090.0;
    Calibration cal = worked_example_calibration();
    cal.gain_lsb_per_gauss = 3000.0;
    const std::vector<std::string> at_3000 = centre_marks(render_calibration_svg(samples, cal));
    EXPECT_EQ(at_3000.size(), 6u * 6u + 1u);
    EXPECT_EQ(at_3000, centre_marks(render_calibration_svg(worked_example_turns(), worked_example_calibration())));
}

// Each panel's title is centred over it; the legend's axis lines are 12 px long.
TEST(SvgPlot, TitlesAreCentredOverTheirPanelsAndTheLegendsLinesHaveLength) {
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    EXPECT_NE(svg.find("<text x=\"210\" y=\"54\" font-size=\"13\" text-anchor=\"middle\">raw XY (uT)</text>"),
              std::string::npos);
    // Side by side: each panel 300 px wide and 20 px from the next.
    EXPECT_NE(svg.find("<text x=\"530\" y=\"54\" font-size=\"13\" text-anchor=\"middle\">raw YZ (uT)</text>"),
              std::string::npos);
    EXPECT_NE(svg.find("<text x=\"850\" y=\"54\" font-size=\"13\" text-anchor=\"middle\">raw ZX (uT)</text>"),
              std::string::npos);
    for (const char* axis : {">X axis</text>", ">Y axis</text>", ">Z axis</text>"}) {
        const std::size_t label = svg.find(axis);
        ASSERT_NE(label, std::string::npos) << axis;
        const std::size_t line = svg.rfind("<line ", label);
        ASSERT_NE(line, std::string::npos);
        EXPECT_EQ(attribute_after(svg, line, "x2") - attribute_after(svg, line, "x1"), 12.0) << axis;
        EXPECT_EQ(attribute_after(svg, line, "y1"), attribute_after(svg, line, "y2")) << axis << ": level";
        EXPECT_EQ(attribute_after(svg, line, "y1"), attribute_after(svg, svg.rfind("<text ", label), "y") - 4.0)
            << axis << ": 4 px over its text's baseline";
    }
    // The note under them starts where the lines do.
    const std::size_t z_line = svg.rfind("<line ", svg.find(">Z axis</text>"));
    const std::size_t note = svg.rfind("<text ", svg.find(">dashed: |field|"));
    ASSERT_NE(note, std::string::npos);
    EXPECT_EQ(attribute_after(svg, note, "x"), attribute_after(svg, z_line, "x1"));
}

// The corrected row's dashed circle is the field's strength at the panel's scale: the panel's
// half-width (150 px) is the field plus 15 %, so the circle's radius is 150 / 1.15 px, about
// the panel's middle.
TEST(SvgPlot, TheReferenceCircleIsTheFieldAtThePanelsScale) {
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    std::size_t circles = 0;
    for (std::size_t at = svg.find("stroke-dasharray"); at != std::string::npos; at = svg.find("stroke-dasharray", at + 1)) {
        const std::size_t circle = svg.rfind("<circle ", at);
        const auto [x0, y0] = rect_corner_before(svg, circle);
        EXPECT_NEAR(attribute_after(svg, circle, "r"), 150.0 / 1.15, 0.05);
        EXPECT_NEAR(attribute_after(svg, circle, "cx"), x0 + 150.0, 0.05);
        EXPECT_NEAR(attribute_after(svg, circle, "cy"), y0 + 150.0, 0.05);
        ++circles;
    }
    EXPECT_EQ(circles, 3u);
}

// A calibration that states no field strength (a file without MeanFieldUT reads as 0) is drawn
// at 50 uT, Earth's field about: a circle and arrows of no length would show nothing.
TEST(SvgPlot, ACalibrationWithoutAFieldStrengthIsDrawnAtFiftyMicrotesla) {
    Calibration cal = worked_example_calibration();
    cal.quality.mean_field_ut = 0.0;
    const std::string svg = render_calibration_svg(worked_example_turns(), cal);
    EXPECT_NE(svg.find(">dashed: |field| 50.0 uT<"), std::string::npos);
    std::size_t circles = 0;
    for (std::size_t at = svg.find("stroke-dasharray"); at != std::string::npos; at = svg.find("stroke-dasharray", at + 1)) {
        EXPECT_GT(attribute_after(svg, svg.rfind("<circle ", at), "r"), 50.0);
        ++circles;
    }
    EXPECT_EQ(circles, 3u);
}

// The length of every axis arrow, px, in the order drawn (three a panel, the raw row first).
std::vector<double> arrow_lengths(const std::string& svg) {
    std::vector<double> lengths;
    for (std::size_t at = svg.find("marker-end=\"url(#arrow"); at != std::string::npos;
         at = svg.find("marker-end=\"url(#arrow", at + 1)) {
        const std::size_t line = svg.rfind("<line ", at);
        lengths.push_back(std::hypot(attribute_after(svg, line, "x2") - attribute_after(svg, line, "x1"),
                                     attribute_after(svg, line, "y2") - attribute_after(svg, line, "y1")));
    }
    return lengths;
}

// In each corrected panel the two body axes in its plane are arrows the field's length (the
// dashed circle's radius, 150 / 1.15 px) and the third, seen end on, has none.
TEST(SvgPlot, EachCorrectedPanelShowsItsTwoAxesAtTheFieldsLength) {
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    const std::vector<double> lengths = arrow_lengths(svg);
    ASSERT_EQ(lengths.size(), 18u) << "three arrows in each of six panels, raw first";
    for (std::size_t panel = 3; panel < 6; ++panel) {
        int full = 0, none = 0;
        for (std::size_t k = 0; k < 3; ++k) {
            const double length = lengths[3 * panel + k];
            if (std::abs(length - 150.0 / 1.15) < 0.2) ++full;
            if (length < 0.2) ++none;
        }
        EXPECT_EQ(full, 2) << "panel " << panel;
        EXPECT_EQ(none, 1) << "panel " << panel;
    }
}

// As on any plot, a panel's first axis runs to the right and its second up (SVG's y runs down):
// each corrected panel's two full-length arrows, the body axes in its plane, point right or up.
TEST(SvgPlot, EachCorrectedPanelsAxesPointRightAndUp) {
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    std::vector<std::pair<double, double>> steps;
    for (std::size_t at = svg.find("marker-end=\"url(#arrow"); at != std::string::npos;
         at = svg.find("marker-end=\"url(#arrow", at + 1)) {
        const std::size_t line = svg.rfind("<line ", at);
        steps.emplace_back(attribute_after(svg, line, "x2") - attribute_after(svg, line, "x1"),
                           attribute_after(svg, line, "y2") - attribute_after(svg, line, "y1"));
    }
    ASSERT_EQ(steps.size(), 18u);
    for (std::size_t panel = 3; panel < 6; ++panel) {
        int right = 0, up = 0;
        for (std::size_t k = 0; k < 3; ++k) {
            const auto [dx, dy] = steps[3 * panel + k];
            if (dx > 100.0 && std::abs(dy) < 0.2) ++right;
            if (dy < -100.0 && std::abs(dx) < 0.2) ++up;
        }
        EXPECT_EQ(right, 1) << "panel " << panel;
        EXPECT_EQ(up, 1) << "panel " << panel;
    }
}

// The legend's symbols share one column: the centre mark's cross is centred on the face
// colours' dots, 8 px wide.
TEST(SvgPlot, TheLegendsCentreMarkIsCentredOnItsColumn) {
    const std::string svg = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    const std::size_t label = svg.find(">circle centre</text>");
    ASSERT_NE(label, std::string::npos);
    const std::size_t mark = svg.rfind("<path d=\"M", label);
    const double left = std::stod(svg.substr(mark + 10));
    const double dot_x = attribute_after(svg, svg.rfind("<circle cx=", svg.find(">face +x up</text>")), "cx");
    EXPECT_EQ(left + 4.0, dot_x);
    // The column is 15 px right of the third panel of a row.
    const std::size_t third_panel = svg.rfind("<rect ", svg.find(">raw ZX (uT)</text>"));
    ASSERT_NE(third_panel, std::string::npos);
    EXPECT_EQ(dot_x, attribute_after(svg, third_panel, "x") + attribute_after(svg, third_panel, "width") + 15.0);
    EXPECT_EQ(svg.substr(svg.find('l', mark), 12), "l8 8m0 -8l-8");
}

// Every dot of the legend (the six faces' and the free rotation's) sits 4 px over its label's
// baseline, 10 px left of it.
TEST(SvgPlot, EachLegendDotSitsBesideItsLabel) {
    const std::string svg = render_calibration_svg(with_free_rows(worked_example_turns()), worked_example_calibration());
    std::vector<std::string> labels{">free rotation</text>"};
    for (Face face : kAllFaces) labels.push_back(fmt::format(">face {} up</text>", face_name(face)));
    for (const std::string& label : labels) {
        const std::size_t at = svg.find(label);
        ASSERT_NE(at, std::string::npos) << label;
        const std::size_t text = svg.rfind("<text ", at), dot = svg.rfind("<circle ", at);
        ASSERT_NE(dot, std::string::npos);
        EXPECT_EQ(attribute_after(svg, dot, "cy"), attribute_after(svg, text, "y") - 4.0) << label;
        EXPECT_EQ(attribute_after(svg, dot, "cx"), attribute_after(svg, text, "x") - 10.0) << label;
    }
}

// The direction map sits right under the two rows of panels (each row 300 px and its 30 px of
// gap and title), and the picture ends 30 px under the map.
TEST(SvgPlot, TheDirectionMapSitsUnderThePanels) {
    const std::string svg = render_calibration_svg(with_free_rows(worked_example_turns()), worked_example_calibration());
    const std::size_t map = svg.find("fill=\"#f4f4f8\"");
    ASSERT_NE(map, std::string::npos);
    EXPECT_EQ(rect_corner_before(svg, map).second, 60.0 + 2 * (300 + 20 + 10) + 10);
    EXPECT_EQ(attribute_after(svg, svg.rfind("<rect", map), "width"), 3 * 300 + 2 * 20)
        << "as wide as the three panels and their two gaps";
    const std::size_t title = svg.rfind("<text ", svg.find("free rotation: directions of the corrected readings"));
    EXPECT_EQ(attribute_after(svg, title, "x"), rect_corner_before(svg, map).first + (3 * 300 + 2 * 20) / 2.0)
        << "its title centred over it";
    EXPECT_EQ(attribute_after(svg, title, "y"), rect_corner_before(svg, map).second - 6.0) << "6 px above it";
    EXPECT_NE(svg.find(fmt::format("height=\"{}\"", 60 + 2 * (300 + 20 + 10) + 10 + 160 + 30)), std::string::npos);
    // Without free rows there is no map: the picture ends 50 px under the second row's panels.
    const std::string faces_only = render_calibration_svg(worked_example_turns(), worked_example_calibration());
    const std::size_t last_panel = faces_only.rfind("fill=\"#fafafa\"");
    ASSERT_NE(last_panel, std::string::npos);
    const std::size_t rect = faces_only.rfind("<rect ", last_panel);
    EXPECT_EQ(attribute_after(faces_only, 0, "height"),
              attribute_after(faces_only, rect, "y") + attribute_after(faces_only, rect, "height") + 50.0);
}

// The picture is as wide as its left margin, the three panels with their two gaps, and the
// legend's 140 px to the right of them, in its width and its view box alike.
TEST(SvgPlot, ThePictureHoldsThePanelsAndTheLegendBesideThem) {
    const std::string svg = render_calibration_svg(with_free_rows(worked_example_turns()), worked_example_calibration());
    const double width = 60 + 3 * 300 + 2 * 20 + 140;
    EXPECT_EQ(attribute_after(svg, 0, "width"), width);
    EXPECT_NE(svg.find(fmt::format("viewBox=\"0 0 {} ", width)), std::string::npos);
}

// The direction map's height lines are at z = 0.5, 0 and -0.5: a quarter of its height apart
// from the top, each band a quarter of the sphere; each runs across the whole map, edge to edge.
TEST(SvgPlot, TheDirectionMapsHeightLinesQuarterIt) {
    const std::string svg = render_calibration_svg(with_free_rows(worked_example_turns()), worked_example_calibration());
    const std::size_t map = svg.find("fill=\"#f4f4f8\"");
    ASSERT_NE(map, std::string::npos);
    const auto [left, top] = rect_corner_before(svg, map);
    const double width = attribute_after(svg, svg.rfind("<rect ", map), "width");
    std::size_t at = map;
    for (double expected : {top + 120.0, top + 80.0, top + 40.0}) {  // z = -0.5, 0, 0.5
        at = svg.find("<line x1=", at + 1);
        ASSERT_NE(at, std::string::npos);
        EXPECT_EQ(attribute_after(svg, at, "y1"), expected);
        EXPECT_EQ(attribute_after(svg, at, "y2"), expected);
        EXPECT_EQ(attribute_after(svg, at, "x1"), left);
        EXPECT_EQ(attribute_after(svg, at, "x2"), left + width);
    }
}


// The frame is never smaller than 1e-6 uT from its middle to an edge, so a picture of next to
// nothing (a chip reading 0, a field stated as 1e-7 uT) is drawn at that scale, not blown up to
// fill the panel: the arrows, 1e-7 uT long, are a tenth of the panel's half, 15 px, in both rows.
TEST(SvgPlot, APictureOfNextToNothingIsDrawnInAFrameOfAMillionthOfAMicrotesla) {
    Calibration cal;
    cal.quality.mean_field_ut = 1e-7;
    Samples zero(1);
    zero[0].raw = Eigen::Vector3d::Zero();
    zero[0].face = Face::PlusZ;
    const std::string svg = render_calibration_svg(zero, cal);
    const std::vector<double> lengths = arrow_lengths(svg);
    ASSERT_EQ(lengths.size(), 3u * 6u);
    for (std::size_t panel = 0; panel < 6; ++panel)
        EXPECT_NEAR(*std::max_element(lengths.begin() + 3 * panel, lengths.begin() + 3 * panel + 3), 15.0, 0.1)
            << "panel " << panel;
}

}  // namespace
}  // namespace magcald
