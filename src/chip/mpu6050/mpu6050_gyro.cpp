// The MPU6050 family's gyroscope, temperature and FIFO (fusion.md section 1; the register
// semantics in mpu6050.hpp).
#include "magcald/chip/mpu6050/mpu6050.hpp"

#include "magcald/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

namespace magcald::chip {
namespace {

constexpr std::array<int, 4> kGyroRangesDps{250, 500, 1000, 2000};     // FS_SEL 0..3
constexpr std::array<double, 4> kLsbPerDps{131, 65.5, 32.8, 16.4};      // PS 6.1
constexpr std::array<double, 7> kMpu6050GyroHz{256, 188, 98, 42, 20, 10, 5};  // DLPF_CFG 0..6, RM 4.3
constexpr std::array<double, 7> kMpu6500GyroHz{250, 184, 92, 41, 20, 10, 5};  // FCHOICE_B 0
constexpr std::size_t kMpu6050FifoBytes = 1024, kMpu6500FifoBytes = 512;
// TEMP_OUT in degrees C: raw / sensitivity + offset (RM 4.18; MPU6500/9250 per the kernel's
// inv_mpu6050 driver, fusion.md section 1).
constexpr double kMpu6050TempLsbPerC = 340, kMpu6050TempOffsetC = 36.53;
constexpr double kMpu6500TempLsbPerC = 333.87, kMpu6500TempOffsetC = 21;
constexpr std::uint8_t kFsSelMask = 0x18;
constexpr std::uint8_t kUserControlChecked = 0x60;  // FIFO_EN and I2C_MST_EN

std::uint8_t gyro_reg(Mpu6050::Register r) { return static_cast<std::uint8_t>(r); }

std::int16_t gyro_big_endian(std::uint8_t msb, std::uint8_t lsb) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>((msb << 8) | lsb));
}

bool at_rail(std::int16_t raw) { return raw == Mpu6050::kSaturatedLow || raw == Mpu6050::kSaturatedHigh; }

}  // namespace

// --- tables --------------------------------------------------------------------------------

int Mpu6050::gyro_range_dps(GyroRange range) {
    const auto index = static_cast<std::size_t>(range);
    if (index >= kGyroRangesDps.size())
        throw Error(fmt::format("MPU6050 FS_SEL code {} is not one of 0..3 (250, 500, 1000, 2000 deg/s)", index));
    return kGyroRangesDps[index];
}

double Mpu6050::lsb_per_dps(GyroRange range) {
    gyro_range_dps(range);  // validates
    return kLsbPerDps[static_cast<std::size_t>(range)];
}

Mpu6050::GyroRange Mpu6050::gyro_range_from_dps(int dps) {
    for (std::size_t i = 0; i < kGyroRangesDps.size(); ++i)
        if (dps == kGyroRangesDps[i]) return static_cast<GyroRange>(i);
    throw Error(fmt::format("the MPU6050's gyroscope has no +-{} deg/s range: choose 250, 500, 1000 or 2000 deg/s",
                            dps));
}

double Mpu6050::gyro_filter_hz(Filter filter, AccelModel model) {
    filter_hz(filter);  // validates
    const auto& table = model == AccelModel::Mpu6050 ? kMpu6050GyroHz : kMpu6500GyroHz;
    return table[static_cast<std::size_t>(filter)];
}

Mpu6050::Filter Mpu6050::filter_for_rate(double sample_rate_hz) {
    if (!(sample_rate_hz > 0))
        throw Error(fmt::format("a sample rate of {} Hz has no anti-alias filter: it must be more than 0",
                                sample_rate_hz));
    return filter_for_hz(sample_rate_hz / 2);
}

std::size_t Mpu6050::fifo_capacity(AccelModel model) {
    return model == AccelModel::Mpu6050 ? kMpu6050FifoBytes : kMpu6500FifoBytes;
}

double Mpu6050::temperature_c(std::int16_t raw, AccelModel model) {
    if (model == AccelModel::Mpu6050) return raw / kMpu6050TempLsbPerC + kMpu6050TempOffsetC;
    return raw / kMpu6500TempLsbPerC + kMpu6500TempOffsetC;
}

// --- decoding ------------------------------------------------------------------------------

void Mpu6050::decode_gyro(std::span<const std::uint8_t, 6> block, GyroRange range, ImuFrame& frame) {
    const double lsb = lsb_per_dps(range);
    frame.gyro_saturated = false;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const std::int16_t raw = gyro_big_endian(block[2 * axis], block[2 * axis + 1]);
        frame.gyro_raw[axis] = raw;
        // A rail is a bound: the body turns at least this fast, how much faster is unknown.
        const bool rail = at_rail(raw);
        frame.gyro_saturated = frame.gyro_saturated || rail;
        frame.gyro_dps[static_cast<Eigen::Index>(axis)] = rail ? std::numeric_limits<double>::quiet_NaN() : raw / lsb;
    }
}

