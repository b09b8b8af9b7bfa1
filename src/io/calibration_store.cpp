#include "magcald/io/calibration_store.hpp"

#include "magcald/core/calibration_file.hpp"
#include "magcald/io/files.hpp"

#include <sys/stat.h>

#include <optional>

namespace magcald::io {
namespace {

constexpr unsigned kCalibrationFileMode = 0644;

// The permission bits of an existing file, or nullopt when there is none.
std::optional<unsigned> existing_mode(const std::string& path) {
    struct stat info {};
    if (::stat(path.c_str(), &info) != 0) return std::nullopt;
    return static_cast<unsigned>(info.st_mode & 07777);
}

}  // namespace

Calibration load_calibration(const std::string& path) {
    return parse_calibration(read_file(path, kMaxConfigBytes), path);
}

WriteResult save_calibration(const std::string& path, const Calibration& cal, bool keep_backup,
                             std::string_view writer) {
    // Read the text back before touching the disk: a calibration that would not load again
    // (a singular matrix, an unknown method) is refused and the old file stays.
    const std::string text = format_calibration(cal, writer);
    parse_calibration(text, path + " (about to be written)");
    const std::optional<unsigned> old_mode = existing_mode(path);
    WriteResult backup;
    if (keep_backup && old_mode) backup = write_file_atomically(path + ".bak", read_file(path, kMaxConfigBytes), *old_mode);
    const WriteResult written = write_file_atomically(path, text, old_mode.value_or(kCalibrationFileMode));
    return written.warning.empty() ? backup : written;
}

}  // namespace magcald::io
