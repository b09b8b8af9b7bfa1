// Which accelerometer made a set of readings: a value the pure core can carry (in a
// calibration, in a sample) without the chips' registers, which the drivers in src/chip/ own.
// MPU6500 and MPU9250 share the MPU6050's accelerometer registers and are told apart by their
// WHO_AM_I only (0x70, 0x71; the MPU6050 reads 0x68).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace magcald {

enum class AccelModel { Mpu6050, Mpu6500, Mpu9250, Adxl345 };

// "MPU6050", "MPU6500", "MPU9250", "ADXL345": the spelling of config files, calibration
// files and the D-Bus AccelerometerChip property.
std::string_view accel_name(AccelModel model);
// Case-insensitive; nullopt for an unknown name.
std::optional<AccelModel> parse_accel_name(std::string_view text);
// "MPU6050, MPU6500, MPU9250, ADXL345", for messages.
std::string known_accel_names();
// Whether two models share one register map and one calibration (the MPU family does).
bool same_accel_family(AccelModel a, AccelModel b);

}  // namespace magcald
