#include "magcald/io/device_opener.hpp"

#include "magcald/i2c/linux_device.hpp"
#include "magcald/io/demo_sim.hpp"
#include "magcald/sim/sim_board.hpp"

#include <map>

namespace magcald::io {

std::shared_ptr<sim::SimBoard> demo_board(const std::string& name, std::optional<double> spin_deg_per_s) {
    const std::optional<sim::BoardSpec> spec = sim::simulated_board(name);
    if (!spec) return nullptr;
    // One board per name for the whole process: every open (each address probed, each
    // re-open after a failure) sees the same chip, pose and control file position.
    static std::map<std::string, std::shared_ptr<sim::SimBoard>> boards;
    auto& board = boards[name];
    if (!board) {
        DemoOptions options = demo_options_from_environment();
        if (spin_deg_per_s) options.spin_deg_per_s = *spin_deg_per_s;
        board = make_demo_board(options, *spec);
    }
    return board;
}

Sleeper demo_sleeper(const std::string& name) {
    if (!sim::simulated_chip(name)) return {};
    return scaled_sleeper(demo_options_from_environment().time_scale);
}

std::unique_ptr<i2c::Device> open_i2c_device(const std::string& path, std::uint8_t address) {
    if (auto board = demo_board(path)) return board->open(address);
    return std::make_unique<i2c::LinuxDevice>(path, address);
}

}  // namespace magcald::io
