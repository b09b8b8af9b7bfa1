#include "magcald/core/sample_csv.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/ini.hpp"
#include "magcald/core/text.hpp"

#include <fmt/format.h>

#include <cmath>
#include <algorithm>
#include <map>
#include <optional>
#include <vector>

namespace magcald {
namespace {

// Where each known column sits in a row (index into the split fields).
struct ColumnLayout {
    std::size_t field_count = 0;
    std::array<std::size_t, 3> axis{};  // x, y, z
    std::optional<std::size_t> face;
    std::optional<std::size_t> turn;
    std::optional<std::size_t> pose;
    std::optional<std::array<std::size_t, 3>> accel;  // ax, ay, az: all three or none
    std::optional<std::array<std::size_t, 3>> gyro;   // gx, gy, gz: all three or none
    std::optional<std::size_t> time;                  // t
    std::vector<std::string> names;     // as written, for messages
};

constexpr std::array<std::string_view, 3> kAxisColumns{"x", "y", "z"};
constexpr std::array<std::string_view, 3> kAccelColumns{"ax", "ay", "az"};
constexpr std::array<std::string_view, 3> kGyroColumns{"gx", "gy", "gz"};
// Raw counts are 16-bit on every chip; a larger value is not a reading (and would overflow
// to inf in the corrections downstream).
constexpr double kMinCount = -32768, kMaxCount = 32767;
constexpr int kMaxPoseNumber = 10000;
constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

class RowContext {
public:
    RowContext(std::string_view source, int line) : source_(source), line_(line) {}

