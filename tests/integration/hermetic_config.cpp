// Registers the environment that points MAGCALD_CONFIG away from the machine's config before
// any test of the binary runs (hermetic_config.hpp).
#include "hermetic_config.hpp"

#include <gtest/gtest.h>

namespace magcald::test {
namespace {

class HermeticConfig : public ::testing::Environment {
public:
    void SetUp() override { use_default_config(absent_default_config()); }
};

[[maybe_unused]] const ::testing::Environment* const kHermeticConfig =
    ::testing::AddGlobalTestEnvironment(new HermeticConfig);  // gtest owns it

}  // namespace
}  // namespace magcald::test
