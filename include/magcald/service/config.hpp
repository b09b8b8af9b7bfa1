// The daemon's configuration file, /etc/magcald/magcald.conf (documented sample in conf/).
//   [Sensor]  Device= Address= Chip= Gain= Averaging= SampleRate= MountRotation=
//   [Compass] Declination=
//   [Service] SignalRate= CalibrationPath=
// Every key is optional; a missing key keeps its default. Unknown sections or keys,
// duplicate keys and bad values are errors naming the file, the line and the key.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>

namespace magcald::service {

struct DaemonConfig {
    std::string device = "/dev/i2c-1";   // i2c-dev node, or "sim" for the simulated HMC5883L
    std::uint8_t address = 0x1E;         // 7-bit I2C address
    std::string chip = "HMC5883L";       // the chip expected at the address
    double gain_lsb_per_gauss = 1090.0;  // one of the chip's eight gain settings
    int averaging = 8;                   // samples averaged on the chip per output: 1 2 4 8
    double sample_rate_hz = 15.0;        // how often the daemon reads a sample, (0, 75]
    // Sensor frame to body frame, degrees: body = Rz(yaw) Ry(pitch) Rx(roll) sensor.
    Eigen::Vector3d mount_rotation_deg = Eigen::Vector3d::Zero();  // roll pitch yaw
    double declination_deg = 0.0;        // east positive, [-180, 180]
    double signal_rate_hz = 10.0;        // max PropertiesChanged signals per second, [0.1, 1000]
    std::string calibration_path;        // default: default_calibration_path()

    Eigen::Matrix3d mount_matrix() const;  // the rotation MountRotation= describes
};

std::string default_config_path();       // <sysconfdir>/magcald/magcald.conf
std::string default_calibration_path();  // <localstatedir>/lib/magcald/calibration.conf

// Pure: text in, config out. Throws ParseError "SOURCE:LINE: Key=value: why".
DaemonConfig parse_config(std::string_view text, std::string_view source_name);

// Reads and parses PATH. With missing_ok, a file that does not exist gives the defaults
// (the daemon runs without any config file); any other failure throws naming the path.
DaemonConfig load_config(const std::string& path, bool missing_ok);

// The chip's gain settings in LSB/gauss, GN code 0..7 (HMC5883L datasheet table 9).
std::uint8_t gain_code_for(double gain_lsb_per_gauss);

}  // namespace magcald::service
