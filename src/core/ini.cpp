#include "magcald/core/ini.hpp"

#include "magcald/core/error.hpp"
#include "magcald/core/text.hpp"

#include <fmt/format.h>

#include <string>

namespace magcald {
namespace {

[[noreturn]] void fail(std::string_view source, int line, const std::string& what) {
    throw ParseError(fmt::format("{}:{}: {}", source, line, what));
}

bool is_blank(char c) { return c == ' ' || c == '\t'; }

// The value without an inline comment: ';' or '#' that follows a space or tab.
std::string_view strip_inline_comment(std::string_view value) {
    for (std::size_t i = 1; i < value.size(); ++i) {
        if ((value[i] == ';' || value[i] == '#') && is_blank(value[i - 1])) return value.substr(0, i);
    }
    return value;
}

void check_text(std::string_view text, std::string_view source, const IniOptions& options) {
    if (text.size() > options.max_text_bytes)
        throw ParseError(fmt::format("{}: {} bytes is too large (at most {} bytes)", source, text.size(),
                                     options.max_text_bytes));
    if (text.find('\r') != std::string_view::npos && text.find('\n') == std::string_view::npos && text.size() > 1)
        throw ParseError(fmt::format("{}: lines end in CR only (old Mac style); save it with LF line ends", source));
}

}  // namespace

std::string quote_for_message(std::string_view text, std::size_t max_chars) {
    // Not "'" + std::string&&: g++ 12 at -O3 warns -Wrestrict there (a false positive, GCC PR 105329).
    return fmt::format("'{}'", message_excerpt(text, max_chars));
}

std::string message_excerpt(std::string_view text, std::size_t max_chars) {
    std::string out;
    std::size_t shown = 0;
    for (char c : text) {
        const auto byte = static_cast<unsigned char>(c);
        // A UTF-8 continuation byte (10xxxxxx) belongs to the character before it: counted and
        // cut with it, so the cut never splits a character ("°" is two bytes).
        if ((byte & 0xC0) != 0x80) {
            if (shown == max_chars) {
                out += "...";
                break;
            }
            ++shown;
        }
        if (byte < 0x20 || byte == 0x7f) out += fmt::format("\\x{:02x}", byte);
        else out += c;
    }
    return out;
}

std::vector<IniEntry> parse_ini(std::string_view text, std::string_view source, const IniOptions& options) {
    check_text(text, source, options);
    std::vector<IniEntry> entries;
    std::string_view section;
    int number = 0;
    while (!text.empty()) {
        ++number;
        const std::size_t end = text.find('\n');
        std::string_view line = text.substr(0, end);
        text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
        if (line.size() > options.max_line_bytes)
            fail(source, number, fmt::format("line is {} bytes long; at most {} are allowed", line.size(),
                                             options.max_line_bytes));
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (const auto nul = line.find('\0'); nul != std::string_view::npos)
            fail(source, number, fmt::format("contains a NUL byte (column {}); not a text file", nul + 1));
        if (line.find('\r') != std::string_view::npos)
            fail(source, number, "contains a CR that does not end the line");

        const std::string_view content = trim(line);
        if (content.empty() || content.front() == '#' || content.front() == ';') continue;
        if (content.front() == '[') {
            if (content.back() != ']')
                fail(source, number, fmt::format("{} is not a [Section] header", quote_for_message(content)));
            section = trim(content.substr(1, content.size() - 2));
            if (section.empty()) fail(source, number, "empty section name []");
            continue;
        }
        const std::size_t equals = content.find('=');
        if (equals == std::string_view::npos)
            fail(source, number, fmt::format("{} is not a Key=value line, a [Section] header or a comment",
                                             quote_for_message(content)));
        const std::string_view key = trim(content.substr(0, equals));
        if (key.empty()) fail(source, number, "a value with no key before the '='");
        std::string_view value = content.substr(equals + 1);
        if (options.inline_comments) value = strip_inline_comment(value);
        entries.push_back({section, key, trim(value), number});
    }
    return entries;
}

}  // namespace magcald
