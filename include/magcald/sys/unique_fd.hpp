// The one owner of a POSIX file descriptor in magcald: closes it exactly once (move-only).
#pragma once

#include <utility>

namespace magcald::sys {

class UniqueFd {
public:
    UniqueFd() = default;
    explicit UniqueFd(int fd) : fd_(fd) {}
    UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
    UniqueFd& operator=(UniqueFd&& other) noexcept {
        if (this != &other) reset(other.release());
        return *this;
    }
    UniqueFd(const UniqueFd&) = delete;
    UniqueFd& operator=(const UniqueFd&) = delete;
    ~UniqueFd() { reset(); }

    int get() const { return fd_; }
    bool valid() const { return fd_ >= 0; }
    explicit operator bool() const { return valid(); }
    // Gives up ownership without closing.
    int release() { return std::exchange(fd_, -1); }
    // Closes the current descriptor (if any) and owns `fd`.
    void reset(int fd = -1);
    // Closes now and returns close()'s own result (0, or -1 with errno set): a delayed write
    // error can surface only here, so writers of files that matter check it.
    int close_checked();

private:
    int fd_ = -1;
};

}  // namespace magcald::sys
