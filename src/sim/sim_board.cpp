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
        throw i2c::BusError(description() + ": " + what + " failed: nothing acknowledged the address (" +
                                why_silent() + ")",
                            EREMOTEIO);
    }

    // What the board carries, so the message says where to look instead.
    std::string why_silent() const {
        const std::string magnetometer(chip_name(board_->chip()));
        const std::uint8_t magnetometer_address =
            board_->chip() == ChipModel::Hmc5883l ? SimHmc5883l::kAddress : SimQmc5883l::kAddress;
        if (address_ == magnetometer_address && !board_->magnetometer_reachable())
            return "the " + magnetometer + " sits on the MPU's auxiliary bus behind its I2C bypass, which is closed: "
                   "wake the MPU, clear USER_CTRL 0x6A bit 5 I2C_MST_EN and set INT_PIN_CFG 0x37 bit 1 I2C_BYPASS_EN";
        const std::optional<AccelModel> accel = board_->accel();
        if (!accel) return "the board carries a " + magnetometer;
        return "the board carries a " + magnetometer + " and an " + std::string(accel_name(*accel)) + " at " +
               hex_address(board_->accelerometer()->address());
    }

    std::shared_ptr<SimBoard> board_;
    std::uint8_t address_;
};

}  // namespace

SimBoard::SimBoard(SensorModel model, const Clock& clock, ChipModel chip, std::string description)
    : SimBoard(std::move(model), clock, BoardSpec{chip, std::nullopt, false}, std::move(description)) {}

SimBoard::SimBoard(SensorModel model, const Clock& clock, const BoardSpec& spec, std::string description,
                   AccelSensorModel accel)
    : epoch_(clock ? clock() : SimHmc5883l::steady_clock()()),
      description_(std::move(description)),
      hmc_(model, clock, description_ + " (HMC5883L)"),
      qmc_(std::move(model), clock, description_ + " (QMC5883L)"),
      chip_(spec.chip),
      mpu_(accel, clock, description_ + " (MPU6050)", AccelModel::Mpu6050, epoch_),
      adxl_(std::move(accel), clock, description_ + " (ADXL345)", epoch_) {
    select_accel(spec.accel);
    behind_bypass_ = spec.magnetometer_behind_bypass && accel_ && *accel_ != AccelModel::Adxl345;
    seeded_misalignment_ = mpu_.sensor().errors().misalignment;
}

void SimBoard::set_accel_mount(const Eigen::Matrix3d& rotation) {
    // The misalignment maps the body frame into the accelerometer's: a chip turned by R reads
    // R^T of the body's force, after its own small misalignment.
    for (SimAccelerometer* chip : {static_cast<SimAccelerometer*>(&mpu_), static_cast<SimAccelerometer*>(&adxl_)}) {
        AccelErrors errors = chip->sensor().errors();
        errors.misalignment = seeded_misalignment_ * rotation.transpose();
        chip->sensor().set_errors(errors);
    }
}

std::unique_ptr<i2c::Device> SimBoard::open(std::uint8_t address) {
    return std::make_unique<BoardPort>(shared_from_this(), address);
}

i2c::Device* SimBoard::chip_at(std::uint8_t address) {
    if (SimAccelerometer* accel = accelerometer_at(address)) return accel;
    if (!magnetometer_reachable()) return nullptr;
    if (chip_ == ChipModel::Hmc5883l && address == SimHmc5883l::kAddress) return &hmc_;
    if (chip_ == ChipModel::Qmc5883l && address == SimQmc5883l::kAddress) return &qmc_;
    return nullptr;
}

SimAccelerometer* SimBoard::accelerometer() {
    if (!accel_) return nullptr;
    if (*accel_ == AccelModel::Adxl345) return &adxl_;
    return &mpu_;
}

SimAccelerometer* SimBoard::accelerometer_at(std::uint8_t address) {
    SimAccelerometer* accel = accelerometer();
    return accel && accel->address() == address ? accel : nullptr;
}

