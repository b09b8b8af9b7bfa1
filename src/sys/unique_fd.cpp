#include "magcald/sys/unique_fd.hpp"

#include <unistd.h>

namespace magcald::sys {

void UniqueFd::reset(int fd) {
    // close() is not retried on EINTR: on Linux the descriptor is gone either way.
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
}

int UniqueFd::close_checked() {
    if (fd_ < 0) return 0;
    return ::close(release());
}

}  // namespace magcald::sys
