#include "magcald/cli/plain_help.hpp"

#include <gtest/gtest.h>

namespace magcald::cli {
namespace {

TEST(PlainHelp, EditDistanceCountsInsertionsDeletionsAndSubstitutions) {
    EXPECT_EQ(edit_distance("--method", "--method"), 0u);
    EXPECT_EQ(edit_distance("--methd", "--method"), 1u);
    EXPECT_EQ(edit_distance("--mehtod", "--method"), 2u);
    EXPECT_EQ(edit_distance("", "abc"), 3u);
    EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
}

TEST(PlainHelp, TypeNamesBecomePlainPlaceholders) {
    EXPECT_EQ(plain_value_label("ENUM:value in {seed->1,six-face->2} OR {1,2}"), "NAME");
    EXPECT_EQ(plain_value_label("INT:INT in [8 - 119]"), "N");
    EXPECT_EQ(plain_value_label("FLOAT:LSB_PER_GAUSS"), "NUMBER");
    EXPECT_EQ(plain_value_label("TEXT"), "TEXT");
}

TEST(PlainHelp, TheFirstUnknownLongOptionIsNamedWithTheClosestKnownOne) {
    CLI::App command{"test", "fit"};
    std::string method;
    std::string output;
    command.add_option("--method", method);
    command.add_option("--output", output);
    EXPECT_EQ(unknown_option_message(command, {"--method", "seed", "--output=x"}), std::nullopt);
    EXPECT_EQ(unknown_option_message(command, {"--", "--methd"}), std::nullopt) << "after -- nothing is an option";
    const auto typo = unknown_option_message(command, {"--outptu=x"});
    ASSERT_TRUE(typo);
    EXPECT_EQ(typo->substr(0, typo->find('\n')), "magcald fit: there is no option --outptu; did you mean --output?");
    const auto far = unknown_option_message(command, {"--zzz"});
    ASSERT_TRUE(far);
    EXPECT_EQ(far->find("did you mean"), std::string::npos);
}

}  // namespace
}  // namespace magcald::cli
