// Loading and saving calibration files on disk.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/io/files.hpp"

#include <string>

namespace magcald::io {

// read_file + parse_calibration; throws ParseError / Error naming the path.
Calibration load_calibration(const std::string& path);

// format_calibration + write_file_atomically. The text is parsed back first, so a calibration
// that would not load again (ParseError) is refused and nothing on disk changes. An existing
// file keeps its permission bits (new files: 0644). With keep_backup, an existing file is
// first copied to PATH.bak (atomically too) so the previous calibration is never lost.
// Returns the warning of a write that happened but may not be durable yet (see WriteResult).
// `writer` names the writer in the file's header (format_calibration).
WriteResult save_calibration(const std::string& path, const Calibration& cal, bool keep_backup = false,
                             std::string_view writer = "`magcald fit`");

}  // namespace magcald::io
