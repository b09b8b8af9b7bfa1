// Shared by the tests of the calibrate procedure: what it told the user.
#pragma once

#include "magcald/cli/calibrate_procedure.hpp"

#include <algorithm>
#include <vector>

namespace magcald::test {

// Whether one of `notices` is of `kind`.
inline bool has(const std::vector<cli::Notice>& notices, cli::Notice::Kind kind) {
    return std::any_of(notices.begin(), notices.end(), [kind](const cli::Notice& n) { return n.kind == kind; });
}

}  // namespace magcald::test
