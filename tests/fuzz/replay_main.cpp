// Replays a fuzz target's corpus without libFuzzer (any compiler): every file of the given
// directories (or the given files) is fed once to LLVMFuzzerTestOneInput, the same function
// the fuzzer drives. Part of ctest, so the seeds and every input that once found a bug keep
// passing. A run that finds no input fails: an empty corpus must not look green.
#include "fuzz_support.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> inputs_of(const std::vector<std::string>& args) {
    std::vector<fs::path> inputs;
    for (const std::string& arg : args) {
        if (fs::is_directory(arg)) {
            for (const fs::directory_entry& entry : fs::directory_iterator(arg))
                if (entry.is_regular_file()) inputs.push_back(entry.path());
        } else {
            inputs.emplace_back(arg);
        }
    }
    std::sort(inputs.begin(), inputs.end());
    return inputs;
}

}  // namespace

int main(int argc, char** argv) {
    const std::vector<fs::path> inputs = inputs_of(std::vector<std::string>(argv + 1, argv + argc));
    if (inputs.empty()) {
        std::cerr << "usage: " << argv[0] << " CORPUS_DIR|FILE...: no input found\n";
        return 1;
    }
    for (const fs::path& path : inputs) {
        std::ifstream file(path, std::ios::binary);
        if (!file) {
            std::cerr << "cannot read " << path << "\n";
            return 1;
        }
        const std::string bytes{std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
        std::cout << "replaying " << path.filename().string() << " (" << bytes.size() << " bytes)\n";
        LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    }
    std::cout << "replayed " << inputs.size() << " inputs: no crash, every invariant held\n";
    return 0;
}
