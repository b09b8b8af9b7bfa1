// `magcald field`: where it finds the World Magnetic Model file (the rest is in src/cli/field.cpp).
#pragma once

#include <string>
#include <vector>

namespace magcald::cli {

// A place the coefficient file may be, and why it is looked at there (for messages).
struct WmmFileCandidate {
    std::string path;
    std::string origin;  // "--model", "MAGCALD_WMM_FILE", "installed", "source tree"
};

// The lookup order:
//   1. --model FILE, if given;
//   2. else $MAGCALD_WMM_FILE, if set and not empty;
//   3. else the installed <datadir>/magcald/WMM2025.COF,
//      then the source tree's data/wmm/WMM2025.COF (for a binary run from its build tree).
// A file named explicitly (1 or 2) is the only candidate: a typo there must not silently fall
// back to another file.
std::vector<WmmFileCandidate> wmm_file_candidates(const std::string& model_option, const char* environment_value);

// The first candidate that is an existing regular file. Throws magcald::Error listing every
// path tried and how to name one when none is.
std::string locate_wmm_file(const std::vector<WmmFileCandidate>& candidates);

}  // namespace magcald::cli
