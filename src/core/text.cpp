#include "magcald/core/text.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace magcald {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

}  // namespace

std::string_view trim(std::string_view text) {
    while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
    while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
    return text;
}

std::string to_lower(std::string_view text) {
    std::string out(text);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

std::string to_upper(std::string_view text) {
    std::string out(text);
    for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return out;
}

std::vector<std::string_view> split_lines(std::string_view text) {
    std::vector<std::string_view> lines;
    while (!text.empty()) {
        const std::size_t end = text.find('\n');
        std::string_view line = text.substr(0, end);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        lines.push_back(line);
        if (end == std::string_view::npos) break;
        text.remove_prefix(end + 1);
    }
    return lines;
}

std::vector<std::string_view> split_fields(std::string_view text, char separator) {
    std::vector<std::string_view> fields;
    for (;;) {
        const std::size_t end = text.find(separator);
        fields.push_back(text.substr(0, end));
        if (end == std::string_view::npos) return fields;
        text.remove_prefix(end + 1);
    }
}

std::vector<std::string_view> split_whitespace(std::string_view text) {
    std::vector<std::string_view> fields;
    std::size_t i = 0;
    while (i < text.size()) {
        while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
        const std::size_t start = i;
        while (i < text.size() && text[i] != ' ' && text[i] != '\t') ++i;
        if (i > start) fields.push_back(text.substr(start, i - start));
    }
    return fields;
}

std::optional<double> parse_finite_double(std::string_view text) {
    // from_chars accepts neither a leading '+' nor (usefully) rejects "nan"/"inf": handle both.
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    if (text.empty() || text.front() == '+') return std::nullopt;
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(value)) {
        return std::nullopt;
    }
    return value;
}

std::string format_number(double value) {
    char text[32];
    // Cannot fail or truncate: "%.4g" of any double is at most 11 characters.
    (void)std::snprintf(text, sizeof text, "%.4g", value);
    return text;
}