ImuFrame Mpu6050::decode_frame(std::span<const std::uint8_t, kFrameBytes> frame, Range range, GyroRange gyro,
                               AccelModel model) {
    const Reading accel = decode(frame.first<6>(), range);
    ImuFrame out;
    out.accel_raw = accel.raw;
    out.accel_g = accel.g;
    out.accel_saturated = accel.any_saturated();
    out.temperature_c = temperature_c(gyro_big_endian(frame[6], frame[7]), model);
    decode_gyro(frame.subspan<8, 6>(), gyro, out);
    return out;
}

Mpu6050::FifoPlan Mpu6050::plan_fifo_read(std::uint16_t count, AccelModel model, std::size_t max_frames) {
    FifoPlan plan;
    const std::size_t whole = count / kFrameBytes;
    if (count + kFrameBytes > fifo_capacity(model)) plan.overflowed = true;
    else if (count % kFrameBytes != 0) plan.misaligned = true;
    if (plan.reset()) {
        plan.frames_lost = static_cast<int>(whole);
        return plan;
    }
    plan.frames_to_read = std::min(whole, max_frames);
    plan.frames_waiting = static_cast<int>(whole - plan.frames_to_read);
    return plan;
}

// --- transactions --------------------------------------------------------------------------

void Mpu6050::require_gyro(const char* what) const {
    if (!configured_ || !settings_.gyro)
        throw Error(fmt::format("the {} driver on {} was asked for {} before its gyroscope was configured",
                                accel_name(model_), device_->description(), what));
}

void Mpu6050::reset_fifo() {
    write(Register::FifoEnable, 0);
    write(Register::UserControl, kUserControlFifoReset);
    write(Register::FifoEnable, kFifoEnableFrames);
    write(Register::UserControl, kUserControlFifo);
}

ImuFrame Mpu6050::collect_frame() {
    require_gyro("a sample");
    std::array<std::uint8_t, kFrameBytes> block{};
    device_->read_registers(gyro_reg(Register::AccelXHigh), block);
    return decode_frame(block, settings_.range, *settings_.gyro, model_);
}

double Mpu6050::read_temperature_c() {
    std::array<std::uint8_t, 2> block{};
    device_->read_registers(gyro_reg(Register::TemperatureHigh), block);
    return temperature_c(gyro_big_endian(block[0], block[1]), model_);
}

FifoBatch Mpu6050::collect_fifo() {
    require_gyro("FIFO data");
    std::array<std::uint8_t, 2> count_bytes{};
    device_->read_registers(gyro_reg(Register::FifoCountHigh), count_bytes);
    const auto count = static_cast<std::uint16_t>((count_bytes[0] << 8) | count_bytes[1]);
    const FifoPlan plan = plan_fifo_read(count, model_);

    FifoBatch batch;
    batch.sample_period_s = 1 / sample_rate_hz(settings_);
    batch.accel_lsb_per_g = lsb_per_g(settings_.range);
    batch.overflowed = plan.overflowed;
    batch.misaligned = plan.misaligned;
    batch.frames_lost = plan.frames_lost;
    batch.frames_waiting = plan.frames_waiting;
    if (plan.reset()) {
        reset_fifo();
        return batch;
    }
    if (plan.frames_to_read == 0) return batch;
    const std::span<std::uint8_t> bytes = std::span(fifo_buffer_).first(plan.frames_to_read * kFrameBytes);
    device_->read_stream(gyro_reg(Register::FifoReadWrite), bytes);
    for (std::size_t i = 0; i < plan.frames_to_read; ++i)
        batch.frames[i] = decode_frame(bytes.subspan(i * kFrameBytes).first<kFrameBytes>(), settings_.range,
                                       *settings_.gyro, model_);
    batch.count = plan.frames_to_read;
    return batch;
}

// GYRO_CONFIG (block[2]) and FIFO_EN (block[10]) from check_configuration's block, USER_CTRL
// read beside PWR_MGMT_1.
std::string Mpu6050::compare_gyro(std::span<const std::uint8_t> block, std::uint8_t user_control) const {
    std::string words;
    const auto add = [&words](const std::string& text) { words += (words.empty() ? "" : "; ") + text; };
    const std::uint8_t gyro_config = block[2], expected = gyro_config_byte(*settings_.gyro);
    if (gyro_config != expected)
        add(fmt::format("GYRO_CONFIG reads {:#04x} (+-{} deg/s), configured {:#04x}", gyro_config,
                        kGyroRangesDps[(gyro_config & kFsSelMask) >> 3], expected));
    if (block[10] != kFifoEnableFrames)
        add(fmt::format("FIFO_EN reads {:#04x}, configured {:#04x}", block[10], kFifoEnableFrames));
    if ((user_control & kUserControlChecked) != kUserControlFifo)
        add(fmt::format("USER_CTRL reads {:#04x}, configured {:#04x} (FIFO_EN set, I2C_MST_EN clear)", user_control,
                        kUserControlFifo));
    return words;
}

}  // namespace magcald::chip
