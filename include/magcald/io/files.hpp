// File I/O at the edges: whole-file reads with a size limit and atomic writes of files that
// matter.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace magcald::io {

// Size limits of the files magcald reads: each is far above any real file of its kind, and
// keeps a wrong path (/dev/zero, a 100 MB file) from growing the process or stalling it.
inline constexpr std::size_t kMaxConfigBytes = 1 << 20;        // config and calibration files
inline constexpr std::size_t kMaxSampleCsvBytes = 64u << 20;   // recordings
inline constexpr std::size_t kMaxFileBytes = 16u << 20;        // anything else

// Reads a whole regular file of at most `max_bytes`; throws magcald::Error naming the path and
// errno on failure, or the limit when the file is larger. Anything but a regular file (a FIFO,
// a socket, a device, a directory) is refused at once, its kind named ("PATH is a FIFO, not a
// regular file"): the open never blocks waiting for a FIFO's writer.
std::string read_file(const std::string& path, std::size_t max_bytes = kMaxFileBytes);

// What a stat mode is, in words: "a regular file", "a FIFO", "a directory", "a socket",
// "a character device", "a block device".
std::string_view file_kind(unsigned mode);

// What an atomic write leaves to say: empty when the new content is in place and durable;
// otherwise the words of a problem that came after the rename (the new content is in place,
// but a crash right now might lose the rename), for the caller to warn about.
struct WriteResult {
    std::string warning;
};

// Writes via a temp file in the same directory (".NAME.XXXXXX"): write all, fchmod, fsync,
// rename, fsync of the directory. Either the old content or the new one is there afterwards,
// never a mix, and no temp file is left behind on failure; temp files of earlier writers
// that were killed (older than a minute) are removed first. `mode` applies to the new file.
// A path that is a symbolic link or not a regular file is refused (an atomic replace would
// turn the link or device into a plain file). Throws magcald::Error "cannot <action> <path>:
// <strerror>" for failures up to the rename.
WriteResult write_file_atomically(const std::string& path, const std::string& content, unsigned mode = 0644);

// Whether a new file can be made in `directory`: creates one of a unique name there (O_CREAT |
// O_EXCL) and removes it at once. Throws magcald::Error "cannot create a file in DIR:
// <strerror>" carrying the errno when it cannot.
void check_can_create_file_in(const std::string& directory);

// Whether `directory` is on a file system that holds files (not one of the kernel's views:
// /proc, /sys, control groups, debugfs and the like, where even root creates none).
bool holds_ordinary_files(const std::string& directory);

}  // namespace magcald::io
