#include "magcald/io/device_opener.hpp"

#include "magcald/i2c/linux_device.hpp"
#include "magcald/io/demo_sim.hpp"

#include <cerrno>

namespace magcald::io {

std::unique_ptr<i2c::Device> open_i2c_device(const std::string& path, std::uint8_t address) {
    if (path != "sim") return std::make_unique<i2c::LinuxDevice>(path, address);
    auto sim = make_demo_sim(demo_options_from_environment());
    if (address != sim::SimHmc5883l::kAddress) sim->unplug(EREMOTEIO);  // nothing answers there
    return sim;
}

}  // namespace magcald::io
