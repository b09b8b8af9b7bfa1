#include "magcald/io/control_file.hpp"

#include <fcntl.h>
#include <unistd.h>

namespace magcald::io {

ControlFile::ControlFile(std::string path) : path_(std::move(path)) {}

std::vector<std::string> ControlFile::poll() {
    if (!fd_) fd_.reset(::open(path_.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
    std::vector<std::string> lines;
    if (!fd_) return lines;
    char buffer[4096];
    for (;;) {
        const ssize_t n = ::read(fd_.get(), buffer, sizeof buffer);
        if (n <= 0) break;  // 0: nothing new (end of file, or a FIFO without writers); -1: EAGAIN
        partial_.append(buffer, static_cast<std::size_t>(n));
    }
    for (auto newline = partial_.find('\n'); newline != std::string::npos; newline = partial_.find('\n')) {
        lines.push_back(partial_.substr(0, newline));
        partial_.erase(0, newline + 1);
    }
    return lines;
}

}  // namespace magcald::io
