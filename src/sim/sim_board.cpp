#include "magcald/sim/sim_board.hpp"

#include "magcald/core/error.hpp"

#include <string_view>

namespace magcald::sim {
namespace {

std::string hex_address(std::uint8_t address) {
    constexpr std::string_view kDigits = "0123456789abcdef";
    return {'0', 'x', kDigits[address >> 4], kDigits[address & 0xF]};
}

// One address on the board's bus.
class BoardPort final : public i2c::Device {
public:
    BoardPort(std::shared_ptr<SimBoard> board, std::uint8_t address) : board_(std::move(board)), address_(address) {}

    void write_register(std::uint8_t reg, std::uint8_t value) override { chip("write")->write_register(reg, value); }
    void read_registers(std::uint8_t first, std::span<std::uint8_t> out) override {
        chip("read")->read_registers(first, out);
    }
    std::string description() const override {
        return board_->description() + " address " + hex_address(address_);
    }

private:
    i2c::Device* chip(const char* what) {
        board_->before_transaction();
        if (i2c::Device* device = board_->chip_at(address_)) return device;
        throw i2c::BusError(description() + ": " + what + " failed: nothing acknowledged the address (the board "
                                "carries a " + std::string(chip_name(board_->chip())) + ")",
                            EREMOTEIO);
    }

    std::shared_ptr<SimBoard> board_;
    std::uint8_t address_;
};

}  // namespace

SimBoard::SimBoard(SensorModel model, const Clock& clock, ChipModel chip, std::string description)
    : description_(std::move(description)),
      hmc_(model, clock, description_ + " (HMC5883L)"),
      qmc_(std::move(model), clock, description_ + " (QMC5883L)"),
      chip_(chip) {}

std::unique_ptr<i2c::Device> SimBoard::open(std::uint8_t address) {
    return std::make_unique<BoardPort>(shared_from_this(), address);
}

i2c::Device* SimBoard::chip_at(std::uint8_t address) {
    if (chip_ == ChipModel::Hmc5883l && address == SimHmc5883l::kAddress) return &hmc_;
    if (chip_ == ChipModel::Qmc5883l && address == SimQmc5883l::kAddress) return &qmc_;
    return nullptr;
}

void SimBoard::set_orientation(const Eigen::Quaterniond& body_to_world) {
    hmc_.set_orientation(body_to_world);
    qmc_.set_orientation(body_to_world);
}

void SimBoard::set_motion(Motion motion) {
    hmc_.set_motion(motion);
    qmc_.set_motion(std::move(motion));
}

void SimBoard::fail_next(int transactions, int error_number) {
    if (chip_ == ChipModel::Hmc5883l)
        hmc_.fail_next(transactions, error_number);
    else
        qmc_.fail_next(transactions, error_number);
}

void SimBoard::unplug(int error_number) {
    hmc_.unplug(error_number);
    qmc_.unplug(error_number);
}

void SimBoard::replug() {
    hmc_.replug();
    qmc_.replug();
}

void SimBoard::set_forced_overflow(bool on) {
    hmc_.set_forced_overflow(on);
    qmc_.set_forced_overflow(on);
}

void SimBoard::hold_data(bool on) {
    hmc_.hold_data(on);
    qmc_.hold_data(on);
}

void SimBoard::select_chip(ChipModel chip) {
    if (chip == chip_) return;
    chip_ = chip;
    // The new board powers up: its chip starts from the power-on defaults.
    if (chip == ChipModel::Hmc5883l)
        hmc_.replug();
    else
        qmc_.replug();
}

void SimBoard::set_field(const WorldField& field) {
    hmc_.set_field(field);
    qmc_.set_field(field);
}

std::optional<ChipModel> simulated_chip(const std::string& device_name) {
    if (device_name == "sim") return ChipModel::Hmc5883l;
    if (!device_name.starts_with("sim:")) return std::nullopt;
    const std::string chip = device_name.substr(4);
    const std::optional<ChipModel> model = parse_chip_name(chip);
    if (!model)
        throw ParseError("the simulated device \"" + device_name + "\" names an unknown chip (use sim, sim:hmc5883l or "
                         "sim:qmc5883l)");
    return model;
}

}  // namespace magcald::sim
