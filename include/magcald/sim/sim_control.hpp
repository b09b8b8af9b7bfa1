// A text control channel for the simulated HMC5883L, and the demo simulator behind "sim".
//
// Commands, one per line; blank lines and text after '#' are ignored; angles in degrees:
//   heading DEG          level body, x facing DEG clockwise from north (clears tilt, stops spin)
//   face AXIS [DEG]      AXIS (+x -x +y -y +z -z) up, turned DEG (default 0) about the vertical;
//                        keeps the tilt, stops the spin
//   tilt DX DY           tilts the surface DX about world x (north) and DY about world y (west)
//   spin RATE            turns about the (tilted) vertical at RATE deg/s from the current pose;
//                        0 stops and holds the pose reached
//   fault ERR N          fails the next N transactions with ERR: eio, enxio, eremoteio, etimedout,
//                        ebusy, eagain, or a number
//   unplug / replug      every transaction fails with ENXIO / the chip powers up again (defaults)
//   chip hmc5883l|qmc5883l   the ID registers read "H43", or what a QMC5883L holds at 0x0A..0x0C
//   id XX YY ZZ          the ID registers read these hex bytes
//   saturate on|off      a strong magnet nearby: every axis reads -4096
//   field UT INCL        the world field's total (uT) and inclination (deg, positive down)
// A bad line throws ParseError naming the line and what is wrong.
//
// Environment of the demo simulator (open_i2c_device("sim", ...), the LD_PRELOAD library):
//   MAGCALD_SIM_SEED      the random sensor's seed (default 1)
//   MAGCALD_SIM_SENSOR    the sizes of the random sensor's errors, as comma-separated KEY=VALUE
//                         pairs overriding RandomSensorSpec's defaults, e.g. "gain_mismatch=0,
//                         soft_iron=0" for matched axis gains and no soft iron. Keys (all >= 0):
//                         gain_mismatch, soft_iron (fractions), nonorthogonality_deg,
//                         mount_error_deg, offset_counts, noise_counts. The seed draws the same
//                         directions and signs whatever the sizes, so a size of 0 removes that
//                         error and leaves the others as they were.
//   MAGCALD_SIM_CONTROL   a file or FIFO of commands, read incrementally without blocking; new
//                         complete lines are applied before each transaction
#pragma once

#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace magcald::sim {

class SimController {
public:
    explicit SimController(SimHmc5883l& sim);
    // Applies one command line (see above). Throws ParseError.
    void apply(std::string_view line);

    double spin_deg_per_s() const { return spin_deg_per_s_; }

private:
    void update_motion();
    double turn_at(double seconds) const;

    SimHmc5883l& sim_;
    int axis_ = 2, sign_ = 1;
    double turn_deg_ = 0;          // at spin_start_s_
    double spin_deg_per_s_ = 0;
    double spin_start_s_ = 0;
    Eigen::Vector3d tilt_deg_ = Eigen::Vector3d::Zero();
};

// Reads a command file or FIFO incrementally, never blocking; a file that does not exist yet
// is looked for again on the next poll.
class ControlFile {
public:
    explicit ControlFile(std::string path);
    ~ControlFile();
    ControlFile(const ControlFile&) = delete;
    ControlFile& operator=(const ControlFile&) = delete;

    // The complete lines that arrived since the last poll.
    std::vector<std::string> poll();
    const std::string& path() const { return path_; }

private:
    std::string path_;
    int fd_ = -1;
    std::string partial_;
};

struct DemoOptions {
    std::uint64_t seed = 1;
    RandomSensorSpec sensor;  // the sizes of the random sensor's errors
    double spin_deg_per_s = 6.0;
    WorldField field{50.0, 65.0};
    std::optional<std::string> control_path;
    SimHmc5883l::Clock clock;  // empty: steady_clock
};
// Seed from MAGCALD_SIM_SEED, error sizes from MAGCALD_SIM_SENSOR and the control file from
// MAGCALD_SIM_CONTROL. A seed that is not a number, or a MAGCALD_SIM_SENSOR with an unknown key
// or a value that is not a number >= 0, throws ParseError naming the variable and the key.
DemoOptions demo_options_from_environment();

// The demo: a seeded random imperfect sensor (random_sensor with options.sensor) in the given
// field, level, turning at spin_deg_per_s; the control file (if any) applied before each
// transaction (bad lines are reported on stderr and skipped).
std::unique_ptr<SimHmc5883l> make_demo_sim(const DemoOptions& options);

}  // namespace magcald::sim
