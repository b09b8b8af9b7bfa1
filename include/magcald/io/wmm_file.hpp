// Where the World Magnetic Model's coefficient file is, and reading it: shared by `magcald
// field`, `fit`, `calibrate` and the daemon (the model itself is pure, in core/wmm.hpp).
#pragma once

#include "magcald/core/wmm.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace magcald::io {

// A place the coefficient file may be, and why it is looked at there (for messages).
struct WmmFileCandidate {
    std::string path;
    std::string origin;  // "--model", "Model=", "MAGCALD_WMM_FILE", "installed", "source tree"
};

// The lookup order:
//   1. an explicitly named file (`explicit_path`, e.g. --model FILE or [Location] Model=), if
//      not empty; `explicit_origin` says where it was named;
//   2. else $MAGCALD_WMM_FILE (`environment_value`), if set and not empty;
//   3. else the installed <datadir>/magcald/WMM2025.COF,
//      then the source tree's data/wmm/WMM2025.COF (for a binary run from its build tree).
// A file named explicitly (1 or 2) is the only candidate: a typo there must not silently fall
// back to another file.
std::vector<WmmFileCandidate> wmm_file_candidates(const std::string& explicit_path, const char* environment_value,
                                                  std::string_view explicit_origin = "--model");

// The first candidate that is an existing regular file. Throws magcald::Error listing every
// path tried and how to name one (`how_to_name`, e.g. "--model FILE") when none is.
std::string locate_wmm_file(const std::vector<WmmFileCandidate>& candidates,
                            std::string_view how_to_name = "--model FILE");

// Reads and parses a coefficient file. Throws magcald::Error (the file cannot be read) or
// ParseError (it is not a valid COF file), naming the path.
WmmModel load_wmm_model(const std::string& path);

// The source tree's data/wmm/WMM2025.COF (the build's generated source_tree_paths.cpp).
const char* source_tree_wmm_file();

}  // namespace magcald::io
