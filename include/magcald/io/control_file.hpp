// Reads a command file or FIFO incrementally, never blocking: the simulator's control channel
// (MAGCALD_SIM_CONTROL) as tests and demos write it.
#pragma once

#include "magcald/sys/unique_fd.hpp"

#include <string>
#include <vector>

namespace magcald::io {

class ControlFile {
public:
    // A file that does not exist yet is looked for again on the next poll.
    explicit ControlFile(std::string path);

    // The complete lines that arrived since the last poll.
    std::vector<std::string> poll();
    const std::string& path() const { return path_; }

private:
    std::string path_;
    sys::UniqueFd fd_;
    std::string partial_;
};

}  // namespace magcald::io
