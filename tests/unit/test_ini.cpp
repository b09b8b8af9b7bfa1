// The strict INI reader behind the config and the calibration file.
#include "magcald/core/error.hpp"
#include "magcald/core/ini.hpp"
#include "magcald/core/text.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>

namespace magcald {
namespace {

using ::testing::HasSubstr;

std::string ini_error_of(std::string_view text, const IniOptions& options = {}) {
    try {
        parse_ini(text, "f.conf", options);
    } catch (const ParseError& e) {
        return e.what();
    }
    return "(accepted)";
}

TEST(Ini, SectionsKeysValuesAndLineNumbers) {
    const auto entries = parse_ini("# c\n\n; c\nTop=1\n[ Sensor ]\n  Key = a=b  \r\n[Compass]\nX=\n", "f.conf");
    ASSERT_EQ(entries.size(), 3u);
    EXPECT_EQ(entries[0].section, "");
    EXPECT_EQ(entries[0].key, "Top");
    EXPECT_EQ(entries[0].value, "1");
    EXPECT_EQ(entries[0].line, 4);
    EXPECT_EQ(entries[1].section, "Sensor");
    EXPECT_EQ(entries[1].key, "Key");
    EXPECT_EQ(entries[1].value, "a=b") << "the first '=' splits; CRLF and spaces trimmed";
    EXPECT_EQ(entries[1].line, 6);
    EXPECT_EQ(entries[2].section, "Compass");
    EXPECT_EQ(entries[2].value, "");
}

TEST(Ini, InlineCommentsOnlyAfterABlankAndOnlyWhenAllowed) {
    EXPECT_EQ(parse_ini("A=1 ; one\n", "f")[0].value, "1");
    EXPECT_EQ(parse_ini("A=1\t# one\n", "f")[0].value, "1");
    EXPECT_EQ(parse_ini("A=x;y#z\n", "f")[0].value, "x;y#z");
    // The blank must come before the mark, not after it.
    EXPECT_EQ(parse_ini("A=1 ;one\n", "f")[0].value, "1");
    EXPECT_EQ(parse_ini("A=1; one\n", "f")[0].value, "1; one");
    EXPECT_EQ(parse_ini("A= ;x\n", "f")[0].value, "") << "a comment right after the value's first blank";
    EXPECT_EQ(parse_ini("A=1 ; one\n", "f", IniOptions{.inline_comments = false})[0].value, "1 ; one");
}

// A text that ends without a newline, held in a buffer of exactly its size (as a file's bytes
// or a fuzzer's are): nothing past its last byte is read (the sanitizer pass's to see).
TEST(Ini, ALastLineWithoutANewlineIsReadWithinTheText) {
    const std::string_view text = "[Sensor]\nA=1 ; one\nB=2";
    const auto buffer = std::make_unique<char[]>(text.size());
    std::copy(text.begin(), text.end(), buffer.get());
    const auto entries = parse_ini(std::string_view(buffer.get(), text.size()), "f.conf");
    ASSERT_EQ(entries.size(), 2u);
    EXPECT_EQ(entries[0].value, "1");
    EXPECT_EQ(entries[1].value, "2");
}

// inih split a line longer than its buffer and read the rest as a new line: a long comment
// could carry a live key. Here a long line is refused whole, with its own number.
TEST(Ini, ALongLineIsRefusedWithItsNumberAndNeverSplit) {
    const std::string hidden = "# " + std::string(300, 'x') + "SampleRate=75\n";
    EXPECT_EQ(ini_error_of("A=1\n" + hidden, IniOptions{.max_line_bytes = 200}),
              "f.conf:2: line is 315 bytes long; at most 200 are allowed");
    const std::string text = "A=1\n" + hidden;  // the entries point into it
    const auto entries = parse_ini(text, "f.conf");
    ASSERT_EQ(entries.size(), 1u) << "under the default limit the comment stays a comment";
    EXPECT_EQ(entries[0].key, "A");
    // The limit is a length allowed: a line of exactly 200 bytes is read, one of 201 is not.
    const std::string at_limit = "A=" + std::string(198, 'v') + "\n";
    EXPECT_EQ(ini_error_of(at_limit, IniOptions{.max_line_bytes = 200}), "(accepted)");
    EXPECT_EQ(ini_error_of("A=" + std::string(199, 'v') + "\n", IniOptions{.max_line_bytes = 200}),
              "f.conf:1: line is 201 bytes long; at most 200 are allowed");
}

TEST(Ini, BadBytesAndBadLinesNameTheLine) {
    EXPECT_EQ(ini_error_of(std::string("A=1\nB=\0x\n", 8)), "f.conf:2: contains a NUL byte (column 3); not a text file");
    EXPECT_EQ(ini_error_of("A=1\rB=2\r"), "f.conf: lines end in CR only (old Mac style); save it with LF line ends");
    EXPECT_EQ(ini_error_of("#\r"), "f.conf: lines end in CR only (old Mac style); save it with LF line ends")
        << "two bytes are a line already";
    EXPECT_EQ(ini_error_of("A=1\nB=2\rC=3\n"), "f.conf:2: contains a CR that does not end the line");
    EXPECT_EQ(ini_error_of("[Open\n"), "f.conf:1: '[Open' is not a [Section] header");
    EXPECT_EQ(ini_error_of("[ ]\n"), "f.conf:1: empty section name []");
    EXPECT_EQ(ini_error_of("\n=3\n"), "f.conf:2: a value with no key before the '='");
    EXPECT_EQ(ini_error_of("just words\n"), "f.conf:1: 'just words' is not a Key=value line, a [Section] header or a comment");
    EXPECT_EQ(ini_error_of(std::string(2000, 'a'), IniOptions{.max_text_bytes = 1000}),
              "f.conf: 2000 bytes is too large (at most 1000 bytes)");
    std::string at_limit;  // 500 comment lines of two bytes: exactly the 1000 allowed
    for (int i = 0; i < 500; ++i) at_limit += "#\n";
    EXPECT_EQ(ini_error_of(at_limit, IniOptions{.max_text_bytes = 1000}), "(accepted)");
    EXPECT_EQ(ini_error_of(at_limit + "\n", IniOptions{.max_text_bytes = 1000}),
              "f.conf: 1001 bytes is too large (at most 1000 bytes)");
    // One byte cannot be lines that end in CR: a lone CR is a blank file, accepted.
    EXPECT_EQ(ini_error_of("\r"), "(accepted)");
}

TEST(Ini, MessagesShowAShortPrintableExcerpt) {
    EXPECT_EQ(quote_for_message("ab\tc"), "'ab\\x09c'");
    EXPECT_EQ(message_excerpt(std::string(100, 'z'), 5), "zzzzz...");
    EXPECT_THAT(ini_error_of(std::string(3000, 'q') + "\n"), HasSubstr("'" + std::string(60, 'q') + "...'"));
}

// The cut counted bytes: 60 of them ended inside a two-byte character, and the half character
// left made the message ill-formed UTF-8 (which D-Bus refuses) from a well-formed file.
TEST(Ini, AnExcerptIsCutBetweenCharactersNotInsideOne) {
    std::string degrees;
    for (int i = 0; i < 70; ++i) degrees += "\xC2\xB0";  // 70 times "°"
    std::string expected;
    for (int i = 0; i < 60; ++i) expected += "\xC2\xB0";
    EXPECT_EQ(message_excerpt("x" + degrees), "x" + expected.substr(0, expected.size() - 2) + "...");
    EXPECT_EQ(message_excerpt(degrees), expected + "...");
    EXPECT_TRUE(is_valid_utf8(message_excerpt("x" + degrees)));
    EXPECT_EQ(message_excerpt("\xC2\xB0" "C", 1), "\xC2\xB0...") << "one character is both bytes";
}

}  // namespace
}  // namespace magcald