    [[noreturn]] void fail(const std::string& what) const {
        throw ParseError(fmt::format("{}:{}: {}", source_, line_, what));
    }

private:
    std::string_view source_;
    int line_;
};

// ax, ay, az (or gx, gy, gz): one reading in three parts, so a header with some of them is a
// file cut or mistyped, never a reading to guess the rest of.
std::optional<std::array<std::size_t, 3>> parse_vector_columns(const std::map<std::string, std::size_t>& seen,
                                                               const std::array<std::string_view, 3>& columns,
                                                               std::string_view what, std::string_view header_line,
                                                               const RowContext& where) {
    std::array<std::size_t, 3> index{};
    std::vector<std::string> present, missing;
    for (std::size_t a = 0; a < 3; ++a) {
        auto it = seen.find(std::string(columns[a]));
        if (it == seen.end()) {
            missing.emplace_back(columns[a]);
        } else {
            present.emplace_back(columns[a]);
            index[a] = it->second;
        }
    }
    if (present.empty()) return std::nullopt;
    if (!missing.empty()) {
        where.fail(fmt::format("the header '{}' has {} but no {} column{} (the {}'s {} come together, or not at all)",
                               message_excerpt(trim(header_line)), fmt::join(present, ", "),
                               fmt::join(missing, ", "), missing.size() > 1 ? "s" : "", what,
                               fmt::join(columns, ", ")));
    }
    return index;
}

ColumnLayout parse_header(std::string_view header_line, const RowContext& where) {
    ColumnLayout layout;
    std::map<std::string, std::size_t> seen;
    const std::vector<std::string_view> fields = split_fields(header_line, ',');
    for (std::size_t i = 0; i < fields.size(); ++i) {
        const std::string name = to_lower(trim(fields[i]));
        layout.names.emplace_back(trim(fields[i]));
        if (name.empty()) continue;  // an unnamed column (e.g. a trailing comma) is ignored
        if (auto [it, inserted] = seen.emplace(name, i); !inserted) {
            where.fail(fmt::format("duplicate column '{}' in the header (columns {} and {})",
                                   layout.names[i], it->second + 1, i + 1));
        }
    }
    layout.field_count = fields.size();
    std::vector<std::string> missing;
    for (std::size_t a = 0; a < 3; ++a) {
        auto it = seen.find(std::string(kAxisColumns[a]));
        if (it == seen.end()) missing.emplace_back(kAxisColumns[a]);
        else layout.axis[a] = it->second;
    }
    if (!missing.empty()) {
        where.fail(fmt::format("the header '{}' has no {} column{} (x, y and z are required)",
                               message_excerpt(trim(header_line)), fmt::join(missing, ", "),
                               missing.size() > 1 ? "s" : ""));
    }
    if (auto it = seen.find("face"); it != seen.end()) layout.face = it->second;
    if (auto it = seen.find("turn"); it != seen.end()) layout.turn = it->second;
    if (auto it = seen.find("pose"); it != seen.end()) layout.pose = it->second;
    if (auto it = seen.find("t"); it != seen.end()) layout.time = it->second;
    layout.accel = parse_vector_columns(seen, kAccelColumns, "accelerometer", header_line, where);
    layout.gyro = parse_vector_columns(seen, kGyroColumns, "gyroscope", header_line, where);
    return layout;
}

double parse_number_field(std::string_view field, std::string_view column, const RowContext& where) {
    const std::string_view text = trim(field);
    if (text.empty()) where.fail(fmt::format("column {}: empty value, a number is required", column));
    const std::optional<double> value = parse_finite_double(text);
    if (!value) {
        where.fail(fmt::format("column {}: '{}' is not a finite number", column, message_excerpt(text)));
    }
    return *value;
}

double parse_count_field(std::string_view field, std::string_view column, const RowContext& where) {
    const double value = parse_number_field(field, column, where);
    if (value < kMinCount || value > kMaxCount)
        where.fail(fmt::format("column {}: {} is not a raw count (counts are {}..{})", column, value, kMinCount,
                               kMaxCount));
    return value;
}

std::optional<Face> parse_face_field(std::string_view field, const RowContext& where) {
    const std::string text = to_lower(trim(field));
    if (text.empty()) return std::nullopt;
    const std::optional<Face> face = parse_face(text);
    if (!face) {
        where.fail(fmt::format("column face: unknown face '{}' (expected +x -x +y -y +z -z)",
                               message_excerpt(trim(field))));
    }
    return face;
}

// A row's accelerometer (gyroscope) reading: three numbers, or three empty cells for a row taken
// without one.
std::optional<Eigen::Vector3d> parse_vector_fields(const std::vector<std::string_view>& fields,
                                                   const std::array<std::size_t, 3>& index,
                                                   const std::array<std::string_view, 3>& columns,
                                                   const RowContext& where) {
    std::optional<std::size_t> given, empty;  // the first of each
    for (std::size_t a = 0; a < 3; ++a) {
        std::optional<std::size_t>& first = trim(fields[index[a]]).empty() ? empty : given;
        if (!first) first = a;
    }
    if (!given) return std::nullopt;
    if (empty) {
        where.fail(fmt::format("column {}: empty value while {} is given (a row's {} are all three numbers "
                               "or all three empty)",
                               columns[*empty], columns[*given], fmt::join(columns, ", ")));
    }
    Eigen::Vector3d value;
    for (std::size_t a = 0; a < 3; ++a)
        value[static_cast<Eigen::Index>(a)] = parse_number_field(fields[index[a]], columns[a], where);
    return value;
}

// A row's time (seconds): finite, not negative, and never before the previous row's, so a replay
// through the attitude filter has a sample period to integrate over.
std::optional<double> parse_time_field(std::string_view field, std::optional<double>& previous,
                                       const RowContext& where) {
    const std::string_view text = trim(field);
    if (text.empty()) return std::nullopt;
    const double t = parse_number_field(text, "t", where);
    if (t < 0) where.fail(fmt::format("column t: {} is negative (seconds since the recording began)", t));
    if (previous && t < *previous)
        where.fail(fmt::format("column t: {} is before the previous row's {} (rows are in time order)", t, *previous));
    previous = t;
    return t;
}

// A still pose's number (1, 2, ...), or empty: only on a row with no face and an accelerometer reading.
std::optional<int> parse_pose_field(std::string_view field, const Sample& sample, const RowContext& where) {
    const std::string_view text = trim(field);
    if (text.empty()) return std::nullopt;
    const double value = parse_number_field(text, "pose", where);
    if (value != std::floor(value) || value < 1 || value > kMaxPoseNumber)
        where.fail(fmt::format("column pose: '{}' is not a pose number (a whole number 1..{})", message_excerpt(text),
                               kMaxPoseNumber));
    if (sample.face)
        where.fail("column pose: a pose is given on a face row (a still pose is the gravity method's, taken with no "
                   "face named)");
    if (!sample.accel_g)
        where.fail("column pose: a pose is given without an accelerometer reading (ax, ay, az: the pose's vertical)");
    return static_cast<int>(value);
}

// Returns nullopt for a saturated row; throws on anything malformed (saturated rows included,
// so a broken file is reported even where its values would have been skipped).
std::optional<Sample> parse_row(std::string_view line, const ColumnLayout& layout, std::optional<double>& last_time,
                                const RowContext& where) {
    const std::vector<std::string_view> fields = split_fields(line, ',');
    if (fields.size() != layout.field_count) {
        where.fail(fmt::format("row has {} field{}, the header names {} ({}){}", fields.size(),
                               fields.size() == 1 ? "" : "s", layout.field_count,
                               message_excerpt(fmt::format("{}", fmt::join(layout.names, ","))),
                               fields.size() < layout.field_count ? ": truncated row" : ""));
    }
    Sample sample;
    for (std::size_t a = 0; a < 3; ++a) {
        sample.raw[static_cast<Eigen::Index>(a)] = parse_count_field(fields[layout.axis[a]], kAxisColumns[a], where);
    }
    if (layout.face) sample.face = parse_face_field(fields[*layout.face], where);
    if (layout.turn && !trim(fields[*layout.turn]).empty()) {
        sample.turn_deg = parse_number_field(fields[*layout.turn], "turn", where);
        if (!sample.face) where.fail("column turn: a turn is given but no face (a turn is measured on a face)");
    }
    if (layout.accel) sample.accel_g = parse_vector_fields(fields, *layout.accel, kAccelColumns, where);
    if (layout.gyro) sample.gyro_dps = parse_vector_fields(fields, *layout.gyro, kGyroColumns, where);
    if (sample.gyro_dps && !sample.accel_g)
        where.fail("columns gx, gy, gz: a gyroscope reading without the accelerometer's (ax, ay, az: the two share "
                   "one chip and one instant)");
    if (layout.time) sample.time_s = parse_time_field(fields[*layout.time], last_time, where);
    if (layout.pose) sample.pose = parse_pose_field(fields[*layout.pose], sample, where);
    const bool saturated = std::any_of(sample.raw.begin(), sample.raw.end(),
                                       [](double v) { return v == kSaturatedCount; });
    if (saturated) return std::nullopt;
    return sample;
}

bool is_blank_or_comment(std::string_view line) {
    const std::string_view text = trim(line);
    return text.empty() || text.front() == '#';
}

}  // namespace

SampleCsv parse_sample_csv(std::string_view text, std::string_view source_name) {
    // A spreadsheet's UTF-8 byte order mark is not part of the first column's name.
    if (text.starts_with(kUtf8Bom)) text.remove_prefix(kUtf8Bom.size());
    if (text.find('\r') != std::string_view::npos && text.find('\n') == std::string_view::npos)
        throw ParseError(fmt::format("{}: lines end in CR only (old Mac style); save it with LF or CRLF line ends",
                                     source_name));
    SampleCsv result;
    std::optional<ColumnLayout> layout;
    std::optional<double> last_time;
    int line_number = 0;
    for (std::string_view line : split_lines(text)) {
        ++line_number;
        if (is_blank_or_comment(line)) continue;
        const RowContext where(source_name, line_number);
        if (!layout) {
            layout = parse_header(line, where);
            result.has_accel_columns = layout->accel.has_value();
            result.has_gyro_columns = layout->gyro.has_value();
            continue;
        }
        if (std::optional<Sample> sample = parse_row(line, *layout, last_time, where)) {
            result.samples.push_back(std::move(*sample));
        } else {
            ++result.saturated_rows_skipped;
        }
    }
    if (!layout) {
        throw ParseError(fmt::format("{}: no header row (the file is empty or only comments); "
                                     "expected a header such as x,y,z,face,turn", source_name));
    }
    return result;
}

std::string format_sample_csv(const Samples& samples) {
    // Without an accelerometer the file is what it always was: older readers and tests see no change.
    const bool with_accel =
        std::any_of(samples.begin(), samples.end(), [](const Sample& s) { return s.accel_g.has_value(); });
    const bool with_pose =
        std::any_of(samples.begin(), samples.end(), [](const Sample& s) { return s.pose.has_value(); });
    // A recording (read --record): time and the gyroscope lead and follow, so a calibration's file
    // without them is unchanged.
    const bool with_time =
        std::any_of(samples.begin(), samples.end(), [](const Sample& s) { return s.time_s.has_value(); });
    const bool with_gyro =
        std::any_of(samples.begin(), samples.end(), [](const Sample& s) { return s.gyro_dps.has_value(); });
    std::string out = with_time ? "t," : "";
    out += with_accel ? "x,y,z,face,turn,ax,ay,az" : "x,y,z,face,turn";
    if (with_pose) out += ",pose";
    out += with_gyro ? ",gx,gy,gz\n" : "\n";
    for (const Sample& s : samples) {
        if (with_time) out += s.time_s ? fmt::format("{},", *s.time_s) : std::string(",");
        out += fmt::format("{},{},{},{},{}", s.raw.x(), s.raw.y(), s.raw.z(),
                           s.face ? face_name(*s.face) : std::string_view{},
                           s.turn_deg ? fmt::format("{}", *s.turn_deg) : std::string{});
        // {} is the shortest text that reads back to the same double: a refit sees the same means.
        if (with_accel)
            out += s.accel_g ? fmt::format(",{},{},{}", s.accel_g->x(), s.accel_g->y(), s.accel_g->z()) : ",,,";
        if (with_pose) out += s.pose ? fmt::format(",{}", *s.pose) : std::string(",");
        if (with_gyro)
            out += s.gyro_dps ? fmt::format(",{},{},{}", s.gyro_dps->x(), s.gyro_dps->y(), s.gyro_dps->z()) : ",,,";
        out += "\n";
    }
    return out;
}

}  // namespace magcald
