#include "magcald/service/log.hpp"

#include <systemd/sd-daemon.h>

#include <cstdio>
#include <string>

namespace magcald::service {
namespace {

LogLevel g_max_level = LogLevel::Info;

// The literal SD_ERR etc. prefixes from sd-daemon.h, so the mapping is systemd's own.
const char* prefix(LogLevel level) {
    switch (level) {
        case LogLevel::Error: return SD_ERR;
        case LogLevel::Warning: return SD_WARNING;
        case LogLevel::Notice: return SD_NOTICE;
        case LogLevel::Info: return SD_INFO;
        case LogLevel::Debug: return SD_DEBUG;
    }
    return SD_INFO;
}

}  // namespace

void set_log_level(LogLevel max_level) { g_max_level = max_level; }

void log_line(LogLevel level, std::string_view text) {
    if (static_cast<int>(level) > static_cast<int>(g_max_level)) return;
    // One write per line so lines from a crash or a restart never interleave mid-line.
    std::string line = prefix(level);
    line.append(text);
    line.push_back('\n');
    std::fwrite(line.data(), 1, line.size(), stderr);
    std::fflush(stderr);
}

}  // namespace magcald::service
