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
