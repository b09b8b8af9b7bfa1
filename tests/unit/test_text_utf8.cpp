// valid_utf8_text: what the daemon puts on D-Bus must be well-formed UTF-8 (sd-bus refuses the
// whole message otherwise), with the bytes that are not shown visibly as \xNN.
#include "magcald/core/text.hpp"

#include <gtest/gtest.h>
#include <iconv.h>

#include <cerrno>
#include <random>
#include <string>

namespace magcald {
namespace {

// An independent judge: glibc's iconv from UTF-8 to UTF-32 refuses ill-formed input (overlong
// forms, surrogates, beyond U+10FFFF, a sequence cut short) with EILSEQ or EINVAL.
bool iconv_accepts_utf8(const std::string& text) {
    iconv_t cd = iconv_open("UTF-32LE", "UTF-8");
    if (cd == reinterpret_cast<iconv_t>(-1)) throw std::runtime_error("iconv_open UTF-8");
    std::string in = text;
    std::string out(in.size() * 4 + 4, '\0');
    char* in_ptr = in.data();
    std::size_t in_left = in.size();
    char* out_ptr = out.data();
    std::size_t out_left = out.size();
    const std::size_t r = iconv(cd, &in_ptr, &in_left, &out_ptr, &out_left);
    const bool ok = r != static_cast<std::size_t>(-1) && in_left == 0;
    iconv_close(cd);
    return ok;
}

TEST(ValidUtf8Text, WellFormedTextIsReturnedUnchanged) {
    for (const std::string& text : {std::string(""), std::string("plain ascii /dev/i2c-1"), std::string("±12.5°"),
                                   std::string("\xE2\x82\xAC euro, \xF0\x9F\xA7\xAD compass"),
                                   std::string("\xED\x9F\xBF U+D7FF, \xEE\x80\x80 U+E000, \xF4\x8F\xBF\xBF U+10FFFF"),
                                   std::string("\xC2\x80 U+0080, \xE0\xA0\x80 U+0800, \xF0\x90\x80\x80 U+10000"),
                                   std::string("tab\tand\nline")}) {
        EXPECT_TRUE(is_valid_utf8(text)) << text;
        EXPECT_EQ(valid_utf8_text(text), text);
        EXPECT_TRUE(iconv_accepts_utf8(text)) << "the test's own examples are well-formed";
    }
}

TEST(ValidUtf8Text, InvalidBytesAreEscapedVisibly) {
    EXPECT_EQ(valid_utf8_text("\xff\xfe"), "\\xff\\xfe");
    EXPECT_EQ(valid_utf8_text("/dev/i2c-\xff"), "/dev/i2c-\\xff");
    EXPECT_FALSE(is_valid_utf8("\xff"));
    EXPECT_FALSE(is_valid_utf8("\xfe"));
    // A view that ends inside a character is cut short, whatever bytes follow it in memory.
    const std::string e_acute = "a\xC3\xA9", euro = "ab\xE2\x82\xAC";
    EXPECT_FALSE(is_valid_utf8(std::string_view(e_acute.data(), 2)));
    EXPECT_FALSE(is_valid_utf8(std::string_view(euro.data(), 4)));
    EXPECT_EQ(valid_utf8_text(std::string_view(euro.data(), 4)), "ab\\xe2\\x82");
}

TEST(ValidUtf8Text, OverlongFormsAreEscaped) {
    EXPECT_EQ(valid_utf8_text("\xC0\xAF"), "\\xc0\\xaf") << "'/' in two bytes";
    EXPECT_EQ(valid_utf8_text("\xC1\xBF"), "\\xc1\\xbf");
    EXPECT_EQ(valid_utf8_text("\xE0\x80\xAF"), "\\xe0\\x80\\xaf") << "'/' in three bytes";
    EXPECT_EQ(valid_utf8_text("\xE0\x9F\xBF"), "\\xe0\\x9f\\xbf") << "U+07FF in three bytes";
    EXPECT_EQ(valid_utf8_text("\xF0\x8F\xBF\xBF"), "\\xf0\\x8f\\xbf\\xbf") << "U+FFFF in four bytes";
}

TEST(ValidUtf8Text, SurrogatesAndCodePointsBeyondUnicodeAreEscaped) {
    EXPECT_EQ(valid_utf8_text("\xED\xA0\x80"), "\\xed\\xa0\\x80") << "U+D800";
    EXPECT_EQ(valid_utf8_text("\xED\xBF\xBF"), "\\xed\\xbf\\xbf") << "U+DFFF";
    EXPECT_EQ(valid_utf8_text("\xF4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80") << "U+110000";
    EXPECT_EQ(valid_utf8_text("\xF5\x80\x80\x80"), "\\xf5\\x80\\x80\\x80");
}

TEST(ValidUtf8Text, TruncatedSequencesAreEscapedAndWhatFollowsKept) {
    EXPECT_EQ(valid_utf8_text("\xE2\x82"), "\\xe2\\x82") << "a euro sign cut short at the end";
    EXPECT_EQ(valid_utf8_text("\xE2\x82x"), "\\xe2\\x82x");
    EXPECT_EQ(valid_utf8_text("\xF0\x9F\xA7 \xC2\xB1"), "\\xf0\\x9f\\xa7 \xC2\xB1") << "the ± after it is kept";
    EXPECT_EQ(valid_utf8_text("\x80"), "\\x80") << "a lone continuation byte";
    EXPECT_EQ(valid_utf8_text("\xC2"), "\\xc2");
}

// A property over random byte strings: the output is always well-formed (by iconv, not by the
// function's own check), and a well-formed input is the output.
TEST(ValidUtf8Text, RandomBytesAlwaysComeOutWellFormed) {
    std::mt19937 random(20261223);
    // Bytes weighted towards the interesting ones: leads, continuations, the edges of the table.
    const std::string interesting("\x00\x41\x7f\x80\x8f\x90\x9f\xa0\xbf\xc0\xc1\xc2\xdf\xe0\xe1\xec\xed\xee\xef"
                                  "\xf0\xf1\xf3\xf4\xf5\xfe\xff",
                                  26);
    int well_formed_inputs = 0;
    for (int round = 0; round < 20000; ++round) {
        std::string text(random() % 12, '\0');
        for (char& c : text)
            c = random() % 2 ? interesting[random() % interesting.size()] : static_cast<char>(random() % 256);
        const std::string out = valid_utf8_text(text);
        ASSERT_TRUE(iconv_accepts_utf8(out)) << "input of " << text.size() << " bytes, round " << round;
        ASSERT_EQ(is_valid_utf8(text), iconv_accepts_utf8(text)) << "round " << round;
        if (iconv_accepts_utf8(text)) {
            ++well_formed_inputs;
            ASSERT_EQ(out, text);
        }
    }
    EXPECT_GT(well_formed_inputs, 1000) << "the property was tried on well-formed input too";
}

}  // namespace
}  // namespace magcald
