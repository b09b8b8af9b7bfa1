// A text control channel for the simulated HMC5883L (the demo simulator behind "sim" and its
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
//   chip hmc5883l|qmc5883l   the ID registers read "H43", or what a QMC5883L holds at 0x0A..0x0C
//   id XX YY ZZ          the ID registers read these hex bytes
//   saturate on|off      a strong magnet nearby: every axis reads -4096
//   field UT INCL        the world field's total (uT) and inclination (deg, positive down)
// A bad line throws ParseError naming the line and what is wrong.
#pragma once

#include "magcald/sim/sensor_model.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>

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
    // Set by `orient`: the pose turned and tilted instead of a face (face/heading clear it).
    std::optional<Eigen::Quaterniond> base_;
    double turn_deg_ = 0;          // at spin_start_s_
    double spin_deg_per_s_ = 0;
    double spin_start_s_ = 0;
    Eigen::Vector3d tilt_deg_ = Eigen::Vector3d::Zero();
};

}  // namespace magcald::sim
