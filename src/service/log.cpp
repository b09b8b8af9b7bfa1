#include "magcald/service/log.hpp"

#include <systemd/sd-daemon.h>

#include "magcald/service/callback_guard.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstring>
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
    // A log that cannot be written has nowhere to report that: the daemon carries on (with
    // SIGPIPE ignored, a closed stderr is only a failed write here).
    (void)std::fwrite(line.data(), 1, line.size(), stderr);
    (void)std::fflush(stderr);
}

void log_callback_failure(const char* where, const char* why) noexcept {
    // A fixed buffer and one write(2): nothing here allocates or throws.
    char line[512];
    const int n = std::snprintf(line, sizeof line, "%s%s failed: %s (the daemon goes on)\n", SD_ERR, where, why);
    if (n > 0) {
        const auto size = static_cast<std::size_t>(n) < sizeof line ? static_cast<std::size_t>(n) : sizeof line - 1;
        [[maybe_unused]] const ssize_t written = ::write(STDERR_FILENO, line, size);
    }
}

}  // namespace magcald::service
