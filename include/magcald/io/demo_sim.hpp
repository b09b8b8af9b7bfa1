// The demo simulator behind `--device sim`: a seeded random imperfect sensor in a simulated
// HMC5883L, steered by a control file. It lives with the other edges (it reads the
// environment and a file); the simulated chip itself is in src/sim/.
//
// Environment (open_i2c_device("sim", ...) and the LD_PRELOAD library read it):
//   MAGCALD_SIM_CHIP      hmc5883l (default) or qmc5883l: the chip the LD_PRELOAD emulation's
//                         board carries at start (`--device sim:qmc5883l` does this directly)
//   MAGCALD_SIM_BOARD     gy271 (default: the magnetometer alone), gy87 (an MPU6050 at 0x68 with the
//                         magnetometer behind its I2C bypass) or gy85 (an ADXL345 at 0x53 beside the
//                         magnetometer): the board the LD_PRELOAD emulation starts with, carrying
//                         MAGCALD_SIM_CHIP's magnetometer (`--device sim:gy87` does this directly)
//   MAGCALD_SIM_SEED      the random sensor's seed (default 1); the accelerometer's errors are
//                         drawn from a second generator seeded from it, so the magnetometer's
//                         draws are the same with or without an accelerometer
//   MAGCALD_SIM_SENSOR    the sizes of the random sensor's errors, as comma-separated KEY=VALUE
//                         pairs overriding RandomSensorSpec's defaults, e.g. "gain_mismatch=0,
//                         soft_iron=0" for matched axis gains and no soft iron. Keys (all >= 0):
//                         gain_mismatch, soft_iron (fractions), nonorthogonality_deg,
//                         mount_error_deg, offset_counts, noise_counts. The seed draws the same
//                         directions and signs whatever the sizes, so a size of 0 removes that
//                         error and leaves the others as they were.
//   MAGCALD_SIM_CONTROL   a file or FIFO of commands, read incrementally without blocking; new
//                         complete lines are applied before each transaction
//   MAGCALD_SIM_SPEED     how many times faster than the wall clock the simulated chip's time
//                         runs (1 to 50, default 1). For `calibrate` on the simulator (tests use
//                         10): its waits for the next reading are cut by the same factor
//                         (demo_sleeper), so it sees the same readings per simulated second,
//                         only sooner. The daemon keeps its SampleRate in wall time: there it
//                         would only make the simulated brick move faster between samples.
#pragma once

#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_board.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace magcald::io {

struct DemoOptions {
    std::uint64_t seed = 1;
    sim::RandomSensorSpec sensor;  // the sizes of the random sensor's errors
    double spin_deg_per_s = 6.0;
    sim::WorldField field{50.0, 65.0};
    std::optional<std::string> control_path;
    sim::SimHmc5883l::Clock clock;  // empty: steady_clock, run time_scale times faster
    double time_scale = 1.0;
};
inline constexpr double kMaxSimTimeScale = 50.0;
// Seed from MAGCALD_SIM_SEED, error sizes from MAGCALD_SIM_SENSOR, the control file from
// MAGCALD_SIM_CONTROL and the time scale from MAGCALD_SIM_SPEED. A seed that is not a number, a
// MAGCALD_SIM_SENSOR with an unknown key or a value that is not a number >= 0, or a speed
// outside 1..kMaxSimTimeScale throws ParseError naming the variable and the key.
DemoOptions demo_options_from_environment();

// A clock that runs `time_scale` times faster than steady_clock from the moment it is made
// (monotonic, shared by whoever holds it); empty for a scale of 1 (the chips' own default).
sim::SimHmc5883l::Clock scaled_steady_clock(double time_scale);

// What a driver's wait for the chip's next reading becomes on a simulator whose time runs
// `time_scale` times faster: the wait divided by it. Empty (the driver's own real sleep) at 1.
using Sleeper = std::function<void(std::chrono::microseconds)>;
Sleeper scaled_sleeper(double time_scale);

// The demo: a seeded random imperfect sensor (random_sensor with options.sensor) in the given
// field, level, turning at spin_deg_per_s; the control file (if any) applied before each
// transaction (bad lines are reported on stderr and skipped).
std::unique_ptr<sim::SimHmc5883l> make_demo_sim(const DemoOptions& options);

// The same demo on a board that carries `chip` (sim::SimBoard): the control file's `chip`
// command swaps it while running.
std::shared_ptr<sim::SimBoard> make_demo_board(const DemoOptions& options, ChipModel chip);
// The same on a board as `spec` says (sim::simulated_board), its accelerometer's errors drawn
// by sim::random_accel_errors (MPU6050-like sizes) from the seed's second generator.
std::shared_ptr<sim::SimBoard> make_demo_board(const DemoOptions& options, const sim::BoardSpec& spec);
// The accelerometer's sensor of the demo with `seed`: the errors, the noise's own seed.
sim::AccelSensorModel demo_accel_sensor(std::uint64_t seed);

}  // namespace magcald::io
