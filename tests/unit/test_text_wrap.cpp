#include "magcald/core/text.hpp"

#include <gtest/gtest.h>

namespace magcald {
namespace {

TEST(TextColumns, CountsCodePointsNotBytes) {
    EXPECT_EQ(text_columns("abc"), 3u);
    EXPECT_EQ(text_columns("±x is up"), 8u);  // "±" is two bytes, one column
    EXPECT_EQ(text_columns("12.5°"), 5u);
    EXPECT_EQ(text_columns(""), 0u);
}

TEST(WrapText, BreaksAtTheLastSpaceThatFits) {
    EXPECT_EQ(wrap_text("the brick tipped while turning", 12), "the brick\ntipped while\nturning");
    EXPECT_EQ(wrap_text("exactly ten", 11), "exactly ten") << "a line as wide as the width stays whole";
    EXPECT_EQ(wrap_text("exactly ten", 10), "exactly\nten");
}

// Nothing wraps to nothing, at any width (a status or a description may be empty).
TEST(WrapText, AnEmptyTextStaysEmpty) {
    for (const std::size_t width : {std::size_t{1}, std::size_t{10}, std::size_t{80}}) EXPECT_EQ(wrap_text("", width), "") << width;
}

TEST(WrapText, NeverBreaksInsideAWord) {
    EXPECT_EQ(wrap_text("saved to /var/lib/magcald/calibration.conf now", 10),
              "saved to\n/var/lib/magcald/calibration.conf\nnow");
}

TEST(WrapText, KeepsLineBreaksAndEmptyLinesAndWrapsEachLine) {
    EXPECT_EQ(wrap_text("one two three\n\nfour five six\n", 9), "one two\nthree\n\nfour five\nsix\n");
}

TEST(WrapText, ContinuationLinesKeepTheIndent) {
    EXPECT_EQ(wrap_text("  ! Check the wiring and press Enter", 16), "  ! Check the\n  wiring and\n  press Enter");
    // An indent of half the width or more is not repeated: it would leave no room.
    EXPECT_EQ(wrap_text("          aa bb cc", 16), "          aa bb\ncc");
    // The limit is half the width: 7 of 16 is repeated, 8 is not.
    EXPECT_EQ(wrap_text("       aa bb cc dd", 16), "       aa bb cc\n       dd");
    EXPECT_EQ(wrap_text("        aa bb cc dd", 16), "        aa bb cc\ndd");
}

// A label line's aligned value ("Field:         48.50 uT") stays apart from its label, and its
// continuation lines start under the value.
TEST(WrapText, ALabelLineKeepsItsColumnsAndContinuesUnderTheValue) {
    EXPECT_EQ(wrap_text("Field:     48.50 uT, vertical 20.10 uT", 30),
              "Field:     48.50 uT, vertical\n           20.10 uT");
    EXPECT_EQ(wrap_text("Field spread:  0.66 %   noise 0.187 uT", 30), "Field spread:  0.66 %   noise\n               0.187 uT");
    EXPECT_EQ(wrap_text("  X    123  Y    456  Z   -789", 20), "  X    123  Y    456\n  Z   -789")
        << "runs of spaces inside a line are kept; no label, so the indent";
    // A value column past half the width would leave too little room: the line's indent instead.
    EXPECT_EQ(wrap_text("Label:         aa bb cc", 20), "Label:         aa bb\ncc");
}

TEST(WrapText, AWordWiderThanTheLineBreaksOnlyAfterItsCommas) {
    EXPECT_EQ(wrap_text("columns: heading,pitch,roll,rate", 16), "columns:\nheading,pitch,\nroll,rate");
    EXPECT_EQ(wrap_text("saved to /var/lib/magcald/x.conf", 16), "saved to\n/var/lib/magcald/x.conf");
    // A last item of one letter is a piece of its own like any other.
    EXPECT_EQ(wrap_text("columns: heading,pitch,x", 14), "columns:\nheading,pitch,\nx");
}

// A list exactly as wide as the line fits it: it moves to a line of its own, whole.
TEST(WrapText, AListAsWideAsTheLineIsNotCut) {
    EXPECT_EQ(wrap_text("x heading,roll", 12), "x\nheading,roll");
    EXPECT_EQ(wrap_text("x heading,rolls", 12), "x heading,\nrolls") << "one wider is cut after its comma";
}

// A line that fits, to its last column, is left as it is, a blank at its end and all.
TEST(WrapText, ALineAsWideAsTheWidthIsLeftAsItIs) {
    EXPECT_EQ(wrap_text("abc ", 4), "abc ");
    EXPECT_EQ(wrap_text("abc  ", 4), "abc");
}

// Blanks that end a line too wide end no word: they go with the line's end.
TEST(WrapText, BlanksAtTheEndOfAWrappedLineAreDropped) {
    EXPECT_EQ(wrap_text("heading 12.5   ", 10), "heading\n12.5");
    EXPECT_EQ(wrap_text("a b c d e f g h i j k l m n   ", 8), "a b c d\ne f g h\ni j k l\nm n");
}

TEST(WrapText, CountsColumnsNotBytes) {
    // 20 columns, 21 bytes: fits in 20.
    EXPECT_EQ(wrap_text("±z is up, not +x now", 20), "±z is up, not +x now");
    EXPECT_EQ(wrap_text("±z is up, not +x now", 19), "±z is up, not +x\nnow");
}

TEST(WrapText, WidthZeroLeavesTheTextAsItIs) {
    const std::string text = "a b  c\n  d";
    EXPECT_EQ(wrap_text(text, 0), text);
    EXPECT_EQ(wrap_text(text, 80), text) << "short lines are not touched, double spaces kept";
}

}  // namespace
}  // namespace magcald
