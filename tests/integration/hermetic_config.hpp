// Tests never read the machine's own config. Without --config, magcald reads
// service::default_config_path(): /etc/magcald/magcald.conf (where CI installs the package)
// unless MAGCALD_CONFIG names another file. Every magcald a test starts (run_magcald, the pty
// sessions, the daemon fixture, a shell command line) inherits this process's environment, so
// the fixtures set the variable here: before any test, a file that does not exist (the
// built-in defaults); in a CliTest, the file "magcald.conf" in the test's own directory (none
// until the test writes one).
#pragma once

#include "magcald/service/config.hpp"

#include <cstdlib>
#include <string>

namespace magcald::test {

inline void use_default_config(const std::string& path) {
    ::setenv(service::kConfigEnvironmentVariable, path.c_str(), 1);
}

// What the fixtures point at between tests: a path under a directory that does not exist.
inline std::string absent_default_config() { return "/nonexistent/magcald-tests/magcald.conf"; }

}  // namespace magcald::test
