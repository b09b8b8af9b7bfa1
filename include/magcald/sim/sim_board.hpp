// A simulated breakout board: the same body, field and sensor errors under either an HMC5883L
// (answering at 0x1e) or a QMC5883L (at 0x0d), as the boards sold as "HMC5883L" carry one or
// the other. Only the chip it carries answers; every other address NACKs (EREMOTEIO), as on a
// real bus. `chip qmc5883l|hmc5883l` on the control channel swaps the chip while running (a
// board swap: the old address stops answering, the new chip powers up with its defaults).
//
// It may carry an accelerometer too, riding the same body (pose, motion and a linear
// acceleration): an MPU6050 / MPU6500 / MPU9250 at 0x68 or an ADXL345 at 0x53. The boards:
//   GY-271  a magnetometer alone (the default)
//   GY-87   an MPU6050 at 0x68 and an HMC5883L on the MPU's auxiliary bus: 0x1e NACKs (EREMOTEIO)
//           until the MPU's bypass is open (SimMpu6050::bypass_open: INT_PIN_CFG I2C_BYPASS_EN set,
//           USER_CTRL I2C_MST_EN clear, awake); a DEVICE_RESET or a power cycle closes it again
//   GY-85   an ADXL345 at 0x53 and an HMC5883L, both on the main bus
//
// The board hands out one i2c::Device per address (open()); each is a view that follows
// whichever chip the board carries at the moment of each transaction.
#pragma once

#include "magcald/core/accel_model.hpp"
#include "magcald/core/chip_model.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/sim/accel_sensor_model.hpp"
#include "magcald/sim/sim_accelerometer.hpp"
#include "magcald/sim/sim_adxl345.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"
#include "magcald/sim/sim_mpu6050.hpp"
#include "magcald/sim/sim_qmc5883l.hpp"
#include "magcald/sim/sim_target.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace magcald::sim {

// What a board carries: its magnetometer, an accelerometer or none, and whether the
// magnetometer sits behind the MPU's bypass (GY-87).
struct BoardSpec {
    ChipModel chip = ChipModel::Hmc5883l;
    std::optional<AccelModel> accel;
    bool magnetometer_behind_bypass = false;
    bool operator==(const BoardSpec&) const = default;
};

class SimBoard final : public SimTarget, public std::enable_shared_from_this<SimBoard> {
public:
    using Clock = SimHmc5883l::Clock;

    SimBoard(SensorModel model, const Clock& clock, ChipModel chip, std::string description);
    // A board carrying `spec`; `accel` is the accelerometer's sensor (errors, noise seed), the
    // same whichever accelerometer the board carries.
    SimBoard(SensorModel model, const Clock& clock, const BoardSpec& spec, std::string description,
             AccelSensorModel accel = AccelSensorModel());

    // A view of the bus at `address` (transactions fail with EREMOTEIO unless the chip the
    // board carries answers there). Keeps the board alive.
    std::unique_ptr<i2c::Device> open(std::uint8_t address);
    // The chip answering at `address` now, or nullptr (a GY-87's magnetometer while the MPU's
    // bypass is closed, too).
    i2c::Device* chip_at(std::uint8_t address);
    // The accelerometer answering at `address` now, or nullptr.
    SimAccelerometer* accelerometer_at(std::uint8_t address);

    ChipModel chip() const { return chip_; }
    SimHmc5883l& hmc() { return hmc_; }
    SimQmc5883l& qmc() { return qmc_; }
    SimHmc5883l::Truth truth() const { return hmc_.truth(); }
    // What the board carries now.
    BoardSpec spec() const { return {chip_, accel_, behind_bypass_}; }
    std::optional<AccelModel> accel() const { return accel_; }
    // The accelerometer carried now, or nullptr.
    SimAccelerometer* accelerometer();
    SimMpu6050& mpu() { return mpu_; }
    SimAdxl345& adxl() { return adxl_; }
    // The true specific force, pitch, roll and angular rate of the body now.
    SimAccelerometer::Truth accel_truth() const { return mpu_.truth(); }
    // Whether the magnetometer answers on the host's bus now (always, unless behind a closed bypass).
    bool magnetometer_reachable() const;
    const std::string& description() const { return description_; }

    // Runs before every transaction at any address, answered or not (the control channel
    // hooks in here, so a swap is seen even by a client probing a silent address).
    void set_before_transaction(std::function<void()> hook) { before_transaction_ = std::move(hook); }
    // Runs that hook: the views do before each transaction, as must any other front end
    // (the LD_PRELOAD emulation) that talks to hmc() / qmc() directly.
    void before_transaction() {
        if (before_transaction_) before_transaction_();
    }

    // SimTarget: the body and the faults apply to both chips, so a swap keeps the pose.
    void set_orientation(const Eigen::Quaterniond& body_to_world) override;
    void set_motion(Motion motion) override;
    double seconds() const override { return hmc_.seconds(); }
    SensorModel& model() override { return hmc_.model(); }
    // The magnetometer carried now (the accelerometer's own: accelerometer()->fail_next).
    void fail_next(int transactions, int error_number) override;
    // The whole board, accelerometers too (a replug closes a GY-87's bypass: the MPU powers up).
    void unplug(int error_number = ENXIO) override;
    void replug() override;
    void set_forced_overflow(bool on) override;
    void hold_data(bool on) override;
    void select_chip(ChipModel chip) override;
    void set_id(const std::array<std::uint8_t, 3>& id) override { hmc_.set_id(id); }
    void set_field(const WorldField& field) override;
    // Both magnetometers see it (a swap keeps it).
    void set_field_disturbance(FieldDisturbance disturbance) override;
    // The accelerometer powers up with its reset values (also when it was carried already); the
    // bypass gate stays only for an MPU (nothing else has one).
    void select_accel(std::optional<AccelModel> accel) override;
    // A board swap: the magnetometer chip stays the one carried, every chip powers up.
    void select_board(std::optional<AccelModel> accel, bool magnetometer_behind_bypass) override;
    void set_acceleration(const Acceleration& acceleration) override;
    void set_accel_mount(const Eigen::Matrix3d& rotation) override;
    // The MPU's (whether carried now or not: it keeps it); an ADXL345 has no temperature register.
    void set_temperature(const Temperature& temperature) override;
    // The MPU carried now; ParseError without one.
    void force_fifo_overflow() override;

private:
    std::chrono::nanoseconds epoch_;  // the accelerometers' seconds count from here, as the magnetometers'
    std::string description_;
    SimHmc5883l hmc_;
    SimQmc5883l qmc_;
    ChipModel chip_;
    SimMpu6050 mpu_;
    SimAdxl345 adxl_;
    Eigen::Matrix3d seeded_misalignment_ = Eigen::Matrix3d::Identity();  // before any accel-mount
    std::optional<AccelModel> accel_;
    bool behind_bypass_ = false;
    std::function<void()> before_transaction_;
};

// The board a simulated device name asks for; nullopt for a name that is not a simulator:
//   sim, sim:hmc5883l, sim:gy271   an HMC5883L alone
//   sim:qmc5883l                   a QMC5883L alone
//   sim:gy87                       an HMC5883L behind an MPU6050's bypass
//   sim:gy85                       an HMC5883L and an ADXL345
// Throws ParseError for "sim:" with an unknown name, listing the known ones.
std::optional<BoardSpec> simulated_board(const std::string& device_name);
// The magnetometer chip of simulated_board(device_name).
std::optional<ChipModel> simulated_chip(const std::string& device_name);

}  // namespace magcald::sim