std::size_t text_columns(std::string_view text) {
    // Every byte but UTF-8's continuation bytes (10xxxxxx) starts a code point.
    return static_cast<std::size_t>(
        std::count_if(text.begin(), text.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t'; }

// A word of a line and the blanks before it (a kept line keeps its runs of spaces: the
// columns of "Field:         48.50 uT" stay aligned).
struct Word {
    std::string_view gap;
    std::string_view text;
};

// A word wider than `width`, cut after each of its commas (a list: "fused_heading,fused_pitch")
// into pieces joined without a gap, so a line may end after any of them; a word without
// commas (a path) stays whole.
void add_word(std::vector<Word>& words, std::string_view gap, std::string_view text, std::size_t width) {
    if (text_columns(text) <= width) {
        words.push_back({gap, text});
        return;
    }
    for (std::size_t start = 0; start < text.size();) {
        const std::size_t comma = text.find(',', start);
        const std::size_t end = comma == std::string_view::npos ? text.size() : comma + 1;
        words.push_back({start == 0 ? gap : std::string_view(), text.substr(start, end - start)});
        start = end;
    }
}

std::vector<Word> words_of(std::string_view line, std::size_t width) {
    std::vector<Word> words;
    std::size_t i = 0;
    while (i < line.size()) {
        const std::size_t gap_start = i;
        while (i < line.size() && is_blank(line[i])) ++i;
        const std::size_t start = i;
        while (i < line.size() && !is_blank(line[i])) ++i;
        if (i > start) add_word(words, line.substr(gap_start, start - gap_start), line.substr(start, i - start), width);
    }
    return words;
}

// Where the continuation lines of a wrapped line start: under the value of a label line (a
// label ending in ':' set off by two or more spaces, "Field spread:  0.66 %"), else at the
// line's own indent; either only while it leaves at least half the width, else at the margin.
std::size_t continuation_margin(const std::vector<Word>& words, std::size_t width) {
    const std::size_t indent = words.empty() ? 0 : words[0].gap.size();
    std::size_t column = indent;
    for (std::size_t i = 1; i < words.size(); ++i) {
        column += text_columns(words[i - 1].text);
        if (words[i].gap.size() >= 2) {
            const bool after_a_label = words[i - 1].text.ends_with(':');
            const std::size_t value_column = column + words[i].gap.size();
            if (after_a_label && value_column <= width / 2) return value_column;
            break;
        }
        column += words[i].gap.size();
    }
    return indent < width / 2 ? indent : 0;
}

void wrap_line(std::string_view line, std::size_t width, std::string& out) {
    if (text_columns(line) <= width) {
        out += line;
        return;
    }
    const std::vector<Word> words = words_of(line, width);
    const std::string margin(continuation_margin(words, width), ' ');
    std::string current;
    std::size_t columns = 0;
    bool empty = true;  // no word on the current line yet
    for (std::size_t i = 0; i < words.size(); ++i) {
        const Word& word = words[i];
        const std::size_t word_columns = text_columns(word.text);
        if (!empty && columns + word.gap.size() + word_columns > width) {
            out += current;
            out += '\n';
            current = margin;
            columns = margin.size();
            empty = true;
        }
        // The first word keeps the line's indent; a word that starts a continuation line, none.
        const std::string_view gap = !empty || i == 0 ? word.gap : std::string_view();
        current += gap;
        current += word.text;
        columns += gap.size() + word_columns;
        empty = false;
    }
    out += current;
}

}  // namespace

namespace {
namespace text_utf8 {

bool in(unsigned char byte, unsigned char low, unsigned char high) { return byte >= low && byte <= high; }

// The length of the well-formed sequence that starts text[at], 0 if none does (the Unicode
// standard's table 3-7 of well-formed byte sequences).
std::size_t sequence_length(std::string_view text, std::size_t at) {
    const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[at + k]); };
    const std::size_t left = text.size() - at;
    const unsigned char lead = byte(0);
    if (lead < 0x80) return 1;
    std::size_t length = 0;
    unsigned char second_low = 0x80;
    unsigned char second_high = 0xBF;
    if (in(lead, 0xC2, 0xDF)) {
        length = 2;
    } else if (in(lead, 0xE0, 0xEF)) {
        length = 3;
        if (lead == 0xE0) second_low = 0xA0;   // overlong below U+0800
        if (lead == 0xED) second_high = 0x9F;  // the surrogates U+D800..U+DFFF
    } else if (in(lead, 0xF0, 0xF4)) {
        length = 4;
        if (lead == 0xF0) second_low = 0x90;   // overlong below U+10000
        if (lead == 0xF4) second_high = 0x8F;  // above U+10FFFF
    } else {
        return 0;  // a continuation byte, C0/C1 (always overlong) or F5..FF
    }
    if (left < length || !in(byte(1), second_low, second_high)) return 0;
    for (std::size_t k = 2; k < length; ++k)
        if (!in(byte(k), 0x80, 0xBF)) return 0;
    return length;
}

}  // namespace text_utf8
}  // namespace

bool is_valid_utf8(std::string_view text) {
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t length = text_utf8::sequence_length(text, at);
        if (length == 0) return false;
        at += length;
    }
    return true;
}

std::string valid_utf8_text(std::string_view text) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    out.reserve(text.size());
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t length = text_utf8::sequence_length(text, at);
        if (length > 0) {
            out.append(text, at, length);
            at += length;
            continue;
        }
        const auto byte = static_cast<unsigned char>(text[at]);
        out += "\\x";
        out += kHex[byte >> 4];
        out += kHex[byte & 0x0F];
        ++at;
    }
    return out;
}

std::string wrap_text(std::string_view text, std::size_t width) {
    if (width == 0) return std::string(text);
    std::string out;
    out.reserve(text.size() + text.size() / width + 1);
    std::size_t start = 0;
    while (true) {
        const std::size_t end = text.find('\n', start);
        wrap_line(text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start), width, out);
        if (end == std::string_view::npos) break;
        out += '\n';
        start = end + 1;
    }
    return out;
}

}  // namespace magcald
