// The INI-style text of magcald's files (the daemon's config and the calibration file), read
// strictly and purely. One reader for both, so both have the same rules:
//   [Section]            a section header (spaces inside the brackets are trimmed)
//   Key=Value            key and value trimmed; the value may contain '='
//   # or ; at the start  a comment line (after optional spaces)
//   value ; comment      with inline_comments: ';' or '#' after a space or tab ends the value
//   blank lines          ignored; LF or CRLF line ends
// Everything else is an error naming the line. Unlike inih (which this replaced), a line is
// never split or truncated: a line longer than the limit is refused with its own number, so a
// long comment can never carry a live key. NUL bytes and CR-only line ends are refused too.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace magcald {

struct IniEntry {
    std::string_view section;  // "" before the first header
    std::string_view key;
    std::string_view value;
    int line = 0;              // 1-based
};

struct IniOptions {
    std::size_t max_line_bytes = 4096;     // longer lines are refused, never split
    std::size_t max_text_bytes = 1 << 20;  // a config or calibration is a few kB; refuse more
    bool inline_comments = true;
};

// Throws ParseError "SOURCE:LINE: what" (or "SOURCE: what" for the whole text). The entries
// point into `text`, which must outlive them.
std::vector<IniEntry> parse_ini(std::string_view text, std::string_view source_name, const IniOptions& options = {});

// A piece of user text as an error message may show it: at most `max_chars` characters (a
// long line is cut with "...", never inside a UTF-8 character), control characters as \xNN,
// so a message stays one short line.
std::string message_excerpt(std::string_view text, std::size_t max_chars = 60);
// The same in single quotes.
std::string quote_for_message(std::string_view text, std::size_t max_chars = 60);

}  // namespace magcald
