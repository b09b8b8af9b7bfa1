// The sample CSV format of `magcald fit` / `apply` / `calibrate --record` (pure text in, values out).
//   '#' comment lines; one header row naming the columns; then rows.
//   x,y,z  raw counts (integers or decimals)          -- required
//   face   +x -x +y -y +z -z (the axis pointing up)   -- optional
//   turn   degrees from the face's first position; empty/absent = a whole turn -- optional
//   ax,ay,az  the accelerometer's reading with it, raw g (decimals); all three columns or none,
//          and in a row all three cells or none (empty: no reading for that row) -- optional
//   pose   the still pose (1, 2, ...) of the gravity method: a row with no face and an
//          accelerometer reading, taken while the body was held still; empty: not a pose -- optional
//   t      seconds since the recording began, never decreasing (read --record) -- optional
//   gx,gy,gz  the gyroscope's reading with the accelerometer's, raw deg/s; like ax,ay,az all three
//          or none, and only on a row that has an accelerometer reading -- optional
//   other columns are ignored. Rows with -4096 on any axis are skipped and counted.
// Column names are case-insensitive and trimmed; values are trimmed; blank lines are skipped;
// CRLF line ends and a leading UTF-8 byte order mark are fine (CR-only line ends are refused).
// Every row must have exactly as many fields as the header; x, y, z must be counts
// (-32768..32767).
#pragma once

#include "magcald/core/samples.hpp"

#include <string>
#include <string_view>

namespace magcald {

struct SampleCsv {
    Samples samples;
    int saturated_rows_skipped = 0;
    bool has_accel_columns = false;  // the header names ax, ay, az (whether or not a row fills them)
    bool has_gyro_columns = false;   // the header names gx, gy, gz
};

// Throws ParseError "SOURCE:LINE: what" naming the column and value on bad input: a row with
// too few (truncated) or too many fields, a non-numeric, empty, NaN or infinite x/y/z/turn, a
// missing x/y/z column, a duplicate column, an unknown face, a turn without a face, some but not
// all of ax/ay/az in the header (naming the missing ones) or filled in a row, a non-numeric, NaN or
// infinite ax/ay/az; and
// "SOURCE: no header row" for an empty (or comments-only) text. A saturated row is still
// checked, so a broken file is reported even where its values would have been skipped.
SampleCsv parse_sample_csv(std::string_view text, std::string_view source_name);

// Writes samples with header "x,y,z,face,turn" (empty face/turn where absent), and
// "x,y,z,face,turn,ax,ay,az" when some sample has an accelerometer reading (empty ax/ay/az
// where one has none), and a last column pose when some sample has one; a recording's time leads
// (t,...) and its gyroscope follows (...,gx,gy,gz) when some sample has them.
std::string format_sample_csv(const Samples& samples);

}  // namespace magcald
