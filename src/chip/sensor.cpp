#include "magcald/chip/sensor.hpp"

#include "magcald/core/error.hpp"

namespace magcald::chip {

Sensor::Sensor(std::unique_ptr<i2c::Device> device, Hmc5883l driver)
    : device_(std::move(device)), driver_(std::move(driver)) {}

std::optional<Sensor> Sensor::probe(std::unique_ptr<i2c::Device>& device, std::string* why_not,
                                    Hmc5883l::Sleeper sleeper) {
    std::optional<Hmc5883l> driver = Hmc5883l::probe(*device, std::move(sleeper));
    if (!driver) {
        if (why_not) *why_not = Hmc5883l::probe_error(*device);
        return std::nullopt;
    }
    return Sensor(std::move(device), std::move(*driver));
}

Sensor Sensor::open(std::unique_ptr<i2c::Device> device, Hmc5883l::Sleeper sleeper) {
    std::string why_not;
    std::optional<Sensor> sensor = probe(device, &why_not, std::move(sleeper));
    if (!sensor) throw Error(why_not);
    return std::move(*sensor);
}

}  // namespace magcald::chip
