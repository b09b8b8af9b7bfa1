// The sample CSV format of `magcald fit` / `apply` / `calibrate --record` (pure text in, values out).
//   '#' comment lines; one header row naming the columns; then rows.
//   x,y,z  raw counts (integers or decimals)          -- required
//   face   +x -x +y -y +z -z (the axis pointing up)   -- optional
//   turn   degrees from the face's first position; empty/absent = a whole turn -- optional
//   other columns are ignored. Rows with -4096 on any axis are skipped and counted.
#pragma once

#include "magcald/core/samples.hpp"

#include <string>
#include <string_view>

namespace magcald {

struct SampleCsv {
    Samples samples;
    int saturated_rows_skipped = 0;
};

// Throws ParseError naming the source, line and column on bad input (truncated rows,
// non-numeric or NaN values, missing x/y/z columns, an unknown face, duplicate columns).
SampleCsv parse_sample_csv(std::string_view text, std::string_view source_name);

// Writes samples with header "x,y,z,face,turn" (empty face/turn where absent).
std::string format_sample_csv(const Samples& samples);

}  // namespace magcald
