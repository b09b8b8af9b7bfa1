#include "magcald/io/wmm_file.hpp"

#include "magcald/core/error.hpp"
#include "magcald/io/files.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <system_error>

namespace magcald::io {

std::vector<WmmFileCandidate> wmm_file_candidates(const std::string& explicit_path, const char* environment_value,
                                                  std::string_view explicit_origin) {
    if (!explicit_path.empty()) return {{explicit_path, std::string(explicit_origin)}};
    if (environment_value != nullptr && *environment_value != '\0') return {{environment_value, "MAGCALD_WMM_FILE"}};
    return {{std::string(MAGCALD_DATADIR) + "/magcald/WMM2025.COF", "installed"},
            {source_tree_wmm_file(), "source tree"}};
}

std::string locate_wmm_file(const std::vector<WmmFileCandidate>& candidates, std::string_view how_to_name) {
    std::vector<std::string> tried;
    for (const WmmFileCandidate& candidate : candidates) {
        std::error_code error;
        if (std::filesystem::is_regular_file(candidate.path, error)) return candidate.path;
        tried.push_back(fmt::format("{} ({})", candidate.path, candidate.origin));
    }
    throw Error(fmt::format("no World Magnetic Model file found: tried {}; name one with {} or MAGCALD_WMM_FILE",
                            fmt::join(tried, ", "), how_to_name));
}

WmmModel load_wmm_model(const std::string& path) {
    return parse_wmm_coefficients(read_file(path, kMaxConfigBytes), path);
}

}  // namespace magcald::io
