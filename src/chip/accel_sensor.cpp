#include "magcald/chip/accel_sensor.hpp"

#include "magcald/chip/probe_read.hpp"

#include <fmt/format.h>

#include <cerrno>

namespace magcald::chip {
namespace {

// Nothing acknowledged, or the adapter has no device there at all.
bool nothing_there(int error_number) { return nothing_acknowledged(error_number) || error_number == ENODEV; }

void note(AccelSearch& search, std::uint8_t address, const std::string& what) {
    search.tried += fmt::format("{}{:#04x}: {}", search.tried.empty() ? "" : "; ", address, what);
}

}  // namespace

AccelSensor::AccelSensor(std::unique_ptr<i2c::Device> device, std::unique_ptr<Accelerometer> chip)
    : device_(std::move(device)), chip_(std::move(chip)) {}

AccelSensor::~AccelSensor() = default;

std::optional<AccelSensor> AccelSensor::find(const DeviceOpener& open, const AccelChoice& choice, AccelSearch* search) {
    AccelSearch found;
    std::optional<AccelSensor> sensor = find_noting(open, choice, found);
    if (search) *search = std::move(found);
    return sensor;
}

std::optional<AccelSensor> AccelSensor::find_noting(const DeviceOpener& open, const AccelChoice& choice,
                                                    AccelSearch& found) {
    for (const auto& [model, address] : accel_probe_order(choice)) {
        try {
            std::unique_ptr<i2c::Device> device = open(address);
            std::string why_not;
            if (std::unique_ptr<Accelerometer> chip = probe_accelerometer(model, *device, address, &why_not))
                return AccelSensor(std::move(device), std::move(chip));
            found.all_silent = false;
            note(found, address, why_not);
        } catch (const i2c::BusError& e) {
            if (e.error_number() == ENOENT) throw;  // no bus at all: the same at every address
            if (!nothing_there(e.error_number())) found.all_silent = false;
            note(found, address, nothing_there(e.error_number()) ? std::string("nothing answered") : std::string(e.what()));
        }
    }
    return std::nullopt;
}

std::string open_mpu_bypass(const DeviceOpener& open, const AccelChoice& choice) {
    // The bypass is the magnetometer's way onto the bus, whatever accelerometer is wanted: an
    // MPU is looked for at its own addresses even with Chip=none or an ADXL345 (a GY-87 used
    // as a plain compass), at the configured address when that names an MPU.
    const bool mpu_address_given = choice.address && choice.mode != AccelChoice::Mode::None &&
                                   (!choice.model || *choice.model != AccelModel::Adxl345);
    AccelChoice mpus{.mode = AccelChoice::Mode::Fixed, .model = AccelModel::Mpu6050,
                     .address = mpu_address_given ? choice.address : std::nullopt};
    for (const auto& [model, address] : accel_probe_order(mpus)) {
        try {
            std::unique_ptr<i2c::Device> device = open(address);
            std::string why_not;
            const std::unique_ptr<Accelerometer> chip = probe_accelerometer(model, *device, address, &why_not);
            if (!chip) continue;
            enable_mpu_bypass(*device);
            return fmt::format("the I2C bypass of the {} at {:#04x} is on (on GY-86 and GY-87 boards the magnetometer "
                               "answers only then)",
                               accel_name(chip->model()), address);
        } catch (const i2c::BusError& e) {
            if (nothing_there(e.error_number()) || e.error_number() == ENOENT) continue;
            return fmt::format("cannot open the I2C bypass of the MPU at {:#04x}: {}", address, e.what());
        }
        // Any other error (a simulated device's name that names no board) is the device's, not
        // the bypass's: the magnetometer's open would fail the same way, so it is told once, there.
    }
    return {};
}

std::string describe_accel_choice(const AccelChoice& choice) {
    switch (choice.mode) {
        case AccelChoice::Mode::None: return "none";
        case AccelChoice::Mode::Auto:
            return choice.address ? fmt::format("auto at {:#04x}", *choice.address) : std::string("auto");
        case AccelChoice::Mode::Fixed: break;
    }
    std::string text = choice.model ? std::string(accel_name(*choice.model)) : std::string("auto");
    if (choice.address) text += fmt::format(" at {:#04x}", *choice.address);
    return text;
}

}  // namespace magcald::chip
