// Where `magcald field` (and fit, calibrate, the daemon) look for the World Magnetic Model file, and what it says when it is nowhere.
#include "magcald/io/wmm_file.hpp"
#include "magcald/core/error.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace magcald::io {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::Field;
using ::testing::HasSubstr;

auto candidate(const std::string& path, const std::string& origin) {
    return AllOf(Field(&WmmFileCandidate::path, path), Field(&WmmFileCandidate::origin, origin));
}

TEST(WmmFileLookup, AnExplicitFileIsTheOnlyCandidate) {
    EXPECT_THAT(wmm_file_candidates("my.COF", "env.COF"), ElementsAre(candidate("my.COF", "--model")));
    EXPECT_THAT(wmm_file_candidates("", "env.COF"), ElementsAre(candidate("env.COF", "MAGCALD_WMM_FILE")));
}

TEST(WmmFileLookup, OtherwiseTheInstalledFileThenTheSourceTree) {
    const auto installed = candidate(std::string(MAGCALD_DATADIR) + "/magcald/WMM2025.COF", "installed");
    const auto source = candidate(magcald::io::source_tree_wmm_file(), "source tree");
    EXPECT_THAT(wmm_file_candidates("", nullptr), ElementsAre(installed, source));
    EXPECT_THAT(wmm_file_candidates("", ""), ElementsAre(installed, source));  // set but empty
}

TEST(WmmFileLookup, TakesTheFirstExistingFile) {
    EXPECT_EQ(locate_wmm_file({{"/nonexistent/a.COF", "installed"}, {magcald::io::source_tree_wmm_file(), "source tree"}}),
              magcald::io::source_tree_wmm_file());
}

TEST(WmmFileLookup, NoFileNamesEveryPathTried) {
    EXPECT_THAT([] { locate_wmm_file({{"/nonexistent/a.COF", "installed"}, {"/tmp", "source tree"}}); },
                ::testing::ThrowsMessage<Error>(AllOf(
                    HasSubstr("tried /nonexistent/a.COF (installed), /tmp (source tree)"),  // a directory is no file
                    HasSubstr("--model FILE or MAGCALD_WMM_FILE"))));
}

TEST(WmmFileLookup, TheDaemonNamesItsOwnOriginAndHint) {
    EXPECT_THAT(wmm_file_candidates("/etc/x.COF", "env.COF", "Model= in magcald.conf"),
                ElementsAre(candidate("/etc/x.COF", "Model= in magcald.conf")));
    EXPECT_THAT([] { locate_wmm_file({{"/nonexistent/x.COF", "Model="}}, "[Location] Model="); },
                ::testing::ThrowsMessage<Error>(HasSubstr("name one with [Location] Model= or MAGCALD_WMM_FILE")));
}

TEST(WmmFileLookup, LoadsTheSourceTreeModel) {
    const WmmModel model = load_wmm_model(magcald::io::source_tree_wmm_file());
    EXPECT_EQ(model.name, "WMM-2025");
    EXPECT_EQ(model.epoch, 2025.0);
    EXPECT_THROW(load_wmm_model("/nonexistent/x.COF"), Error);
}

}  // namespace
}  // namespace magcald::io
