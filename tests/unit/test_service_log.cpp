// The daemon's log lines, byte for byte as journald reads them from stderr.
#include "magcald/service/log.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>

namespace magcald::service {
namespace {

// What `write_lines` sent to stderr, read back from a temporary file put in its place.
std::string stderr_of(const std::function<void()>& write_lines) {
    std::fflush(stderr);
    const int saved = ::dup(STDERR_FILENO);
    std::FILE* file = std::tmpfile();
    if (saved < 0 || file == nullptr) throw std::runtime_error("cannot redirect stderr");
    ::dup2(::fileno(file), STDERR_FILENO);
    write_lines();
    std::fflush(stderr);
    ::dup2(saved, STDERR_FILENO);
    ::close(saved);
    std::string text;
    std::rewind(file);
    for (int c; (c = std::fgetc(file)) != EOF;) text.push_back(static_cast<char>(c));
    std::fclose(file);
    return text;
}

TEST(ServiceLog, EachLineIsItsPriorityPrefixAndTheTextAndNothingMore) {
    set_log_level(LogLevel::Info);  // the default
    const std::string text = stderr_of([] {
        log(LogLevel::Error, "calibration not applied: {}", "bad offset");
        log(LogLevel::Notice, "sensor on sim is back after {} failures", 3);
        log_line(LogLevel::Info, "");
    });
    EXPECT_EQ(text, "<3>calibration not applied: bad offset\n<5>sensor on sim is back after 3 failures\n<6>\n");
}

TEST(ServiceLog, LinesAboveTheMaximumLevelAreDropped) {
    set_log_level(LogLevel::Info);  // the default
    const std::string text = stderr_of([] {
        log_line(LogLevel::Debug, "dropped at the default level");
        set_log_level(LogLevel::Debug);
        log_line(LogLevel::Debug, "kept with --verbose");
        set_log_level(LogLevel::Warning);
        log_line(LogLevel::Notice, "dropped below Warning");
        log_line(LogLevel::Warning, "kept");
        set_log_level(LogLevel::Info);
    });
    EXPECT_EQ(text, "<7>kept with --verbose\n<4>kept\n");
}

}  // namespace
}  // namespace magcald::service
