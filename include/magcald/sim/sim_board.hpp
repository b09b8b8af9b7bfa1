// A simulated breakout board: the same body, field and sensor errors under either an HMC5883L
// (answering at 0x1e) or a QMC5883L (at 0x0d), as the boards sold as "HMC5883L" carry one or
// the other. Only the chip it carries answers; every other address NACKs (EREMOTEIO), as on a
// real bus. `chip qmc5883l|hmc5883l` on the control channel swaps the chip while running (a
// board swap: the old address stops answering, the new chip powers up with its defaults).
//
// The board hands out one i2c::Device per address (open()); each is a view that follows
// whichever chip the board carries at the moment of each transaction.
#pragma once

#include "magcald/core/chip_model.hpp"
#include "magcald/i2c/device.hpp"
#include "magcald/sim/sim_hmc5883l.hpp"
#include "magcald/sim/sim_qmc5883l.hpp"
#include "magcald/sim/sim_target.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace magcald::sim {

class SimBoard final : public SimTarget, public std::enable_shared_from_this<SimBoard> {
public:
    using Clock = SimHmc5883l::Clock;

    SimBoard(SensorModel model, const Clock& clock, ChipModel chip, std::string description);

    // A view of the bus at `address` (transactions fail with EREMOTEIO unless the chip the
    // board carries answers there). Keeps the board alive.
    std::unique_ptr<i2c::Device> open(std::uint8_t address);
    // The chip answering at `address` now, or nullptr.
    i2c::Device* chip_at(std::uint8_t address);

    ChipModel chip() const { return chip_; }
    SimHmc5883l& hmc() { return hmc_; }
    SimQmc5883l& qmc() { return qmc_; }
    SimHmc5883l::Truth truth() const { return hmc_.truth(); }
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
    void fail_next(int transactions, int error_number) override;  // the chip carried now
    void unplug(int error_number = ENXIO) override;
    void replug() override;
    void set_forced_overflow(bool on) override;
    void hold_data(bool on) override;
    void select_chip(ChipModel chip) override;
    void set_id(const std::array<std::uint8_t, 3>& id) override { hmc_.set_id(id); }
    void set_field(const WorldField& field) override;

private:
    std::string description_;
    SimHmc5883l hmc_;
    SimQmc5883l qmc_;
    ChipModel chip_;
    std::function<void()> before_transaction_;
};

// "sim", "sim:hmc5883l", "sim:qmc5883l": the chip a simulated device name asks for; nullopt
// for a name that is not a simulator. Throws ParseError for "sim:" with an unknown chip.
std::optional<ChipModel> simulated_chip(const std::string& device_name);

}  // namespace magcald::sim
