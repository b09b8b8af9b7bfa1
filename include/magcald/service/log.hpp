// Daemon logging to stderr with sd-daemon priority prefixes (<3> error, <4> warning,
// <5> notice, <6> info, <7> debug) so journald files every line at its priority.
#pragma once

#include <fmt/core.h>

#include <string_view>

namespace magcald::service {

enum class LogLevel { Error = 3, Warning = 4, Notice = 5, Info = 6, Debug = 7 };

// Lines above this level are dropped (default Info; --verbose makes it Debug).
void set_log_level(LogLevel max_level);
void log_line(LogLevel level, std::string_view text);

template <typename... Args>
void log(LogLevel level, fmt::format_string<Args...> format, Args&&... args) {
    log_line(level, fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace magcald::service
