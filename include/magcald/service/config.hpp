// The daemon's configuration file, /etc/magcald/magcald.conf (documented sample in conf/).
//   [Sensor]  Device= Address= Chip= Gain= Averaging= SampleRate= MountRotation=
//   [Compass] Declination= DisturbanceThreshold= InclinationThreshold= DisturbanceHoldSec=
//   [Location] Latitude= Longitude= AltitudeKm= Model=
//   [Accelerometer] Chip= Address= MountRotation= Range= Filter= TiltHoldSec=
//   [Service] SignalRate= CalibrationPath=
//   [Nmea] Sentences= Talker= Rate= Udp= Tcp= MaxClients=
// Every key is optional; a missing key keeps its default. Unknown sections or keys,
// duplicate keys and bad values are errors naming the file, the line and the key.
#pragma once

#include "magcald/chip/accelerometer.hpp"
#include "magcald/chip/imu.hpp"
#include "magcald/chip/magnetometer.hpp"
#include "magcald/chip/probe.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/core/disturbance.hpp"
#include "magcald/core/nmea.hpp"
#include "magcald/core/wmm.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace magcald::service {

// A numeric IP address and a port, as [Nmea] Udp= and Tcp= give them ("192.168.1.255:10110",
// "[::1]:10110"). Resolved by nobody: a name would make the daemon wait on DNS.
struct IpEndpoint {
    std::string address;  // numeric IPv4 or IPv6, without brackets
    std::uint16_t port = 0;
    bool operator==(const IpEndpoint&) const = default;
};

inline constexpr std::uint16_t kNmeaPort = 10110;  // the port NMEA over IP uses (ShipModul, OpenCPN, Signal K)
inline constexpr int kMaxNmeaClientsLimit = 64;

// [Nmea]: NMEA 0183 heading sentences over UDP and TCP (nmea_output.hpp), off until Udp= or
// Tcp= names where they go.
struct NmeaConfig {
    std::vector<NmeaSentence> sentences{NmeaSentence::Hdg, NmeaSentence::Hdt, NmeaSentence::Rot, NmeaSentence::Xdr};
    std::string talker = "HC";                // the heading compass; gpsd 3.22 drops HE, AP and HN
    double rate_hz = 10.0;                    // sentence sets a second, [0.1, 50]
    std::optional<IpEndpoint> udp;            // datagrams to (unicast or broadcast)
    std::optional<IpEndpoint> tcp;            // a server listening on (127.0.0.1 unless an address is given)
    int max_clients = 8;                      // TCP clients at once, [1, kMaxNmeaClientsLimit]
    bool enabled() const { return udp.has_value() || tcp.has_value(); }
    bool operator==(const NmeaConfig&) const = default;
};

struct DaemonConfig {
    std::string device = "/dev/i2c-1";   // i2c-dev node, or "sim" / "sim:hmc5883l" / "sim:qmc5883l"
    std::optional<std::uint8_t> address; // 7-bit I2C address; nullopt: the chip's own
    std::optional<ChipModel> chip;       // nullopt: Chip=auto (probe 0x1e, then 0x0d)
    std::optional<double> gain_lsb_per_gauss;  // nullopt: the chip's default
    std::optional<int> averaging;        // HMC5883L only
    std::optional<int> oversampling;     // QMC5883L only
    double sample_rate_hz = 15.0;        // how often the daemon reads a sample, [0.1, 200] and the chip's limit
    // Sensor frame to body frame, degrees: body = Rz(yaw) Ry(pitch) Rx(roll) sensor.
    Eigen::Vector3d mount_rotation_deg = Eigen::Vector3d::Zero();  // roll pitch yaw
    double declination_deg = 0.0;        // east positive, [-180, 180]; unused when declination_auto
    // Declination=auto: from the World Magnetic Model for today at `location`. The default when
    // a location is set; refused without one.
    bool declination_auto = false;
    // [Location]: where the sensor is (Latitude and Longitude together; AltitudeKm default 0).
    std::optional<GeodeticPosition> location;
    std::string wmm_model_path;          // [Location] Model=: the coefficient file; empty: the default lookup
    // [Compass] DisturbanceThreshold= (percent, infinity = off), InclinationThreshold= (degrees;
    // nullopt: the one matching the strength limit; infinity = off), DisturbanceHoldSec=.
    double disturbance_percent = kDefaultDisturbancePercent;
    std::optional<double> inclination_limit_deg;
    double disturbance_hold_sec = 1.0;
    double signal_rate_hz = 10.0;        // max PropertiesChanged signals per second, [0.1, 1000]
    // Declination= gave a number (a declination the user knows), or auto: the true heading is
    // then known, and the NMEA output sends HDT and the variation in HDG.
    bool declination_given = false;
    NmeaConfig nmea;
    std::string calibration_path;        // default: default_calibration_path()

    // [Accelerometer]: Chip=auto (the default: probe, run without one when nothing answers),
    // none, or a chip (MPU6050, MPU6500, MPU9250, ADXL345); Address= narrows the probe.
    chip::AccelChoice accel_choice;
    // Accelerometer frame to magnetometer frame, degrees (roll pitch yaw, as [Sensor]
    // MountRotation=), for an uncalibrated accelerometer: `magcald calibrate` measures it.
    Eigen::Vector3d accel_mount_rotation_deg = Eigen::Vector3d::Zero();
    int accel_range_g = 2;                  // Range= 2 4 8 16
    std::optional<double> accel_filter_hz;  // Filter= low-pass bandwidth, Hz; nullopt: the driver's
    double tilt_hold_sec = 2.0;             // TiltHoldSec=: an accelerating body keeps its last steady tilt this long

    // [Gyroscope]: Enabled=auto (the default: the accelerometer's gyroscope, when it has one, is
    // fused with it and the magnetometer) or no (the accelerometer-only tilt compensation);
    // Range= 250 500 1000 2000 deg/s, Rate= 50..200 Hz (the chip's FIFO rate, which the
    // accelerometer then shares).
    bool gyro_enabled = true;
    chip::GyroSettings gyro;

    Eigen::Matrix3d mount_matrix() const;  // the rotation MountRotation= describes
    Eigen::Matrix3d accel_mount_matrix() const;
    chip::AccelSettings accel_settings() const;
    // The gyroscope's settings, nullopt with Enabled=no.
    std::optional<chip::GyroSettings> gyro_settings() const;
    // What the chip is set to for this config (continuous, fast enough for SampleRate); each
    // driver validates them (the allowed values depend on the chip).
    chip::MeasurementSettings measurement_settings() const;
    chip::ChipChoice chip_choice() const { return {chip, address}; }
    // The disturbance limits these keys describe.
    DisturbanceLimits disturbance_limits() const;
};

// The config read when no --config is given: the file MAGCALD_CONFIG names when it is set and
// not empty (the tests point it at their own, so they never read the machine's config), else
// <sysconfdir>/magcald/magcald.conf. Missing is fine there either way.
inline constexpr const char* kConfigEnvironmentVariable = "MAGCALD_CONFIG";
std::string default_config_path();
std::string default_calibration_path();  // MAGCALD_STATE_DIR/calibration.conf: /var/lib/magcald, systemd's StateDirectory

// Pure: text in, config out. Throws ParseError "SOURCE:LINE: [Section] Key=value: why".
DaemonConfig parse_config(std::string_view text, std::string_view source_name);

// Reads and parses PATH. With missing_ok, a file that does not exist gives the defaults
// (the daemon runs without any config file); any other failure throws naming the path.
DaemonConfig load_config(const std::string& path, bool missing_ok);

}  // namespace magcald::service
