// The D-Bus client side of `magcald calibrate`: is the daemon running, ReadRaw, SetCalibration.
#pragma once

#include "magcald/core/calibration.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/service/sd_handles.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace magcald::cli {

class DaemonClient {
public:
    // Connects to `bus` ("system", "session" or a D-Bus address) and checks whether
    // org.magcald.Magnetometer1 has an owner. nullopt when there is no such bus or nobody
    // owns the name (the daemon is not running): the caller then opens the sensor itself.
    static std::optional<DaemonClient> connect_if_running(const std::string& bus);

    DaemonClient(DaemonClient&&) noexcept;
    DaemonClient& operator=(DaemonClient&&) noexcept;
    ~DaemonClient();

    // ReadRaw(count): raw X Y Z counts, returned once `count` fresh samples are in.
    std::vector<std::array<std::int16_t, 3>> read_raw(std::uint32_t count);
    // SetCalibration(matrix row-major, offset uT, method): the daemon validates, stores
    // and applies it. Throws magcald::Error with the daemon's reason.
    void set_calibration(const Calibration& cal);
    // The Chip property: the chip the daemon found (nullopt before it found one).
    std::optional<ChipModel> chip();
    // The AccelerometerChip property: the accelerometer the daemon reads (nullopt: none, or not
    // found yet).
    std::optional<AccelModel> accel_chip();
    // The CalibrationPath property: the file the daemon reads and SetCalibration writes
    // (nullopt: a daemon from before the property).
    std::optional<std::string> calibration_path();
    // The Calibrated property: whether the daemon applies a calibration.
    bool calibrated();
    const std::string& bus_description() const { return bus_description_; }

private:
    DaemonClient(service::BusPtr bus, std::string description);
    service::BusPtr bus_;
    std::string bus_description_;
};

}  // namespace magcald::cli
