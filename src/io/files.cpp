#include "magcald/io/files.hpp"

#include "magcald/core/error.hpp"
#include "magcald/sys/unique_fd.hpp"

#include <fmt/core.h>

#include <dirent.h>
#include <fcntl.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/statfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <string_view>
#include <vector>

namespace magcald::io {
namespace {

// The errno rides along: a caller tells a permission problem from a place that holds no file.
[[noreturn]] void fail(std::string_view action, const std::string& path, int error_number) {
    throw Error(fmt::format("cannot {} {}: {}", action, path, std::strerror(error_number)), error_number);
}

std::string directory_of(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    if (slash == std::string::npos) return ".";
    if (slash == 0) return "/";
    return path.substr(0, slash);
}

std::string basename_of(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

void write_all(int fd, std::string_view content, const std::string& temp_path) {
    while (!content.empty()) {
        const ssize_t written = ::write(fd, content.data(), content.size());
        if (written < 0) {
            if (errno == EINTR) continue;
            fail("write", temp_path, errno);
        }
        content.remove_prefix(static_cast<std::size_t>(written));
    }
}

// Makes the rename itself durable: the directory entry lives in the directory.
void sync_directory(const std::string& directory) {
    const sys::UniqueFd dir(::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (!dir) fail("open directory", directory, errno);
    if (::fsync(dir.get()) != 0) fail("fsync directory", directory, errno);
}

// An atomic replace puts a new regular file at the path: refuse a path that is something else.
void refuse_special(const std::string& path) {
    struct stat info {};
    if (::lstat(path.c_str(), &info) != 0) return;  // nothing there yet (or unreadable: open will say)
    if (S_ISLNK(info.st_mode))
        throw Error(fmt::format("cannot write {}: it is a symbolic link; name the file it points to instead", path));
    if (!S_ISREG(info.st_mode))
        throw Error(fmt::format("cannot write {}: it is not a regular file (a device, a pipe or a directory)", path));
}

// Temp files of this name that a killed writer left behind: ".NAME." and six characters,
// older than a minute (a live writer holds its temp file for milliseconds).
void remove_stale_temp_files(const std::string& directory, const std::string& name) {
    DIR* dir = ::opendir(directory.c_str());
    if (!dir) return;
    const std::string prefix = "." + name + ".";
    const auto now = std::time(nullptr);
    while (const dirent* entry = ::readdir(dir)) {
        const std::string_view file = entry->d_name;
        if (file.size() != prefix.size() + 6 || !file.starts_with(prefix)) continue;
        const std::string full = directory + "/" + std::string(file);
        struct stat info {};
        if (::lstat(full.c_str(), &info) == 0 && S_ISREG(info.st_mode) && now - info.st_mtime > 60)
            ::unlink(full.c_str());
    }
    ::closedir(dir);
}

// Removes the temp file unless told the rename went through.
class TempFileGuard {
public:
    explicit TempFileGuard(std::string path) : path_(std::move(path)) {}
    ~TempFileGuard() {
        if (!path_.empty()) ::unlink(path_.c_str());
    }
    TempFileGuard(const TempFileGuard&) = delete;
    TempFileGuard& operator=(const TempFileGuard&) = delete;
    void release() { path_.clear(); }

private:
    std::string path_;
};

}  // namespace

std::string_view file_kind(unsigned mode) {
    if (S_ISREG(mode)) return "a regular file";
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    return "a special file";
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
    // O_NONBLOCK: opening a FIFO for reading blocks until a writer comes (and a device's open
    // may wait too), which in the daemon would stall the event loop. Only regular files are
    // read, so the kind is checked on the descriptor (no race with a rename) before reading.
    const sys::UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
    if (!fd) fail("open", path, errno);
    struct stat info {};
    if (::fstat(fd.get(), &info) != 0) fail("stat", path, errno);
    if (!S_ISREG(info.st_mode)) throw Error(fmt::format("{} is {}, not a regular file", path, file_kind(info.st_mode)));
    const int flags = ::fcntl(fd.get(), F_GETFL);
    if (flags < 0 || ::fcntl(fd.get(), F_SETFL, flags & ~O_NONBLOCK) != 0) fail("clear O_NONBLOCK on", path, errno);
    std::string content;
    std::vector<char> buffer(64 * 1024);
    for (;;) {
        const ssize_t got = ::read(fd.get(), buffer.data(), buffer.size());
        if (got < 0) {
            if (errno == EINTR) continue;
            fail("read", path, errno);
        }
        if (got == 0) return content;
        content.append(buffer.data(), static_cast<std::size_t>(got));
        if (content.size() > max_bytes)
            throw Error(fmt::format("{} is larger than {} bytes: not a file magcald reads (wrong path?)", path,
                                    max_bytes));
    }
}

WriteResult write_file_atomically(const std::string& path, const std::string& content, unsigned mode) {
    refuse_special(path);
    const std::string directory = directory_of(path);
    remove_stale_temp_files(directory, basename_of(path));
    std::string temp_path = fmt::format("{}/.{}.XXXXXX", directory, basename_of(path));
    sys::UniqueFd fd(::mkostemp(temp_path.data(), O_CLOEXEC));
    if (!fd) fail("create a temporary file for", path, errno);
    TempFileGuard guard(temp_path);

    write_all(fd.get(), content, temp_path);
    if (::fchmod(fd.get(), static_cast<mode_t>(mode)) != 0) fail("set the mode of", temp_path, errno);
    if (::fsync(fd.get()) != 0) fail("fsync", temp_path, errno);
    if (fd.close_checked() != 0) fail("close", temp_path, errno);
    if (::rename(temp_path.c_str(), path.c_str()) != 0) {
        const int error_number = errno;
        throw Error(fmt::format("cannot replace {} (rename from {}): {}", path, temp_path, std::strerror(error_number)),
                    error_number);
    }
    guard.release();
    // The new content is in place from here on: a failure now is a warning, not an error
    // (reporting the write as failed would make a caller act on a file it did replace).
    try {
        sync_directory(directory);
    } catch (const Error& e) {
        return {fmt::format("{} was replaced, but it may not survive a crash right now: {}", path, e.what())};
    }
    return {};
}

void check_can_create_file_in(const std::string& directory) {
    // mkostemp creates with O_CREAT|O_EXCL under a name of its own: nothing there is touched.
    std::string probe = fmt::format("{}/.magcald-write-test.XXXXXX", directory);
    const sys::UniqueFd fd(::mkostemp(probe.data(), O_CLOEXEC));
    if (!fd) fail("create a file in", directory, errno);
    ::unlink(probe.c_str());
}

bool holds_ordinary_files(const std::string& directory) {
    struct statfs info {};
    if (::statfs(directory.c_str(), &info) != 0) return false;
    // The kernel's views (processes, devices, control groups, tracing): never a place for a file.
    switch (info.f_type) {
        case PROC_SUPER_MAGIC:
        case SYSFS_MAGIC:
        case CGROUP_SUPER_MAGIC:
        case CGROUP2_SUPER_MAGIC:
        case DEBUGFS_MAGIC:
        case TRACEFS_MAGIC:
        case SECURITYFS_MAGIC:
        case DEVPTS_SUPER_MAGIC:
        case BPF_FS_MAGIC:
        case PSTOREFS_MAGIC:
            return false;
        default:
            return true;
    }
}

}  // namespace magcald::io
