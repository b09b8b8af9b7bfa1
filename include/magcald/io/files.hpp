// File I/O at the edges: whole-file reads and atomic writes of files that matter.
#pragma once

#include <string>

namespace magcald::io {

// Reads a whole file; throws magcald::Error naming the path and errno on failure.
std::string read_file(const std::string& path);

// Writes via a temp file in the same directory (".NAME.XXXXXX", mkstemp), write all, fchmod,
// fsync, rename, fsync of the directory. Either the old content or the new one is there
// afterwards, never a mix, and no temp file is left behind on failure. `mode` applies to the
// new file. Throws magcald::Error "cannot <action> <path>: <strerror>".
void write_file_atomically(const std::string& path, const std::string& content, unsigned mode = 0644);


}  // namespace magcald::io