bool SimBoard::magnetometer_reachable() const { return !behind_bypass_ || mpu_.bypass_open(); }

void SimBoard::set_orientation(const Eigen::Quaterniond& body_to_world) {
    hmc_.set_orientation(body_to_world);
    qmc_.set_orientation(body_to_world);
    mpu_.set_orientation(body_to_world);
    adxl_.set_orientation(body_to_world);
}

void SimBoard::set_motion(Motion motion) {
    hmc_.set_motion(motion);
    qmc_.set_motion(motion);
    mpu_.set_motion(motion);
    adxl_.set_motion(std::move(motion));
}

void SimBoard::set_acceleration(const Acceleration& acceleration) {
    mpu_.set_acceleration(acceleration);
    adxl_.set_acceleration(acceleration);
}

void SimBoard::select_accel(std::optional<AccelModel> accel) {
    accel_ = accel;
    if (!accel) {
        behind_bypass_ = false;  // no MPU, no bypass to hide behind
        return;
    }
    if (*accel == AccelModel::Adxl345) {
        behind_bypass_ = false;
        adxl_.replug();
    } else {
        mpu_.select_variant(*accel);  // powers up
    }
}

void SimBoard::select_board(std::optional<AccelModel> accel, bool magnetometer_behind_bypass) {
    select_accel(accel);
    behind_bypass_ = magnetometer_behind_bypass && accel && *accel != AccelModel::Adxl345;
    hmc_.replug();
    qmc_.replug();
}

void SimBoard::fail_next(int transactions, int error_number) {
    if (chip_ == ChipModel::Hmc5883l)
        hmc_.fail_next(transactions, error_number);
    else
        qmc_.fail_next(transactions, error_number);
}

// The whole board: both magnetometers and both accelerometers (a replug closes a GY-87's bypass).
void SimBoard::unplug(int error_number) {
    hmc_.unplug(error_number);
    qmc_.unplug(error_number);
    mpu_.unplug(error_number);
    adxl_.unplug(error_number);
}

void SimBoard::replug() {
    hmc_.replug();
    qmc_.replug();
    mpu_.replug();
    adxl_.replug();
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

void SimBoard::set_field_disturbance(FieldDisturbance disturbance) {
    hmc_.set_field_disturbance(disturbance);
    qmc_.set_field_disturbance(std::move(disturbance));
}

void SimBoard::set_temperature(const Temperature& temperature) { mpu_.set_temperature(temperature); }

void SimBoard::force_fifo_overflow() {
    if (!accel_ || *accel_ == AccelModel::Adxl345)
        throw ParseError("the simulated board carries no MPU6050 / MPU6500 / MPU9250, so no FIFO to overflow "
                         "(use --device sim:gy87 or the command accel mpu6050)");
    mpu_.force_fifo_overflow();
}

std::optional<BoardSpec> simulated_board(const std::string& device_name) {
    if (device_name == "sim") return BoardSpec{};
    if (!device_name.starts_with("sim:")) return std::nullopt;
    const std::string name = device_name.substr(4);
    if (name == "gy271") return BoardSpec{};
    if (name == "gy87") return BoardSpec{ChipModel::Hmc5883l, AccelModel::Mpu6050, true};
    if (name == "gy85") return BoardSpec{ChipModel::Hmc5883l, AccelModel::Adxl345, false};
    // The chips by name, as parse_chip_name spells them (case-insensitive).
    if (const std::optional<ChipModel> chip = parse_chip_name(name)) return BoardSpec{*chip, std::nullopt, false};
    throw ParseError("the simulated device \"" + device_name + "\" names an unknown chip or board (use sim, "
                     "sim:hmc5883l, sim:qmc5883l, sim:gy271, sim:gy87 or sim:gy85)");
}

std::optional<ChipModel> simulated_chip(const std::string& device_name) {
    const std::optional<BoardSpec> board = simulated_board(device_name);
    if (!board) return std::nullopt;
    return board->chip;
}

}  // namespace magcald::sim
