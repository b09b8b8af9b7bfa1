// Small text helpers shared by the file-format parsers (pure, no I/O).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace magcald {

// Strips spaces, tabs, CR and LF from both ends.
std::string_view trim(std::string_view text);

std::string to_lower(std::string_view text);
std::string to_upper(std::string_view text);

// Splits on '\n'; a trailing '\r' on each line is dropped (CRLF files), and a final newline
// does not make an extra empty line.
std::vector<std::string_view> split_lines(std::string_view text);

// Splits on `separator` without trimming; "a,,b" gives three fields, "" gives one empty field.
std::vector<std::string_view> split_fields(std::string_view text, char separator);

// Splits on runs of spaces and tabs; no empty fields.
std::vector<std::string_view> split_whitespace(std::string_view text);

// The whole text as a finite decimal number ("12", "-3.5", "+1e3"); nullopt for anything
// else, including "nan", "inf" and trailing garbage.
std::optional<double> parse_finite_double(std::string_view text);

// A number for a message: four significant digits ("0.1235", "1.235e+04").
std::string format_number(double value);

// Columns `text` takes on a terminal: UTF-8 code points ("±" and "°" are one each).
std::size_t text_columns(std::string_view text);

// Each line of `text` broken at spaces so that none is wider than `width` columns (a word
// wider than that is broken only after its commas, a list; else it stands alone, unbroken: a
// path is never cut). A wrapped line keeps its runs of spaces; its continuation lines start at
// its leading spaces, or under the value of a label line ("Field:         48.50 uT"), while
// that leaves half the width. Line breaks already in the text stay. Width 0: the text as it is.
std::string wrap_text(std::string_view text, std::size_t width);

// Whether `text` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates U+D800..U+DFFF,
// nothing above U+10FFFF, no sequence cut short). D-Bus refuses any other string.
bool is_valid_utf8(std::string_view text);

// `text` as well-formed UTF-8: each byte that does not belong to a well-formed sequence is
// written as the four characters \xNN (0xff -> "\xff"), so it stays visible; well-formed text
// comes back unchanged. What the daemon puts on the bus goes through it.
std::string valid_utf8_text(std::string_view text);

}  // namespace magcald
