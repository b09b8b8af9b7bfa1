#include "magcald/chip/accelerometer.hpp"

#include "magcald/chip/adxl345/adxl345_accelerometer.hpp"
#include "magcald/chip/mpu6050/mpu6050_accelerometer.hpp"

namespace magcald::chip {
namespace {

bool is_mpu(AccelModel model) { return model != AccelModel::Adxl345; }

// A chip's own addresses, the usual first.
std::vector<std::uint8_t> addresses_of(AccelModel model) {
    if (is_mpu(model)) return {Mpu6050::kAddressLow, Mpu6050::kAddressHigh};
    return {Adxl345::kAddress, Adxl345::kAltAddress};
}

}  // namespace

std::vector<std::pair<AccelModel, std::uint8_t>> accel_probe_order(const AccelChoice& choice) {
    std::vector<std::pair<AccelModel, std::uint8_t>> order;
    if (choice.mode == AccelChoice::Mode::None) return order;
    for (AccelModel family : {AccelModel::Mpu6050, AccelModel::Adxl345}) {
        // A fixed MPU6500/9250 is probed as the family it belongs to (WHO_AM_I tells them apart).
        if (choice.mode == AccelChoice::Mode::Fixed && choice.model && !same_accel_family(*choice.model, family))
            continue;
        if (choice.address) {
            order.emplace_back(family, *choice.address);
            continue;
        }
        for (std::uint8_t address : addresses_of(family)) order.emplace_back(family, address);
    }
    return order;
}

std::unique_ptr<Accelerometer> probe_accelerometer(AccelModel family, i2c::Device& device, std::uint8_t address,
                                                   std::string* why_not) {
    if (is_mpu(family)) {
        if (auto driver = Mpu6050::probe(device))
            return std::make_unique<Mpu6050Accelerometer>(std::move(*driver), address);
        if (why_not) *why_not = Mpu6050::probe_error(device);
        return nullptr;
    }
    if (auto driver = Adxl345::probe(device))
        return std::make_unique<Adxl345Accelerometer>(std::move(*driver), address);
    if (why_not) *why_not = Adxl345::probe_error(device);
    return nullptr;
}

}  // namespace magcald::chip
