// A text control channel for the simulated chips and board (the demo simulator behind "sim" and its
// environment are in io/demo_sim.hpp).
//
// Commands, one per line; blank lines and text after '#' are ignored; angles in degrees:
//   heading DEG          level body, x facing DEG clockwise from north (clears tilt, stops spin)
//   face AXIS [DEG]      AXIS (+x -x +y -y +z -z) up, turned DEG (default 0) about the vertical;
//                        keeps the tilt, stops the spin
//   orient ROLL PITCH YAW  any orientation: heading YAW, nose up PITCH, right side down ROLL
//                        (the body's axes, yaw first; euler_orientation); clears tilt, stops spin
//   tilt DX DY           tilts the surface DX about world x (north) and DY about world y (west)
//   spin RATE            turns about the (tilted) vertical at RATE deg/s from the current pose;
//                        0 stops and holds the pose reached
//   fault ERR N          fails the next N transactions with ERR: eio, enxio, eremoteio, etimedout,
//                        ebusy, eagain, or a number
//   unplug / replug      every transaction fails with ENXIO / the chip powers up again (defaults)
//   chip hmc5883l|qmc5883l   a board (sim, sim:qmc5883l) swaps the chip it carries, as a board swap
//                        would: the old address stops answering, the new chip powers up; a lone
//                        simulated HMC5883L only changes its ID registers ("H43", or what a
//                        QMC5883L holds at 0x0A..0x0C)
//   stall on|off         the chip stops delivering data sets (data ready held low) / resumes
//   id XX YY ZZ          the ID registers read these hex bytes
//   saturate on|off      a strong magnet nearby: every axis reads -4096
//   accel-mount ROLL PITCH YAW  the board's accelerometer sits turned by Rz(YAW) Ry(PITCH) Rx(ROLL)
//                        (right-handed, degrees: [Accelerometer] MountRotation='s angles, which
//                        then undo it) against the body, on top of its seeded misalignment
//   field UT INCL        the world field's total (uT) and inclination (deg, positive down)
//   accel mpu6050|mpu6500|mpu9250|adxl345|none   the board carries that accelerometer now (at 0x68,
//                        or 0x53 for the ADXL345), powered up with its reset values; none: no
//                        accelerometer (and no MPU bypass to hide a magnetometer behind)
//   board gy271|gy87|gy85  a board swap, every chip powering up: a magnetometer alone; an MPU6050
//                        with the magnetometer behind its I2C bypass (0x1e NACKs until the MPU's
//                        bypass is open); an ADXL345 and the magnetometer on the main bus. The
//                        magnetometer stays the chip carried (`chip` picks it)
//   accelerate AX AY AZ  a constant linear acceleration of the body, world frame (x north, y west,
//                        z up), in g, until changed; `accelerate 0 0 0` stops it
//   shake G              a vibration along world x at 5 Hz of amplitude G g (on top of any
//                        `accelerate`): `shake 3` drives a +-2 g range onto its rails; 0 stops it
//   scenario boat|car|walk|boat-disturbed [SEED]  a motion scenario (motion_scenario.hpp, seed
//                        default 1) from now: the board's pose, its linear acceleration and (for
//                        boat-disturbed) a stray field for both magnetometers, sized by the world
//                        field at the command. It starts at rest at its own heading. Any pose
//                        command (heading, face, orient, tilt, spin) or acceleration command
//                        (accelerate, shake) ends it, as `scenario none` does: back to the pose and
//                        acceleration the other commands had set, no stray field
//   temperature C|warmup the MPU's chip temperature fixed at C (-40..85), or back to its default
//                        warm-up (25 C towards 35 C, 10 minutes): TEMP_OUT and the gyro's bias drift
//   fifo-overflow        the MPU's FIFO (if it is being written) fills up and overflows now
// The accelerometer's commands (and scenario, temperature, fifo-overflow) need a board that can
// carry one: a lone simulated HMC5883L throws ParseError (use --device sim:gy87); fifo-overflow
// also wants the board to carry an MPU now.
// A bad line throws ParseError naming the line and what is wrong.
#pragma once

#include "magcald/sim/motion_scenario.hpp"
#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"
#include "magcald/sim/sim_target.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace magcald::sim {

class SimController {
public:
    explicit SimController(SimTarget& sim);
    // Applies one command line (see above). Throws ParseError.
    void apply(std::string_view line);

    double spin_deg_per_s() const { return spin_deg_per_s_; }
    // The scenario running, if any.
    std::optional<ScenarioKind> scenario() const { return scenario_; }

    // The vibration of `shake`, Hz.
    static constexpr double kShakeHz = 5.0;
    // What `temperature` accepts: the MPU6050's operating range, C.
    static constexpr double kMinTemperatureC = -40.0, kMaxTemperatureC = 85.0;

private:
    // The pose or the acceleration changed: a running scenario ends (both go back to the
    // controller's own, its disturbance off), then the new one applies.
    void update_motion();
    void update_acceleration();
    void apply_motion();
    void apply_acceleration();
    bool end_scenario();  // whether one was running
    void start_scenario(std::string_view line, const std::vector<std::string>& words, double now);
    void set_temperature(std::string_view line, const std::string& word);
    double turn_at(double seconds) const;

    SimTarget& sim_;
    int axis_ = 2, sign_ = 1;
    // Set by `orient`: the pose turned and tilted instead of a face (face/heading clear it).
    std::optional<Eigen::Quaterniond> base_;
    double turn_deg_ = 0;          // at spin_start_s_
    double spin_deg_per_s_ = 0;
    double spin_start_s_ = 0;
    Eigen::Vector3d tilt_deg_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d acceleration_g_ = Eigen::Vector3d::Zero();  // `accelerate`
    double shake_g_ = 0;
    double shake_start_s_ = 0;
    std::optional<ScenarioKind> scenario_;
};

}  // namespace magcald::sim
